r"""The object's TRUE surface near a few query points: the nearest surface point, its inward
normal and the query point's signed distance (the verdict's measure, :mod:`planning.verdict`).

Three kinds of object (:class:`armhand.core.objects.ObjectModel`, base frame):

* **a built-in primitive** (:mod:`armhand.core.objects.shapes`): its exact coal shape. A sphere
  of radius ``rho`` at the query point ``c`` against it gives coal's signed distance ``d``
  (EPA inside) and the witness ``x`` on the shape; the signed distance of ``c`` is ``d + rho``
  and the inward normal is coal's normal from the sphere to the shape, ``(x - c) / |x - c|``
  outside, the face's inward normal on a flat face (coal 3.0's sphere-cylinder depth is too
  large once ``c`` is inside a cylinder: :meth:`Cylinder.coal_shape`).
* **a mesh** (scans need not be watertight): the exact closest point on the triangles, in numpy.
  For a triangle ``(a, b, e)`` with normal ``m = (b - a) x (e - a)``, the closest point is the
  projection ``c - ((c - a).m / |m|^2) m`` when it lies inside (all three edge tests
  ``((v_j+1 - v_j) x (p - v_j)).m >= 0``), else the nearest of the three edges' closest points
  ``v_j + clip(t, 0, 1)(v_j+1 - v_j)``. Only triangles whose bounding sphere can beat the nearest
  vertex are evaluated (``|c - g_f| - R_f <= min_v |c - v|``, ``g_f`` the centroid, ``R_f`` the
  largest vertex distance from it). The sign of the distance comes from the nearest face's
  OUTWARD normal ``n_f``: ``s = sign((c - x).n_f)``; where several faces are nearest (an edge,
  a vertex), the one most aligned with ``c - x`` (largest ``|(c - x).n_f|``) decides, and its
  ``-n_f`` is the inward normal.
* **a point cloud**: the nearest cloud point ``x`` (cKDTree), its inward normal ``-n_out(x)``
  and the signed distance from its tangent plane, ``(c - x).n_out(x)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from armhand.core.arrays import FloatArray, IntArray

if TYPE_CHECKING:
    from armhand.core.objects import ObjectModel

__all__ = ["SurfaceQuery", "nearest_surface", "mesh_nearest", "cloud_nearest"]


#: faces whose distance is within this of the nearest (m) are tied (an edge, a vertex)
TIE = 1e-9


@dataclass(frozen=True)
class SurfaceQuery:
    """The true surface near ``K`` query points.

    Attributes:
        points: ``(K, 3)`` the nearest surface point to each query point.
        normals: ``(K, 3)`` the INWARD unit normal there.
        signed_distances: ``(K,)`` each query point's signed distance (> 0 outside).
        index: ``(K,)`` the nearest face (mesh) or cloud point (cloud); -1 for a primitive.
    """

    points: FloatArray
    normals: FloatArray
    signed_distances: FloatArray
    index: IntArray


def nearest_surface(obj: ObjectModel, queries: FloatArray) -> SurfaceQuery:
    """:class:`SurfaceQuery` of ``queries`` (K, 3) on ``obj``'s true surface (module docs)."""
    from armhand.core.objects.shapes import Primitive

    if isinstance(obj, Primitive):
        return primitive_nearest(obj, queries)
    if obj.faces is not None:
        return mesh_nearest(obj, queries)
    return cloud_nearest(obj, queries)


def primitive_nearest(obj: ObjectModel, queries: FloatArray, rho: float = 1e-4) -> SurfaceQuery:
    """Nearest points of a built-in primitive's exact shape (coal, module docstring)."""
    import coal

    from robots.environment import distance_request

    shape, pose = obj.coal_geometry()
    T_obj = coal.Transform3s(pose[:3, :3], pose[:3, 3])
    ball, request = coal.Sphere(rho), distance_request()
    K = len(queries)
    X, N, S = np.zeros((K, 3)), np.zeros((K, 3)), np.zeros(K)
    for k, c in enumerate(queries):
        result = coal.DistanceResult()
        T_c = coal.Transform3s(np.eye(3), np.asarray(c, dtype=float))
        d = float(coal.distance(ball, T_c, shape, T_obj, request, result))
        X[k] = np.array(result.getNearestPoint2())
        n = np.array(result.normal, dtype=float)
        N[k] = n / np.linalg.norm(n)
        S[k] = d + rho
    return SurfaceQuery(X, N, S, np.full(K, -1, dtype=np.int64))


