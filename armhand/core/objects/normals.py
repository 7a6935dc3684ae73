"""Normals of raw point clouds: PCA over the k nearest neighbours, oriented outward.

**Estimation** (Hoppe et al. 1992, "Surface reconstruction from unorganized points", Sec. 3.2):
for each point ``p_i`` with neighbours ``N_i`` (its ``k`` nearest, itself included), the
covariance ``C_i = sum_{j in N_i} (p_j - m_i)(p_j - m_i)^T`` with ``m_i`` their mean; the normal
is the eigenvector of ``C_i``'s smallest eigenvalue ``l_0`` (the direction of least spread, the
normal of the least-squares plane). ``l_0 / (l_0 + l_1 + l_2)`` (the "surface variation",
0 on a plane, at most 1/3) is returned as well: it measures how flat the neighbourhood is.

**Orientation.** PCA gives an axis, not a sign. Two rules:

* ``"propagate"`` (the default; Hoppe et al. Sec. 3.3): build the k-nearest-neighbour graph with
  edge cost ``1 - |n_i . n_j|``, take its minimum spanning tree (so that signs travel across
  nearly parallel normals first and sharp edges last), fix the sign at one point per connected
  component, and walk the tree flipping each normal to agree with its parent (``n_i . n_j > 0``).
  The fixed point is the component's point farthest from the cloud's centroid ``c``: a closed
  surface lies inside the ball of that radius about ``c`` and touches it there, so its outward
  normal is ``(p - c) / |p - c|``. Right on concave objects (a mug's inner wall, the inner ring
  of a torus), as long as the sampling is dense compared with wall thickness.
* ``"centroid"``: each normal turned away from the centroid, ``n . (p - c) >= 0``. Right on
  star-shaped objects only (wrong on the inner wall of a cup); kept as the simple baseline.

Rigid motions commute with both steps (the neighbour graph, the tree and the farthest point are
invariant), so ``estimate(R P + t) = R estimate(P)``: a property test checks this.
"""

from __future__ import annotations

import numpy as np

from armhand.core.arrays import FloatArray, IntArray
from armhand.core.errors import InputError
from armhand.core.validation import as_choice, as_points

__all__ = ["estimate_normals", "pca_normals", "orient_normals", "ORIENTATIONS"]


ORIENTATIONS = ("propagate", "centroid")
#: A sensor cloud's normal neighbourhood radius, in point spacings (:func:`point_spacing`).
RADIUS_SPACINGS = 5.0
#: The normal uncertainty's factor on the plane fit's standard error (calibrated on clouds).
UNCERTAINTY_SCALE = 5.0
#: The normal uncertainty's floor (rad): the bias of a plane fit on a curved patch.
UNCERTAINTY_FLOOR = 0.0


def pca_normals(points: FloatArray, k: int) -> tuple[FloatArray, FloatArray, IntArray]:
    """Unoriented PCA normals, surface variation and the neighbour indices ``(N, k)``.

    Args:
        points: ``(N, 3)``.
        k: neighbours per point, the point itself included (``2 < k <= N``).
    """
    from scipy.spatial import cKDTree

    _, idx = cKDTree(points).query(points, k=k)
    idx = np.asarray(idx, dtype=np.int64)
    nb = points[idx]  # (N, k, 3)
    d = nb - nb.mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", d, d)
    w, v = np.linalg.eigh(cov)  # ascending eigenvalues
    total = w.sum(axis=1)
    variation = np.where(total > 0, w[:, 0] / np.where(total > 0, total, 1.0), 0.0)
    return np.ascontiguousarray(v[:, :, 0]), variation, idx


