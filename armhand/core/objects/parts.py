r"""A mesh as a union of small convex parts: the IK's model of a concave object (issue 19 item 5).

The IK's distance rows need signed distances (a depth inside the obstacle), which coal gives for
convex shapes only, so a mesh used to be seen as its one convex hull: a pad could come no nearer
than the hull to a surface point in a concavity (a mug's inside, a drill's grip, a scanned
bottle's slightly hollow label, 2-4 mm under its hull). :func:`convex_parts` cuts the surface
into ``K`` spatially compact patches and takes each patch's convex hull; the union of the ``K``
hulls contains the whole surface and hugs it within about a patch's sagitta ``s^2 / 8R`` (a
20 mm patch on a 35 mm radius: 1.4 mm), so a pad reaches the true surface where the hull hid it.

**Patches**: k-means (Lloyd, k-means++ seeding with a fixed seed, so the parts are a function
of the mesh alone) over the face centroids, ``K = clip(round(A / a), K_MIN, K_MAX)`` for the
surface area ``A`` and the patch area ``a = PATCH_SIZE_M^2``.

**Each part** is the convex hull of its faces' vertices together with its face centroids moved
``THICKNESS_M`` inward along their normals ``g_f - t n_f``: a flat patch gets a thickness (Qhull
needs a volume) without growing beyond the true surface.

**Depth** of a point ``p`` in the union (:meth:`ConvexParts.depths`): ``max_k d_k(p)`` with
``d_k(p) = -max_f (a_f . p + b_f)`` the depth in part ``k``'s hull (0 on it, < 0 outside), a
lower bound of the distance from ``p`` to the union's boundary where ``p`` is inside. Compiled
(:func:`union_depths`): per point, a part's facets stop as soon as its depth cannot beat the
best part so far, which leaves the value unchanged and skips most of the work (a planner asks
for the depths of thousands of candidate points in up to 48 parts).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numba import njit

from armhand.core.arrays import FloatArray, IntArray

__all__ = ["ConvexParts", "convex_parts", "union_depths", "kernel_calls", "PATCH_SIZE_M",
           "K_MIN", "K_MAX", "THICKNESS_M"]  # fmt: skip


#: a patch's side (m): its area is ``PATCH_SIZE_M ** 2``
PATCH_SIZE_M = 0.03
#: the fewest and most parts
K_MIN, K_MAX = 4, 48
#: how far each part reaches inside the surface (m)
THICKNESS_M = 0.002
#: Lloyd iterations of the k-means, and the most face centroids it is fitted on
ITERATIONS, FIT_POINTS = 30, 3000


@dataclass(frozen=True)
class ConvexParts:
    """Convex parts covering a mesh's surface (module docstring).

    Attributes:
        vertices: per part, its hull's vertices ``(V_k, 3)``.
        equations: per part, its hull's facet planes ``(F_k, 4)``: ``a . p + b <= 0`` inside.
        labels: the part of each face ``(M,)``.
    """

    vertices: tuple[FloatArray, ...]
    equations: tuple[FloatArray, ...]
    labels: IntArray

    def __len__(self) -> int:
        return len(self.vertices)

    def depths(self, points: FloatArray) -> FloatArray:
        """The depth of each point ``(K, 3)`` in the union of the parts (module docstring, m)."""
        P = np.ascontiguousarray(np.asarray(points, dtype=float).reshape(-1, 3))
        E, starts = self._stacked
        out: FloatArray = union_depths(P, E, starts)
        return out

    @cached_property
    def _stacked(self) -> tuple[FloatArray, IntArray]:
        """Every part's facet planes stacked ``(F, 4)``, and where each part's begin (``K + 1``)."""
        sizes = [len(eq) for eq in self.equations]
        starts = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        E = np.vstack(self.equations) if self.equations else np.zeros((0, 4))
        return np.ascontiguousarray(E, dtype=float), starts


@njit(cache=True)
def union_depths(P, E, starts):  # type: ignore[no-untyped-def]
    """``max_k min_{f in part k} -(a_f . p + b_f)`` for each row ``p`` of ``P`` (module
    docstring); ``E`` the stacked planes ``(a_f, b_f)``, part ``k`` the rows
    ``starts[k]:starts[k + 1]``; ``-inf`` without parts. A part's scan stops once its running
    minimum is at most the best part's depth so far (it can only fall further)."""
    n = P.shape[0]
    out = np.empty(n)
    for i in range(n):
        p0, p1, p2 = P[i, 0], P[i, 1], P[i, 2]
        best = -np.inf
        for k in range(starts.shape[0] - 1):
            m = np.inf
            for f in range(starts[k], starts[k + 1]):
                v = -(E[f, 0] * p0 + E[f, 1] * p1 + E[f, 2] * p2 + E[f, 3])
                if v < m:
                    m = v
                    if m <= best:
                        break
            if m > best:
                best = m
        out[i] = best
    return out


