"""Built-in objects that need no files: analytic shapes and the packaged mug.

:class:`Box` (half extents ``a, b, c``), :class:`Sphere` (radius ``r``), :class:`Cylinder`
(radius ``r``, half height ``h``, axis z, flat caps: a can) and :class:`Ellipsoid` (semi-axes
``a, b, c``) ARE :class:`~armhand.core.objects.model.ObjectModel` objects (subclasses): they
carry a triangle mesh of their surface (for coal, the viewer, volumes) and, centred on their
model frame's origin, sample their EXACT surface with exact normals; every placement keeps that
(the samples are moved by ``object_in_base``). Their ``centroid`` is the exact centre.
:func:`mug` is a mesh only (a cup: a hollow polygonal cylinder with a handle).

Exact sampling (all area-uniform), INWARD normals (the contact convention):

* box: face ``i`` with probability ``A_i / sum A``, uniform on it, normal minus the face's;
* sphere: ``x = r v`` with ``v`` uniform on the unit sphere (normalised Gaussians), normal
  ``-v``;
* cylinder: side ``2 pi r 2h`` or caps ``pi r^2`` by area; angle uniform, height uniform on the
  side, radius ``r sqrt(u)`` on a cap; normals ``-(cos t, sin t, 0)`` and ``-+ e_z``;
* ellipsoid: ``x = D v`` (``D = diag(a, b, c)``) maps the unit sphere's area element by
  ``abc |D^-1 v|``, so ``v`` uniform on the sphere is kept with probability
  ``min(a, b, c) |D^-1 v| <= 1`` (rejection); normal ``-(x / axes^2)`` normalised.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.objects.meshing import box_mesh, revolve, sphere_profile, tube
from armhand.core.objects.model import ObjectModel
from armhand.core.validation import as_positive

__all__ = ["Primitive", "Box", "Sphere", "Cylinder", "Ellipsoid", "mug"]


class Primitive(ObjectModel):
    """An analytic shape centred on its model frame: a mesh plus exact surface sampling and an
    exact coal shape."""

    def _sample_model(self, n: int, rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
        raise NotImplementedError

    def coal_shape(self) -> Any:
        """The exact coal shape, centred on the model frame (coal's shapes are centred, with a
        cylinder's axis on z, as ours)."""
        raise NotImplementedError

    @property
    def has_parts(self) -> bool:
        """A primitive is exact already: no convex parts."""
        return False

    def coal_geometry(self, convex: bool = True) -> tuple[Any, FloatArray]:
        """The exact coal shape (:meth:`coal_shape`) at ``object_in_base``; convex already, so
        ``convex`` changes nothing (exact surface and exact penetration depth either way)."""
        return self.coal_shape(), self.object_in_base.copy()

    def sample(self, n: int, rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
        """``n`` points of the exact surface, uniform by area, and their INWARD unit normals."""
        if not isinstance(n, (int, np.integer)) or n < 1:
            raise InputError("n", f"expected a positive number of samples, got {n!r}")
        p, nrm = self._sample_model(int(n), rng)
        T = self.object_in_base
        return p @ T[:3, :3].T + T[:3, 3], nrm @ T[:3, :3].T

    @property
    def centroid(self) -> FloatArray:
        """The exact centre (the model frame's origin, placed)."""
        return np.asarray(self.object_in_base[:3, 3].copy())


class Sphere(Primitive):
    """Sphere of radius ``r`` (mesh: ``segments`` meridians, ``rings`` bands)."""

    def __init__(
        self, r: float = 0.05, name: str = "sphere", segments: int = 32, rings: int = 16
    ) -> None:
        self.r = as_positive("r", r)
        v, f = revolve(sphere_profile(self.r, rings), segments)
        super().__init__(name, v, f)

    def _sample_model(self, n: int, rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
        v = rng.normal(size=(n, 3))
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        return self.r * v, -v

    def coal_shape(self) -> Any:
        """``coal.Sphere(r)``."""
        import coal

        return coal.Sphere(self.r)


class Box(Primitive):
    """Axis-aligned box with half extents ``a, b, c`` (mesh: exact, 12 triangles)."""

    def __init__(
        self, a: float = 0.05, b: float = 0.03, c: float = 0.08, name: str = "box"
    ) -> None:
        self.a, self.b, self.c = as_positive("a", a), as_positive("b", b), as_positive("c", c)
        self.half = np.array([self.a, self.b, self.c])
        v, f = box_mesh(self.half)
        super().__init__(name, v, f)

    def _sample_model(self, n: int, rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
        a, b, c = self.half
        areas = np.array([b * c, b * c, a * c, a * c, a * b, a * b])
        face = rng.choice(6, size=n, p=areas / areas.sum())
        axis, sign = face // 2, np.where(face % 2 == 0, 1.0, -1.0)
        p = rng.uniform(-1, 1, size=(n, 3)) * self.half
        p[np.arange(n), axis] = sign * self.half[axis]
        nrm = np.zeros((n, 3))
        nrm[np.arange(n), axis] = -sign
        return p, nrm

    def coal_shape(self) -> Any:
        """``coal.Box`` with sides ``2a, 2b, 2c``."""
        import coal

        return coal.Box(*(2.0 * self.half))


class Cylinder(Primitive):
    """Cylinder (a can) of radius ``r`` and half height ``h`` about z, with flat caps (mesh: a
    regular ``segments``-gon prism)."""

    def __init__(
        self, r: float = 0.035, h: float = 0.06, name: str = "cylinder", segments: int = 32
    ) -> None:
        self.r, self.h = as_positive("r", r), as_positive("h", h)
        v, f = revolve(
            [(0.0, -self.h), (self.r, -self.h), (self.r, self.h), (0.0, self.h)], segments
        )
        super().__init__(name, v, f)

    def _sample_model(self, n: int, rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
        side, cap = 2 * np.pi * self.r * 2 * self.h, np.pi * self.r**2
        kind = rng.choice(3, size=n, p=np.array([side, cap, cap]) / (side + 2 * cap))
        p = np.zeros((n, 3))
        nrm = np.zeros((n, 3))
        t = rng.uniform(0, 2 * np.pi, size=n)
        s = kind == 0
        p[s] = np.column_stack(
            [self.r * np.cos(t[s]), self.r * np.sin(t[s]), rng.uniform(-self.h, self.h, s.sum())]
        )
        nrm[s] = np.column_stack([-np.cos(t[s]), -np.sin(t[s]), np.zeros(s.sum())])
        for k, z in ((1, self.h), (2, -self.h)):
            s = kind == k
            rad = self.r * np.sqrt(rng.uniform(size=s.sum()))
            p[s] = np.column_stack([rad * np.cos(t[s]), rad * np.sin(t[s]), np.full(s.sum(), z)])
            nrm[s] = np.array([0.0, 0.0, -np.sign(z)])
        return p, nrm

    def coal_shape(self) -> Any:
        """``coal.Cylinder(r, 2h)`` (axis z). coal 3.0's specialised sphere-cylinder distance
        ignores the caps when the sphere's CENTRE is inside (it reports the radial depth; cf.
        coal-library/coal#351): it overstates the depth of a penetration that is deeper than the
        sphere's radius already; centres outside, and GJK/EPA pairs (capsules, convex meshes),
        are exact (tests/test_objects_catalogue.py)."""
        import coal

        return coal.Cylinder(self.r, 2.0 * self.h)


class Ellipsoid(Primitive):
    """Ellipsoid with semi-axes ``a, b, c`` (mesh: a scaled UV sphere)."""

    def __init__(
        self,
        a: float = 0.06,
        b: float = 0.04,
        c: float = 0.03,
        name: str = "ellipsoid",
        segments: int = 32,
        rings: int = 16,
    ) -> None:
        self.a, self.b, self.c = as_positive("a", a), as_positive("b", b), as_positive("c", c)
        self.axes = np.array([self.a, self.b, self.c])
        v, f = revolve(sphere_profile(1.0, rings), segments)
        super().__init__(name, v * self.axes, f)

    def _sample_model(self, n: int, rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
        out: list[FloatArray] = []
        need = n
        lo = float(self.axes.min())
        ratio = lo / float(self.axes.max())  # the acceptance probability is >= ratio
        for _ in range(1000):  # ~1 round: each draws enough for `need` at the worst acceptance
            v = rng.normal(size=(int(need / ratio) + 16, 3))
            v /= np.linalg.norm(v, axis=1, keepdims=True)
            keep = rng.uniform(size=len(v)) < lo * np.linalg.norm(v / self.axes, axis=1)
            out.append(v[keep][:need])
            need -= len(out[-1])
            if need == 0:
                break
        p = np.vstack(out) * self.axes
        g = -p / self.axes**2
        return p, g / np.linalg.norm(g, axis=1, keepdims=True)

    def coal_shape(self) -> Any:
        """``coal.Ellipsoid(a, b, c)`` (semi-axes)."""
        import coal

        return coal.Ellipsoid(*self.axes)


def mug(
    radius: float = 0.04,
    height: float = 0.095,
    wall: float = 0.004,
    segments: int = 32,
) -> ObjectModel:
    """A mug: a hollow cylinder with a bottom (one closed surface of revolution, a regular
    ``segments``-gon in section) and a C-shaped handle on the +x side (a closed tube whose ends lie
    inside the wall), standing on ``z = 0`` with its axis on z; metres, outward normals.

    The body's volume is ``(segments / 2) sin(2 pi / segments) (radius^2 height - (radius -
    wall)^2 (height - wall))`` (a polygonal cylinder minus its polygonal cavity).
    """
    ri = radius - wall
    profile = [(0.0, 0.0), (radius, 0.0), (radius, height), (ri, height), (ri, wall), (0.0, wall)]
    v_body, f_body = revolve(profile, segments)
    arc, tube_r, inset = 0.03, 0.006, 0.01
    # the handle's ends sit at mid-wall: radius - inset + arc cos(t0) = radius - wall / 2
    half_angle = float(np.arccos((inset - wall / 2) / arc))
    v_h, f_h = tube(np.array([radius - inset, 0.0, height / 2]), arc, tube_r, half_angle, 16, 12)
    points = np.vstack([v_body, v_h])
    faces = np.vstack([f_body, f_h + len(v_body)])
    return ObjectModel("mug", points, faces)
