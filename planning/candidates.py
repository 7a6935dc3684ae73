r"""Contact candidates on an object: the Contact Point Analysis phase (Alg. 5.2), the Virtual
Finger's contact point (Alg. 5.4 line 3) and the neighbouring grasps of Alg. 5.5 stage 2.

**Contact Point Analysis** (Section 5.2.3). From the object's point cloud ``PC`` (a mesh is
sampled uniformly on its surface first, ``n_surface`` points with their exact normals):

1. *down-sampling* by a grid box filter whose cell is the fingertip size ``r_f`` (20 mm,
   Table 5.1): the cloud point nearest to each occupied cell's mean is kept, with its inward
   normal as the contact normal ``cn_i``;
2. *flatness* ``s_f,i``: the mean distance of the cloud points within ``r_f`` of ``cp_i`` to the
   contact plane through ``cp_i`` with normal ``cn_i`` (Fig. 5.4), ``mean_j |(p_j - cp_i) .
   cn_i|``;
3. *distance* ``s_d,i = ||cp_i - p_c||`` to the centroid ``p_c`` (the centre of mass estimate);
4. both normalised to [0, 1] with 1 the best (flattest, closest): ``(max - s) / (max - min)``;
5. the score (5.1) ``s_i = w_f s_f,i + w_d s_d,i`` with ``w_f = 2``, ``w_d = 1`` (Table 5.1);
6. the points ranked by ``s_i``, best first.

**The Virtual Finger's contact** (Section 5.2.5): the point where the thumb's contact normal,
extended through the object, leaves it on the opposite side; its normal is ``-cn_TR``.

**Neighbouring grasps** (Section 5.2.6, stage 2): the thumb keeps ``cp_TR``; each other finger
takes one of the ``k`` contact points nearest to its current fingertip whose normal makes an
obtuse angle with ``cn_TR``; every combination of distinct points is a grasp, ranked by the
tentative quality (5.4) ``tq = w_d tq_d + w_a tq_a``: ``tq_d`` the normalised closeness of the
grasp centre (mean contact) to ``p_c``, ``tq_a`` the normalised area of the contact polygon
(the triangle for three fingers; for more, the convex hull of the contacts projected on their
best-fit plane), ``w_d = w_a = 1``.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray, IntArray
from armhand.core.errors import InputError
from armhand.core.objects import ObjectModel
from armhand.core.validation import (
    as_count,
    as_points,
    as_positive,
    as_seed,
    as_unit_vector,
    as_vector,
)

__all__ = [
    "ContactSet",
    "contact_point_analysis",
    "surface_cloud",
    "major_axis",
    "virtual_finger_contact",
    "neighbour_grasps",
    "far_side_angles",
    "antipodal_first",
    "normalised_score",
    "polygon_area",
    "FINGERTIP_SIZE",
    "W_FLATNESS",
    "W_DISTANCE",
]


#: Table 5.1: fingertip size r_f (m), the grid filter's cell.
FINGERTIP_SIZE = 0.020
#: Table 5.1: weights of the flatness and distance scores in (5.1).
W_FLATNESS = 2.0
W_DISTANCE = 1.0
#: Surface samples drawn from a mesh to stand for the thesis' complete point cloud.
N_SURFACE = 4000


@dataclass(frozen=True)
class ContactSet:
    """The ranked contact candidates of one object (Alg. 5.2's output), best first.

    Attributes:
        points: ``(n, 3)`` contact points ``cp_i`` (base frame, m).
        normals: ``(n, 3)`` INWARD unit contact normals ``cn_i`` (the fingertip push directions).
        scores: ``(n,)`` the quality scores (5.1), non-increasing.
        flatness: ``(n,)`` raw flatness ``s_f`` (mean distance to the contact plane, m).
        distance: ``(n,)`` raw distance ``s_d`` to the centroid (m).
        centroid: the cloud's centroid ``p_c`` (the centre-of-mass estimate, erratum 7).
        cloud: ``(N, 3)`` the point cloud ``PC`` the candidates came from.
        cloud_normals: ``(N, 3)`` its inward unit normals.
        fingertip_size: the grid cell ``r_f`` (m).
    """

    points: FloatArray
    normals: FloatArray
    scores: FloatArray
    flatness: FloatArray
    distance: FloatArray
    centroid: FloatArray
    cloud: FloatArray
    cloud_normals: FloatArray
    fingertip_size: float

    def __len__(self) -> int:
        return len(self.points)

    @functools.cached_property
    def cloud_tree(self) -> Any:
        """A KD-tree of :attr:`cloud` (scipy ``cKDTree``), built once per contact set."""
        from scipy.spatial import cKDTree

        return cKDTree(self.cloud)

    def subset(self, keep: ArrayLike) -> ContactSet:
        """The candidates selected by a boolean mask or indices, in their ranked order."""
        k = np.asarray(keep)
        idx = np.flatnonzero(k) if k.dtype == bool else np.sort(k.astype(np.int64))
        return ContactSet(
            self.points[idx],
            self.normals[idx],
            self.scores[idx],
            self.flatness[idx],
            self.distance[idx],
            self.centroid,
            self.cloud,
            self.cloud_normals,
            self.fingertip_size,
        )


def surface_cloud(
    obj: ObjectModel, n_surface: int = N_SURFACE, seed: int = 0
) -> tuple[FloatArray, FloatArray]:
    """The point cloud ``PC`` of ``obj`` with INWARD unit normals: a cloud's own points, or
    ``n_surface`` uniform surface samples of a mesh or built-in shape (seeded, exact normals).

    Raises:
        InputError: naming ``seed`` (not an integer >= 0) or ``n_surface`` (not one >= 1)."""
    seed = as_seed("seed", seed)
    n_surface = as_count("n_surface", n_surface)
    if obj.faces is None and type(obj) is ObjectModel:
        return obj.points.copy(), -obj.outward_normals
    return obj.sample(n_surface, np.random.default_rng(seed))


def normalised_score(values: ArrayLike, larger_is_better: bool = False) -> FloatArray:
    """Values mapped linearly onto [0, 1] with 1 the best (Section 5.2.3 step 4); all equal: 1."""
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return v.copy()
    lo, hi = float(v.min()), float(v.max())
    if hi - lo <= 1e-15 * max(1.0, abs(hi)):
        return np.ones_like(v)
    s = (v - lo) / (hi - lo)
    return s if larger_is_better else 1.0 - s


def _grid_representatives(points: FloatArray, cell: float) -> IntArray:
    """Indices of one point per occupied grid cell: the point nearest to the cell's mean."""
    keys = np.floor((points - points.min(axis=0)) / cell).astype(np.int64)
    _, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    n_cells = int(inverse.max()) + 1
    sums = np.zeros((n_cells, 3))
    np.add.at(sums, inverse, points)
    means = sums / np.bincount(inverse, minlength=n_cells)[:, None]
    d = np.linalg.norm(points - means[inverse], axis=1)
    order = np.lexsort((d, inverse))  # by cell, then distance to the cell mean
    first = np.ones(len(order), dtype=bool)
    first[1:] = inverse[order[1:]] != inverse[order[:-1]]
    return np.sort(order[first])


def contact_point_analysis(
    obj: ObjectModel,
    fingertip_size: float = FINGERTIP_SIZE,
    w_flatness: float = W_FLATNESS,
    w_distance: float = W_DISTANCE,
    n_surface: int = N_SURFACE,
    seed: int = 0,
) -> ContactSet:
    """Alg. 5.2: down-sample ``PC`` by ``r_f``, score each point by (5.1), rank (module docs).

    Args:
        obj: the object (in the base frame, e.g. :meth:`ObjectModel.placed`).
        fingertip_size: ``r_f`` (m), the grid cell and the flatness neighbourhood's radius.
        w_flatness: ``w_f`` of (5.1).
        w_distance: ``w_d`` of (5.1).
        n_surface: surface samples of a mesh (the cloud that stands for ``PC``).
        seed: seed of the surface sampling.

    Raises:
        InputError: a non-positive size or weight, a seed that is not an integer >= 0 (the
            seed of every planning method, :func:`planning.plan_grasp`, enters here), or fewer
            than 4 candidates (an object smaller than about two fingertips: no three-finger
            grasp has room on it).
    """
    seed = as_seed("seed", seed)
    r_f = as_positive("fingertip_size", fingertip_size)
    w_f = float(as_vector("w_flatness", [w_flatness], 1)[0])
    w_d = float(as_vector("w_distance", [w_distance], 1)[0])
    if w_f < 0 or w_d < 0 or w_f + w_d <= 0:
        raise InputError("w_flatness", f"expected non-negative weights, not both 0: {w_f}, {w_d}")
    cloud, cloud_normals = surface_cloud(obj, n_surface, seed)
    idx = _grid_representatives(cloud, r_f)
    if len(idx) < 4:
        raise InputError(
            "object",
            f"'{obj.name}' gives {len(idx)} contact candidates at fingertip size {r_f} m "
            "(expected at least 4: the object is too small for a fingertip grasp)",
        )
    from scipy.spatial import cKDTree

    tree = cKDTree(cloud)
    cp, cn = cloud[idx], cloud_normals[idx]
    flat = np.empty(len(idx))
    for k, neighbours in enumerate(tree.query_ball_point(cp, r_f)):
        d = (cloud[neighbours] - cp[k]) @ cn[k]
        flat[k] = float(np.mean(np.abs(d)))
    centroid = cloud.mean(axis=0)
    dist = np.linalg.norm(cp - centroid, axis=1)
    score = w_f * normalised_score(flat) + w_d * normalised_score(dist)
    order = np.argsort(-score, kind="stable")
    return ContactSet(
        cp[order],
        cn[order],
        score[order],
        flat[order],
        dist[order],
        centroid,
        cloud,
        cloud_normals,
        r_f,
    )


def major_axis(points: ArrayLike) -> FloatArray:
    """The object's major axis ``m`` (Section 5.2.4): the unit principal direction of the
    largest spread of ``points``, signed so that its largest component is positive."""
    P = as_points("points", points, 3)
    w, V = np.linalg.eigh(np.cov(P.T))
    m = V[:, int(np.argmax(w))]
    return m if m[int(np.argmax(np.abs(m)))] > 0 else -m


def virtual_finger_contact(
    contacts: ContactSet, point: ArrayLike, normal: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Alg. 5.4 line 3-4: the Virtual Finger's contact point and normal.

    The line through ``point`` along ``normal`` (the thumb's inward push direction) leaves the
    object on the opposite side; of the cloud points ahead of ``point`` whose inward normals
    face back (``n . normal < 0``), the one nearest to that line (the farthest along it among
    those within ``r_f / 2`` of the line) is the exit point. The normal is ``-normal`` (the
    thesis' ``cn_v = -cn_TR``).

    Raises:
        InputError: no cloud point lies on the far side (a normal pointing out of the object).
    """
    p = as_vector("point", point, 3)
    n = as_unit_vector("normal", normal)
    rel = contacts.cloud - p
    along = rel @ n
    facing = contacts.cloud_normals @ n < 0
    ok = (along > contacts.fingertip_size / 2) & facing
    if not ok.any():
        raise InputError("normal", "points out of the object: nothing lies on the far side")
    perp = np.linalg.norm(rel[ok] - along[ok, None] * n, axis=1)
    cand = np.flatnonzero(ok)
    near = perp <= max(contacts.fingertip_size / 2, float(perp.min()) + 1e-12)
    pick = cand[near][int(np.argmax(along[cand[near]]))]
    return contacts.cloud[pick].copy(), -n


def far_side_angles(contacts: ContactSet, thumbs: ArrayLike) -> FloatArray:
    """Per thumb contact (indices into ``contacts``): the angle (rad) between the surface's
    own inward normal where the thumb's push leaves the object (the Virtual Finger's contact,
    :func:`virtual_finger_contact`) and the opposite push ``-cn_TR``; ``inf`` where the push
    has no far side. The thesis' VF takes ``-cn_TR`` as its normal; the surface's may differ."""
    idx = np.asarray(thumbs, dtype=np.int64).reshape(-1)
    out = np.full(len(idx), np.inf)
    for k, i in enumerate(idx.tolist()):
        n = contacts.normals[i]
        try:
            p_vf, _ = virtual_finger_contact(contacts, contacts.points[i], n)
        except InputError:
            continue
        m = contacts.cloud_normals[int(contacts.cloud_tree.query(p_vf)[1])]
        out[k] = float(np.arccos(np.clip(-(m @ n), -1.0, 1.0)))
    return out


def antipodal_first(contacts: ContactSet, thumbs: ArrayLike, mu: float) -> IntArray:
    """The thumb contacts ``thumbs`` (indices, in their ranked order) reordered so that those
    whose far side faces their push within the friction cone come first (both groups keep
    their order): :func:`far_side_angles` at most ``atan(mu)``, the two-contact antipodal
    condition of Nguyen (1988) for the thumb and the Virtual Finger. None is dropped.

    Measured while choosing it (``armhand bench anywhere``'s mesh track, placements 5-7, not
    the benchmark's 0-2): 12 of the 13 thumbs that gave a grasp had a far side within 10 deg
    (one 30 deg), while 56 of the 163 that gave none lay beyond 26.6 deg and took 33 s of
    their 71 s (the YCB spoon, bowl and claw hammer: pushes whose far side slants away)."""
    idx = np.asarray(thumbs, dtype=np.int64).reshape(-1)
    good = far_side_angles(contacts, idx) <= np.arctan(float(mu))
    return np.concatenate([idx[good], idx[~good]])


def polygon_area(points: ArrayLike) -> float:
    """Area of the contact polygon: a triangle's area for three points; for more, the convex
    hull's area of the points projected on their best-fit plane (0 when degenerate)."""
    P = as_points("points", points, 1)
    if len(P) < 3:
        return 0.0
    if len(P) == 3:
        return 0.5 * float(np.linalg.norm(np.cross(P[1] - P[0], P[2] - P[0])))
    c = P.mean(axis=0)
    _, _, Vt = np.linalg.svd(P - c)
    uv = (P - c) @ Vt[:2].T
    from scipy.spatial import ConvexHull, QhullError

    try:
        return float(ConvexHull(uv).volume)
    except QhullError:
        return 0.0


def neighbour_grasps(
    contacts: ContactSet,
    thumb_point: ArrayLike,
    thumb_normal: ArrayLike,
    fingertips: ArrayLike,
    k: int = 8,
    w_distance: float = 1.0,
    w_area: float = 1.0,
    max_grasps: int | None = None,
) -> list[IntArray]:
    """Alg. 5.5 stage 2: the neighbouring grasps of an initial grasp, ranked by (5.4).

    Args:
        contacts: the candidates (:func:`contact_point_analysis`).
        thumb_point: ``cp_TR``, kept by every neighbour.
        thumb_normal: ``cn_TR`` (inward).
        fingertips: ``(F - 1, 3)`` the other fingers' current fingertip positions.
        k: candidate points per finger (the nearest to its fingertip).
        w_distance: ``w_d`` of (5.4).
        w_area: ``w_a`` of (5.4).
        max_grasps: keep the best this many (``None``: all).

    Returns:
        Index arrays of length ``F - 1`` into ``contacts`` (the other fingers' points, in the
        fingers' order), best first by ``tq`` (ties kept in enumeration order).
    """
    pt = as_vector("thumb_point", thumb_point, 3)
    nt = as_unit_vector("thumb_normal", thumb_normal)
    tips = as_points("fingertips", fingertips, 1)
    if not isinstance(k, (int, np.integer)) or k < 1:
        raise InputError("k", f"expected a positive integer, got {k!r}")
    obtuse = np.flatnonzero(contacts.normals @ nt < 0)
    if obtuse.size == 0:
        return []
    choices = []
    for tip in tips:
        d = np.linalg.norm(contacts.points[obtuse] - tip, axis=1)
        choices.append(obtuse[np.argsort(d, kind="stable")[: int(k)]])
    combos = [
        np.array(c, dtype=np.int64) for c in itertools.product(*choices) if len(set(c)) == len(c)
    ]
    if not combos:
        return []
    centre_d = np.empty(len(combos))
    area = np.empty(len(combos))
    for j, c in enumerate(combos):
        P = np.vstack([pt, contacts.points[c]])
        centre_d[j] = float(np.linalg.norm(P.mean(axis=0) - contacts.centroid))
        area[j] = polygon_area(P)
    tq = w_distance * normalised_score(centre_d) + w_area * normalised_score(area, True)
    order = np.argsort(-tq, kind="stable")
    ranked = [combos[j] for j in order]
    return ranked if max_grasps is None else ranked[: int(max_grasps)]
