"""Random grasps on objects, for tests and benchmarks.

The objects are the project's one type, :class:`armhand.core.objects.ObjectModel` (a mesh, a
point cloud, or a built-in shape); its :meth:`~armhand.core.objects.ObjectModel.sample` gives
surface points with INWARD unit normals (the direction a finger pushes), area-uniform. The
built-in shapes are re-exported here for quality's users: :class:`Box` (half extents
``a, b, c``), :class:`Sphere` (radius ``r``), :class:`Cylinder` (radius ``r``, half height ``h``,
axis z, with caps), :class:`Ellipsoid` (semi-axes ``a, b, c``), all centred at the origin and
sampled exactly. ``Shape`` is the type every function here takes (:class:`ObjectModel`); a mesh
file is read with :func:`armhand.core.objects.load_object`.

:func:`random_grasp` draws ``n`` contacts uniformly on the surface;
:func:`random_force_closure_grasps` keeps drawing until it has
``count`` grasps that are force closure.
"""

from __future__ import annotations

import numpy as np

from armhand.core.errors import InputError
from armhand.core.objects import Box, Cylinder, Ellipsoid, ObjectModel, Sphere
from quality.grasp import Grasp

__all__ = [
    "Shape",
    "Box",
    "Sphere",
    "Cylinder",
    "Ellipsoid",
    "random_grasp",
    "random_force_closure_grasps",
]

#: What the functions here sample: the one object type.
Shape = ObjectModel


def random_grasp(
    shape: Shape,
    n_contacts: int,
    rng: np.random.Generator,
    mu: float = 0.3,
    gamma: float = 0.2,
    contact: str = "hard",
) -> Grasp:
    """``n_contacts`` contacts drawn uniformly on ``shape``; torque about ``shape.centroid``."""
    p, nrm = shape.sample(n_contacts, rng)
    return Grasp.create(p, nrm, mu=mu, gamma=gamma, contact=contact, center=shape.centroid)


def random_force_closure_grasps(
    shape: Shape,
    n_contacts: int,
    count: int,
    rng: np.random.Generator,
    mu: float = 0.3,
    gamma: float = 0.2,
    contact: str = "hard",
    max_tries: int = 100_000,
) -> list[Grasp]:
    """``count`` random grasps that are force closure.

    A grasp is kept when QT.1, the dual certificate test and the SOCP test (5.5) all say so
    (the two SOCPs disagree only on boundary cases, which are dropped).
    """
    from quality.force_closure import is_force_closure, socp_force_closure

    out: list[Grasp] = []
    for _ in range(max_tries):
        g = random_grasp(shape, n_contacts, rng, mu, gamma, contact)
        if is_force_closure(g) and socp_force_closure(g).force_closure:
            out.append(g)
            if len(out) == count:
                return out
    raise InputError("count", f"found only {len(out)} force-closure grasps in {max_tries} tries")