def orient_normals(
    points: FloatArray, normals: FloatArray, neighbours: IntArray, method: str = "propagate"
) -> FloatArray:
    """Signs of ``normals`` chosen outward by ``method`` (see the module docstring)."""
    as_choice("orient", method, ORIENTATIONS)
    c = points.mean(axis=0)
    out = normals.copy()
    if method == "centroid":
        flip = np.einsum("ij,ij->i", out, points - c) < 0
        out[flip] *= -1
        return out
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import (
        breadth_first_order,
        connected_components,
        minimum_spanning_tree,
    )

    n = len(points)
    rows = np.repeat(np.arange(n), neighbours.shape[1])
    cols = neighbours.ravel()
    keep = rows != cols
    rows, cols = rows[keep], cols[keep]
    # cost 1 - |n_i . n_j| (Hoppe) + the edge's slope off the tangent planes (|n . e|, e the
    # unit edge): an edge across a thin wall joins antiparallel normals (Hoppe's cost 0) but
    # runs along them; + a tiny floor (csgraph treats a zero weight as no edge)
    e = points[cols] - points[rows]
    e /= np.maximum(np.linalg.norm(e, axis=1, keepdims=True), 1e-300)
    ni, nj = out[rows], out[cols]
    cost = (
        1.0
        - np.abs(np.einsum("ij,ij->i", ni, nj))
        + 0.5 * (np.abs(np.einsum("ij,ij->i", ni, e)) + np.abs(np.einsum("ij,ij->i", nj, e)))
        + 1e-9
    )
    graph = coo_matrix((cost, (rows, cols)), shape=(n, n)).tocsr()
    graph = graph.maximum(graph.T)  # undirected
    tree = minimum_spanning_tree(graph)
    n_comp, labels = connected_components(tree, directed=False)
    support = np.abs(np.einsum("ij,ij->i", out, points - c))
    for comp in range(n_comp):
        members = np.flatnonzero(labels == comp)
        root = int(members[np.argmax(support[members])])
        if np.dot(out[root], points[root] - c) < 0:
            out[root] *= -1
        order, pred = breadth_first_order(tree, root, directed=False, return_predecessors=True)
        for i in order[1:]:
            if np.dot(out[i], out[pred[i]]) < 0:
                out[i] *= -1
    return out


def estimate_normals(
    points: object, k: int = 12, orient: str = "propagate", name: str = "points"
) -> FloatArray:
    """Outward unit normals ``(N, 3)`` of a raw point cloud (see the module docstring).

    Repeated points get the normal of their one distinct point (the estimate runs on the
    distinct points).

    Args:
        points: ``(N, 3)`` metres, at least ``k`` distinct ones.
        k: neighbours per point, itself included (``k >= 3``).
        orient: ``"propagate"`` or ``"centroid"``.
        name: the field named in errors.
    """
    as_choice("orient", orient, ORIENTATIONS)
    if not isinstance(k, (int, np.integer)) or k < 3:
        raise InputError("k", f"expected an integer >= 3 (neighbours per point), got {k!r}")
    pts = as_points(name, points, 1)
    # repeated points (merged scans, clouds resampled with replacement) would fill a point's
    # k neighbours with copies of itself, whose scatter is zero: estimate on the distinct points
    unique, inverse = np.unique(pts, axis=0, return_inverse=True)
    if len(unique) < k:
        what = "points" if len(unique) == len(pts) else f"distinct points ({len(pts)} in all)"
        raise InputError(
            name,
            f"normal estimation over k = {k} neighbours needs >= {k} {what}, got {len(unique)}",
        )
    if len(unique) == len(pts):
        unique, inverse = pts, np.arange(len(pts))
    normals, _, idx = pca_normals(unique, int(k))
    return np.asarray(orient_normals(unique, normals, idx, orient)[np.ravel(inverse)])


def neighbourhood_pca(
    points: FloatArray, k: int, min_radius: float
) -> tuple[FloatArray, FloatArray, IntArray]:
    """:func:`neighbourhood_stats` without the means."""
    w, v, counts, _ = neighbourhood_stats(points, k, min_radius)
    return w, v, counts


def neighbourhood_stats(
    points: FloatArray, k: int, min_radius: float
) -> tuple[FloatArray, FloatArray, IntArray, FloatArray]:
    """PCA over each point's neighbourhood: its ``k`` nearest (itself included) or, where
    more lie within ``min_radius``, all those.

    Returns:
        the eigenvalues ``(N, 3)`` ascending of each neighbourhood's scatter matrix
        ``sum (p_j - m)(p_j - m)^T``, the eigenvectors ``(N, 3, 3)`` (columns), the
        neighbour counts ``(N,)`` and the neighbourhood means ``m`` ``(N, 3)``.
    """
    from scipy.spatial import cKDTree

    tree = cKDTree(points)
    dk, _ = tree.query(points, k=k)
    radius = np.maximum(np.asarray(dk)[:, -1], min_radius)
    lists = tree.query_ball_point(points, radius)
    counts = np.fromiter((len(x) for x in lists), dtype=np.int64, count=len(points))
    owner = np.repeat(np.arange(len(points)), counts)
    members = np.fromiter((j for x in lists for j in x), dtype=np.int64, count=int(counts.sum()))
    nb = points[members]
    sums = np.stack([np.bincount(owner, nb[:, a], len(points)) for a in range(3)], 1)
    mean = sums / counts[:, None].astype(float)
    d = nb - mean[owner]
    cov = np.zeros((len(points), 3, 3))
    for a in range(3):
        for b in range(a, 3):
            cov[:, a, b] = cov[:, b, a] = np.bincount(owner, d[:, a] * d[:, b], len(points))
    w, v = np.linalg.eigh(cov)
    return np.maximum(w, 0.0), v, counts, mean