def kernel_calls() -> list[tuple[Any, tuple[Any, ...]]]:
    """The kernel with arguments of the types :meth:`ConvexParts.depths` gives it."""
    return [(union_depths, (np.zeros((1, 3)), np.zeros((1, 4)), np.array([0, 1])))]


def _kmeans(data: FloatArray, k: int, rng: np.random.Generator) -> IntArray:
    """Lloyd's k-means with k-means++ seeding, fitted on at most :data:`FIT_POINTS` rows of
    ``data`` drawn by ``rng``; the label (nearest centre) of every row."""
    x = data if len(data) <= FIT_POINTS else data[rng.choice(len(data), FIT_POINTS, False)]
    centres = [x[rng.integers(len(x))]]
    d2 = np.sum((x - centres[0]) ** 2, axis=1)
    for _ in range(1, k):
        total = d2.sum()
        i = int(rng.choice(len(x), p=d2 / total)) if total > 0 else int(rng.integers(len(x)))
        centres.append(x[i])
        d2 = np.minimum(d2, np.sum((x - x[i]) ** 2, axis=1))
    C = np.array(centres)
    labels = np.full(len(x), -1, dtype=np.int64)
    for _ in range(ITERATIONS):
        new = _nearest(x, C)
        if np.array_equal(new, labels):
            break
        labels = new
        for j in range(k):
            members = x[labels == j]
            if len(members):
                C[j] = members.mean(axis=0)
    return _nearest(data, C)


def _nearest(x: FloatArray, centres: FloatArray) -> IntArray:
    """The nearest centre of each row of ``x``."""
    d = (x * x).sum(1)[:, None] - 2 * x @ centres.T + (centres * centres).sum(1)[None]
    return np.argmin(d, axis=1).astype(np.int64)


def convex_parts(
    points: FloatArray, faces: IntArray, face_normals: FloatArray, areas: FloatArray
) -> ConvexParts:
    """The convex parts of a mesh (module docstring); ``face_normals`` outward, unit."""
    from scipy.spatial import ConvexHull, QhullError

    tri = points[faces]
    g = tri.mean(axis=1)
    k = int(np.clip(round(float(areas.sum()) / PATCH_SIZE_M**2), K_MIN, K_MAX))
    k = min(k, len(faces))
    labels = _kmeans(g, k, np.random.default_rng(0))
    verts, eqs = [], []
    for j in range(k):
        mine = np.flatnonzero(labels == j)
        if len(mine) == 0:
            continue
        inner = g[mine] - THICKNESS_M * face_normals[mine]
        pts = np.vstack([points[np.unique(faces[mine])], inner])
        try:
            hull = ConvexHull(pts)
        except QhullError:
            continue  # fewer than four points off one plane: no volume (left out)
        verts.append(np.ascontiguousarray(pts[hull.vertices]))
        eqs.append(np.asarray(hull.equations))
    return ConvexParts(tuple(verts), tuple(eqs), labels)
