"""A simulated depth camera: single-view partial clouds of a mesh, in the robot's base frame.

:func:`render_cloud` casts one ray per pixel of a pinhole camera (:class:`DepthCamera`) at a
mesh :class:`~armhand.core.objects.model.ObjectModel` already placed in the base frame, keeps the
first hit of each ray, moves it along its ray by Gaussian noise (a time-of-flight or stereo
sensor's error is mostly in depth) and drops the rays that hit nothing or the table (a point at
``z <= table_height + table_margin_m``, as a table-plane removal would). What comes back
(:class:`SensorCloud`) holds the noisy points for the planner and, for tests, the true hit
points, the true (outward) face normals there and the rays.

**Rays.** The camera looks from ``position`` at ``target``; its image plane, at unit distance
along the view axis ``f``, is spanned by ``r`` (horizontal: ``f x z``, or ``f x x`` when looking
straight down or up) and ``u = r x f``. Pixels form a square grid in that plane with spacing
``ray_spacing_m / D`` (``D = |target - position|``), so neighbouring rays are ``ray_spacing_m``
apart where they pass the target. The field of view is the object's own: the grid covers the
projection of the mesh's vertices (plus one pixel), so every ray that can hit the object is cast.

**Intersection** (Moller and Trumbore 1997, "Fast, minimum storage ray-triangle intersection"):
for ray ``o + t d`` and triangle ``(a, b, c)``, ``e1 = b - a``, ``e2 = c - a``, ``p = d x e2``,
``det = e1 . p``; ``s = o - a``, ``u = s . p / det``, ``q = s x e1``, ``v = d . q / det``,
``t = e2 . q / det``; a hit where ``det != 0``, ``u, v >= 0``, ``u + v <= 1`` and ``t > 0``. Only
the (ray, triangle) pairs whose pixel lies in the triangle's projected bounding box are tested (a
rasterisation of the triangles' boxes onto the pixel grid), so the cost is the number of such
pairs, a few per triangle at the default spacing, not rays x triangles. No ``rtree``/``embree``.

The benchmark cameras, in the base frame, each looking at the object's centre: :data:`SIDE_CAMERA`
(1.1 m in front, 0.6 m up) and :data:`TOP_CAMERA` (0.9 m straight above the base).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray, IntArray
from armhand.core.errors import InputError
from armhand.core.objects.model import ObjectModel
from armhand.core.validation import as_nonnegative, as_positive, as_vector

__all__ = [
    "DepthCamera",
    "SensorCloud",
    "render_cloud",
    "camera_looking_at",
    "SIDE_CAMERA",
    "TOP_CAMERA",
    "TABLE_MARGIN_M",
]


#: The side benchmark camera's position (m, base frame).
SIDE_CAMERA = (1.1, 0.0, 0.6)
#: The top benchmark camera's position (m, base frame).
TOP_CAMERA = (0.0, 0.0, 0.9)
#: Points this close above the table plane (m) are taken as the table and dropped.
TABLE_MARGIN_M = 0.002


@dataclass(frozen=True)
class DepthCamera:
    """A pinhole depth camera (metres, base frame).

    Args:
        position: the optical centre (3,).
        target: the point looked at (3,), not ``position``.
        ray_spacing_m: the distance between neighbouring rays where they pass ``target``.
        noise_m: the standard deviation of the Gaussian noise along each ray (0: exact).
    """

    position: tuple[float, float, float] | FloatArray
    target: tuple[float, float, float] | FloatArray
    ray_spacing_m: float = 0.002
    noise_m: float = 0.0015

    def __post_init__(self) -> None:
        pos = as_vector("camera position", self.position, 3)
        tgt = as_vector("camera target", self.target, 3)
        if np.linalg.norm(tgt - pos) < 1e-6:
            raise InputError("camera target", "coincides with the camera position")
        object.__setattr__(self, "position", pos)
        object.__setattr__(self, "target", tgt)
        object.__setattr__(
            self, "ray_spacing_m", as_positive("camera ray_spacing_m", self.ray_spacing_m)
        )
        object.__setattr__(self, "noise_m", as_nonnegative("camera noise_m", self.noise_m))

    def frame(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The unit view axis ``f`` and the image plane's axes ``r``, ``u`` (module docstring)."""
        pos, tgt = np.asarray(self.position), np.asarray(self.target)
        f = (tgt - pos) / np.linalg.norm(tgt - pos)
        ref = np.array([0.0, 0.0, 1.0]) if abs(f[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
        r = np.cross(f, ref)
        r /= np.linalg.norm(r)
        return f, r, np.cross(r, f)


def camera_looking_at(
    position: ArrayLike, obj: ObjectModel, ray_spacing_m: float = 0.002, noise_m: float = 0.0015
) -> DepthCamera:
    """A :class:`DepthCamera` at ``position`` looking at the centre of ``obj``'s bounding box."""
    lo, hi = obj.bounds
    return DepthCamera(as_vector("camera position", position, 3), (lo + hi) / 2, ray_spacing_m,
                       noise_m)  # fmt: skip


@dataclass(frozen=True)
class SensorCloud:
    """What :func:`render_cloud` saw: one row per kept ray.

    Attributes:
        points: the noisy points ``(N, 3)`` (the sensor's output).
        viewpoint: the camera position (3,).
        true_points: the exact first hits ``(N, 3)``.
        true_normals: the outward unit normals of the hit faces ``(N, 3)``.
        faces: the hit face of each ray ``(N,)``.
        directions: the unit ray directions ``(N, 3)``.
        noise: the signed noise added along each ray ``(N,)`` (m).
        rays: how many rays were cast (kept or not).
    """

    points: FloatArray
    viewpoint: FloatArray
    true_points: FloatArray
    true_normals: FloatArray
    faces: IntArray
    directions: FloatArray
    noise: FloatArray
    rays: int

    def to_object(
        self, name: str = "sensor", table_height: float = 0.0, complete: bool = True
    ) -> ObjectModel:
        """The noisy cloud as a sensor :class:`ObjectModel` (:meth:`ObjectModel.from_sensor`;
        ``complete``: its hidden back completed by symmetry where that fits)."""
        return ObjectModel.from_sensor(
            self.points, self.viewpoint, name=name, table_height=table_height, complete=complete
        )


def render_cloud(
    obj: ObjectModel,
    camera: DepthCamera,
    rng: np.random.Generator,
    table_height: float = 0.0,
    table_margin_m: float = TABLE_MARGIN_M,
) -> SensorCloud:
    """Ray-cast the mesh ``obj`` (base frame) from ``camera`` (module docstring).

    Deterministic for a seeded ``rng`` (one normal draw per hit ray, in pixel order).

    Raises:
        InputError: ``obj`` is not a mesh, or lies (partly) behind the camera.
    """
    if obj.faces is None:
        raise InputError(f"object '{obj.name}'", "render_cloud needs a mesh, got a point cloud")
    table_height = float(table_height)
    o = np.asarray(camera.position, dtype=float)
    f, r, u = camera.frame()
    rel = obj.points - o
    depth = rel @ f
    if depth.min() <= 1e-6:
        raise InputError("camera position", f"object '{obj.name}' is not wholly in front of it")
    # image-plane coordinates (unit focal length) of every vertex
    uv = np.column_stack([rel @ r, rel @ u]) / depth[:, None]
    step = camera.ray_spacing_m / float(np.linalg.norm(np.asarray(camera.target) - o))
    lo = np.floor(uv.min(axis=0) / step) - 1
    hi = np.ceil(uv.max(axis=0) / step) + 1
    nx, ny = (hi - lo + 1).astype(int)
    gi = np.arange(nx) + lo[0]
    gj = np.arange(ny) + lo[1]
    # ray of pixel (i, j): f + (gi[i] r + gj[j] u) step, normalised; pixel id = i * ny + j
    tri = obj.faces
    tuv = uv[tri]  # (M, 3, 2)
    i0 = np.maximum(np.floor(tuv[:, :, 0].min(axis=1) / step) - lo[0], 0).astype(np.int64)
    i1 = np.minimum(np.ceil(tuv[:, :, 0].max(axis=1) / step) - lo[0], nx - 1).astype(np.int64)
    j0 = np.maximum(np.floor(tuv[:, :, 1].min(axis=1) / step) - lo[1], 0).astype(np.int64)
    j1 = np.minimum(np.ceil(tuv[:, :, 1].max(axis=1) / step) - lo[1], ny - 1).astype(np.int64)
    wi, wj = i1 - i0 + 1, j1 - j0 + 1
    count = wi * wj
    face = np.repeat(np.arange(len(tri)), count)
    # the k-th pair of face m is pixel (i0 + k // wj, j0 + k % wj)
    k = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    pi = i0[face] + k // wj[face]
    pj = j0[face] + k % wj[face]
    pixel = pi * ny + pj
    d = f + (gi[pi, None] * r + gj[pj, None] * u) * step
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    t = _moller_trumbore(o, d, obj.points, tri[face])
    hit = np.isfinite(t)
    pixel, face, t, d = pixel[hit], face[hit], t[hit], d[hit]
    # first hit per pixel: sort by (pixel, t), keep the first of each pixel
    order = np.lexsort((t, pixel))
    pixel, face, t, d = pixel[order], face[order], t[order], d[order]
    first = np.ones(len(pixel), dtype=bool)
    first[1:] = pixel[1:] != pixel[:-1]
    face, t, d = face[first], t[first], d[first]
    true_points = o + t[:, None] * d
    noise = rng.normal(0.0, camera.noise_m, size=len(t)) if camera.noise_m > 0 else np.zeros(len(t))
    points = o + (t + noise)[:, None] * d
    keep = (true_points[:, 2] > table_height + table_margin_m) & (
        points[:, 2] > table_height + table_margin_m
    )
    normals = obj.face_normals[face]
    return SensorCloud(
        points=points[keep],
        viewpoint=o.copy(),
        true_points=true_points[keep],
        true_normals=normals[keep],
        faces=face[keep],
        directions=d[keep],
        noise=noise[keep],
        rays=int(nx * ny),
    )


def _moller_trumbore(
    o: FloatArray, d: FloatArray, vertices: FloatArray, tri: IntArray, chunk: int = 200_000
) -> FloatArray:
    """Ray parameter ``t`` of the hit of ray ``o + t d[i]`` with triangle ``tri[i]`` (``inf``
    where it misses; module docstring), in chunks of ``chunk`` pairs."""
    out = np.full(len(d), np.inf)
    for s in range(0, len(d), chunk):
        dd = d[s : s + chunk]
        a, b, c = (vertices[tri[s : s + chunk, j]] for j in range(3))
        e1, e2 = b - a, c - a
        p = np.cross(dd, e2)
        det = np.einsum("ij,ij->i", e1, p)
        ok = np.abs(det) > 1e-18
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        sv = o - a
        uu = np.einsum("ij,ij->i", sv, p) * inv
        q = np.cross(sv, e1)
        vv = np.einsum("ij,ij->i", dd, q) * inv
        tt = np.einsum("ij,ij->i", e2, q) * inv
        good = ok & (uu >= 0) & (vv >= 0) & (uu + vv <= 1) & (tt > 1e-9)
        out[s : s + chunk] = np.where(good, tt, np.inf)
    return out