def smooth_points(points: FloatArray, k: int = 12, radius: float | None = None) -> FloatArray:
    """A noisy cloud's points projected onto their neighbourhoods' PCA planes: ``p' = p - ((p -
    m) . n) n`` with ``m`` the neighbourhood mean and ``n`` its normal (the neighbourhood of
    :func:`viewpoint_normals`: ``RADIUS_SPACINGS`` point spacings, at least ``k`` points). Depth
    noise along the normal shrinks by about the square root of the neighbourhood's size; a
    point stays on its own line through the plane (no re-seating, no resampling)."""
    pts = np.asarray(points, dtype=float)
    r = RADIUS_SPACINGS * point_spacing(pts) if radius is None else float(radius)
    _, vec, _, mean = neighbourhood_stats(pts, int(k), r)
    n = vec[:, :, 0]
    return np.asarray(pts - np.einsum("ij,ij->i", pts - mean, n)[:, None] * n)


def point_spacing(points: FloatArray) -> float:
    """The cloud's point spacing: the median distance from a point to its nearest other one."""
    from scipy.spatial import cKDTree

    d, _ = cKDTree(points).query(points, k=2)
    return float(np.median(np.asarray(d)[:, 1]))


def viewpoint_normals(
    points: object,
    viewpoint: object,
    k: int = 12,
    radius: float | None = None,
    name: str = "points",
) -> tuple[FloatArray, FloatArray, float]:
    """Normals of a single-view cloud oriented toward the camera, with their uncertainty.

    Returns:
        ``(normals, uncertainty, radius)``: outward unit normals ``(N, 3)`` (each with
        ``n . (viewpoint - p) >= 0``), the per-point uncertainty (rad, in ``[0, pi/2]``) and the
        neighbourhood radius used (m). See the module docstring.
    """
    pts = as_points(name, points, 1)
    v = np.asarray(viewpoint, dtype=float).reshape(3)
    if not isinstance(k, (int, np.integer)) or k < 3:
        raise InputError("k", f"expected an integer >= 3 (neighbours per point), got {k!r}")
    if len(pts) < k:
        raise InputError(name, f"normal estimation over k = {k} neighbours needs >= {k} points")
    r = RADIUS_SPACINGS * point_spacing(pts) if radius is None else float(radius)
    w, vec, counts = neighbourhood_pca(pts, int(k), r)
    normals = np.ascontiguousarray(vec[:, :, 0])
    flip = np.einsum("ij,ij->i", normals, v - pts) < 0
    normals[flip] *= -1
    return normals, normal_uncertainty(w, counts), r


def normal_uncertainty(eigenvalues: FloatArray, counts: IntArray) -> FloatArray:
    """Per-point normal uncertainty (rad) from a neighbourhood PCA (module docstring):
    ``min(pi/2, UNCERTAINTY_SCALE sqrt(l0 / (n - 3) (1/l1 + 1/l2)) + UNCERTAINTY_FLOOR)``."""
    w = np.asarray(eigenvalues, dtype=float)
    dof = np.maximum(np.asarray(counts, dtype=float) - 3.0, 1.0)
    tiny = 1e-300
    var = w[:, 0] / dof * (1.0 / np.maximum(w[:, 1], tiny) + 1.0 / np.maximum(w[:, 2], tiny))
    sigma = UNCERTAINTY_SCALE * np.sqrt(var) + UNCERTAINTY_FLOOR
    return np.asarray(np.minimum(sigma, np.pi / 2))