def _closest_on_triangles(c: FloatArray, tri: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The closest point of each triangle ``(M, 3, 3)`` to ``c`` and its distance (docstring)."""
    a, b, e = tri[:, 0], tri[:, 1], tri[:, 2]
    m = np.cross(b - a, e - a)
    mm = np.einsum("ij,ij->i", m, m)
    ok = mm > 1e-30
    s = np.where(ok, np.einsum("ij,ij->i", c - a, m) / np.where(ok, mm, 1.0), 0.0)
    p = c - s[:, None] * m
    inside = ok.copy()
    cands = []
    for v0, v1 in ((a, b), (b, e), (e, a)):
        edge = v1 - v0
        inside &= np.einsum("ij,ij->i", np.cross(edge, p - v0), m) >= 0.0
        ee = np.einsum("ij,ij->i", edge, edge)
        t = np.einsum("ij,ij->i", c - v0, edge) / np.where(ee > 0, ee, 1.0)
        cands.append(v0 + np.clip(t, 0.0, 1.0)[:, None] * edge)
    cands.append(np.where(inside[:, None], p, np.inf))
    pts = np.stack(cands, axis=1)  # (M, 4, 3)
    dist = np.linalg.norm(pts - c, axis=2)
    dist[~np.isfinite(dist)] = np.inf
    j = np.argmin(dist, axis=1)
    r = np.arange(len(tri))
    return pts[r, j], dist[r, j]


def _mesh_data(obj: ObjectModel) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Triangles, outward unit face normals, face centroids and bounding radii (cached)."""

    def compute() -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        tri = obj.points[obj.faces]
        g = tri.mean(axis=1)
        radius = np.linalg.norm(tri - g[:, None], axis=2).max(axis=1)
        return tri, obj.face_normals, g, radius

    data: tuple[FloatArray, FloatArray, FloatArray, FloatArray] = obj._cached(
        "verdict_mesh", compute
    )
    return data


def mesh_nearest(obj: ObjectModel, queries: FloatArray) -> SurfaceQuery:
    """Exact nearest points on the triangle mesh, signed by the nearest face (module docs)."""
    tri, normals, g, radius = _mesh_data(obj)
    K = len(queries)
    X, N, S = np.zeros((K, 3)), np.zeros((K, 3)), np.zeros(K)
    index = np.zeros(K, dtype=np.int64)
    for k, c in enumerate(np.asarray(queries, dtype=float)):
        ub = float(np.linalg.norm(obj.points - c, axis=1).min())
        near = np.flatnonzero(np.linalg.norm(g - c, axis=1) - radius <= ub + TIE)
        x, d = _closest_on_triangles(c, tri[near])
        tied = np.flatnonzero(d <= d.min() + TIE)
        align = np.abs(np.einsum("ij,ij->i", c - x[tied], normals[near[tied]]))
        best = tied[int(np.argmax(align))]
        f = int(near[best])
        side = 1.0 if float((c - x[best]) @ normals[f]) >= 0.0 else -1.0
        X[k], N[k], S[k], index[k] = x[best], -normals[f], side * d[best], f
    return SurfaceQuery(X, N, S, index)


def cloud_nearest(obj: ObjectModel, queries: FloatArray) -> SurfaceQuery:
    """The nearest cloud point, its inward normal and the tangent-plane distance (docstring)."""

    def compute() -> object:
        from scipy.spatial import cKDTree

        return cKDTree(obj.points)

    tree = obj._cached("verdict_tree", compute)
    _, idx = tree.query(np.asarray(queries, dtype=float))  # type: ignore[attr-defined]
    idx = np.asarray(idx, dtype=np.int64)
    x, n_out = obj.points[idx], obj.outward_normals[idx]
    s = np.einsum("ij,ij->i", np.asarray(queries) - x, n_out)
    return SurfaceQuery(x.copy(), -n_out, s, idx)
