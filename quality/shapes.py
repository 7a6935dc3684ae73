"""Test and benchmark objects: analytic shapes and meshes, and random grasps on them.

Every shape gives surface points with INWARD unit normals (the direction a finger pushes):

* :class:`Box` (half extents ``a, b, c``), :class:`Sphere` (radius ``r``), :class:`Cylinder`
  (radius ``r``, half height ``h``, axis z, with caps), :class:`Ellipsoid` (semi-axes ``a, b, c``;
  the inward normal at ``x`` is ``-(x/a^2, y/b^2, z/c^2)`` normalised), all centred at the origin;
* :class:`MeshObject`: a triangle mesh (e.g. a YCB scan, read with trimesh); points are sampled
  on faces and the inward normal is minus the (consistently wound, outward) face normal.

:func:`random_grasp` draws ``n`` contacts uniformly on the surface;
:func:`random_force_closure_grasps` keeps drawing until it has
``count`` grasps that are force closure.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armhand.core.errors import InputError
from armhand.core.validation import as_choice, as_positive
from quality.grasp import Grasp

__all__ = [
    "Shape",
    "Box",
    "Sphere",
    "Cylinder",
    "Ellipsoid",
    "MeshObject",
    "random_grasp",
    "random_force_closure_grasps",
]

FloatArray = NDArray[np.float64]


class Shape:
    """A closed surface with inward normals; ``center`` is the torque centre (its centroid)."""

    center: FloatArray = np.zeros(3)

    def sample(self, n: int, rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
        """``n`` random surface points and their inward unit normals (``(n, 3)`` each)."""
        raise NotImplementedError


@dataclass
class Sphere(Shape):
    """Sphere of radius ``r`` at the origin."""

    r: float = 0.05

    def __post_init__(self) -> None:
        self.r = as_positive("r", self.r)
        self.center = np.zeros(3)

    def sample(self, n: int, rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
        """Uniform points on the sphere; inward normal ``-x/r``."""
        v = rng.normal(size=(n, 3))
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        return self.r * v, -v


@dataclass
class Box(Shape):
    """Axis-aligned box with half extents ``a, b, c`` at the origin."""

    a: float = 0.05
    b: float = 0.03
    c: float = 0.08

    def __post_init__(self) -> None:
        self.half = np.array(
            [as_positive("a", self.a), as_positive("b", self.b), as_positive("c", self.c)]
        )
        self.center = np.zeros(3)

    def sample(self, n: int, rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
        """Uniform points on the faces (area-weighted); inward normal minus the face normal."""
        a, b, c = self.half
        areas = np.array([b * c, b * c, a * c, a * c, a * b, a * b])
        face = rng.choice(6, size=n, p=areas / areas.sum())
        axis, sign = face // 2, np.where(face % 2 == 0, 1.0, -1.0)
        p = rng.uniform(-1, 1, size=(n, 3)) * self.half
        p[np.arange(n), axis] = sign * self.half[axis]
        nrm = np.zeros((n, 3))
        nrm[np.arange(n), axis] = -sign
        return p, nrm


@dataclass
class Cylinder(Shape):
    """Cylinder of radius ``r`` and half height ``h`` about the z axis, with flat caps."""

    r: float = 0.035
    h: float = 0.06

    def __post_init__(self) -> None:
        self.r = as_positive("r", self.r)
        self.h = as_positive("h", self.h)
        self.center = np.zeros(3)

    def sample(self, n: int, rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
        """Area-weighted points on the side and the caps."""
        side, cap = 2 * np.pi * self.r * 2 * self.h, np.pi * self.r**2
        kind = rng.choice(3, size=n, p=np.array([side, cap, cap]) / (side + 2 * cap))
        p = np.zeros((n, 3))
        nrm = np.zeros((n, 3))
        t = rng.uniform(0, 2 * np.pi, size=n)
        s = kind == 0
        p[s] = np.column_stack(
            [
                self.r * np.cos(t[s]),
                self.r * np.sin(t[s]),
                rng.uniform(-self.h, self.h, size=s.sum()),
            ]
        )
        nrm[s] = np.column_stack([-np.cos(t[s]), -np.sin(t[s]), np.zeros(s.sum())])
        for k, z in ((1, self.h), (2, -self.h)):
            s = kind == k
            rad = self.r * np.sqrt(rng.uniform(size=s.sum()))
            p[s] = np.column_stack([rad * np.cos(t[s]), rad * np.sin(t[s]), np.full(s.sum(), z)])
            nrm[s] = np.array([0.0, 0.0, -np.sign(z)])
        return p, nrm


@dataclass
class Ellipsoid(Shape):
    """Ellipsoid with semi-axes ``a, b, c`` at the origin."""

    a: float = 0.06
    b: float = 0.04
    c: float = 0.03

    def __post_init__(self) -> None:
        self.axes = np.array(
            [as_positive("a", self.a), as_positive("b", self.b), as_positive("c", self.c)]
        )
        self.center = np.zeros(3)

    def sample(self, n: int, rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
        """Points ``axes * v`` for uniform unit ``v`` (not area-uniform), exact inward normals."""
        v = rng.normal(size=(n, 3))
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        p = v * self.axes
        g = -p / self.axes**2
        return p, g / np.linalg.norm(g, axis=1, keepdims=True)


class MeshObject(Shape):
    """A triangle mesh; the centre is the centroid of its vertices (erratum 7: point cloud).

    Args:
        vertices: ``(V, 3)`` vertex positions (metres).
        faces: ``(F, 3)`` vertex indices.
        name: label.
        orient: how inward normals are found. ``"winding"``: minus the face normal of a
            consistently wound mesh, the whole mesh flipped when its signed volume is negative
            (right for the YCB scans, which are consistently wound though not watertight);
            ``"centroid"``: each face normal turned towards the centroid (for meshes without a
            consistent winding; wrong on concave parts).
    """

    def __init__(
        self,
        vertices: FloatArray,
        faces: NDArray[np.int64],
        name: str = "mesh",
        orient: str = "winding",
    ) -> None:
        as_choice("orient", orient, ("winding", "centroid"))
        self.vertices = np.asarray(vertices, dtype=float)
        self.faces = np.asarray(faces, dtype=np.int64)
        self.name = name
        self.center = self.vertices.mean(axis=0)
        tri = self.vertices[self.faces]
        cr = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        area = np.linalg.norm(cr, axis=1)
        ok = area > 1e-14
        self._tri, self._area = tri[ok], area[ok]
        outward = cr[ok] / area[ok, None]
        if orient == "winding":
            signed_volume = float(np.sum(tri[:, 0] * np.cross(tri[:, 1], tri[:, 2]))) / 6.0
            self._normal = -outward if signed_volume >= 0 else outward
        else:
            to_c = self.center - self._tri.mean(axis=1)
            self._normal = np.where(
                (np.sum(outward * to_c, axis=1) < 0)[:, None], -outward, outward
            )

    @classmethod
    def load(cls, path: str | Path) -> MeshObject:
        """Read a mesh file (PLY, STL, OBJ) with trimesh (winding used when consistent)."""
        import trimesh

        p = Path(path)
        if not p.is_file():
            raise InputError("mesh", f"{p}: file not found")
        mesh: Any = trimesh.load(p, force="mesh")
        orient = "winding" if mesh.is_winding_consistent else "centroid"
        return cls(np.asarray(mesh.vertices), np.asarray(mesh.faces), p.stem, orient)

    def sample(self, n: int, rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
        """Area-weighted random points on the faces with the faces' inward normals."""
        k = rng.choice(len(self._area), size=n, p=self._area / self._area.sum())
        r1, r2 = rng.uniform(size=(2, n))
        s = np.sqrt(r1)
        t = self._tri[k]
        w0, w1, w2 = 1 - s, s * (1 - r2), s * r2
        p = w0[:, None] * t[:, 0] + w1[:, None] * t[:, 1] + w2[:, None] * t[:, 2]
        return p, self._normal[k]


def random_grasp(
    shape: Shape,
    n_contacts: int,
    rng: np.random.Generator,
    mu: float = 0.3,
    gamma: float = 0.2,
    contact: str = "hard",
) -> Grasp:
    """``n_contacts`` contacts drawn uniformly on ``shape``; torque about ``shape.center``."""
    p, nrm = shape.sample(n_contacts, rng)
    return Grasp.create(p, nrm, mu=mu, gamma=gamma, contact=contact, center=shape.center)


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
