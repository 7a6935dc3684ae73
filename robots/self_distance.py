r"""Self-collision distances of an arm-hand model, with their Jacobian rows.

For every **active** self-collision pair ``(A, B)`` of the configuration's collision model (the
pairs configured at construction, :func:`robots.collision.configure_self_collision`; the
virtual model carries the same pairs), :func:`self_distances` returns a
:class:`SelfDistance`:

* the signed distance ``d`` (negative: penetration depth), from coal, with the GJK/EPA
  tolerance that :class:`robots.environment.Environment` uses (``1e-10`` by default), by
  Pinocchio's ``computeDistance`` on the placements it holds (no Python transform per pair;
  every call starts from a fresh request's guesses, so the distances are bit for bit those of
  ``coal.distance`` with a new request);
* the witness points ``a`` on ``A`` and ``b`` on ``B`` and the unit normal ``n`` from ``A``
  towards ``B``, so that ``d = n^T (b - a)``;
* the distance's Jacobian row ``J_d = dd/dq = n^T (J_p(b) - J_p(a))``, with ``J_p(x)`` the
  Jacobian of the world point ``x`` as a point fixed to its own body (both bodies move). To
  first order ``d(q + dq) = d + J_d dq`` (exact wherever the closest features do not switch,
  by the envelope theorem: the witness points' sliding along the surfaces is orthogonal to
  ``n``), the row pink and mink build for their self-collision limits.

**Broad phase.** Each geometry has a bounding sphere (centre and radius of its local AABB's
circumscribed sphere, from coal); ``|c_A - c_B| - r_A - r_B`` is a lower bound on the pair's
distance, so with a finite ``max_distance`` the pairs whose bound exceeds it are skipped
before coal runs (the same pairs are returned as without the broad phase).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from armhand.core.arrays import FloatArray
from armhand.core.validation import as_positive

if TYPE_CHECKING:
    from robots.configuration import Configuration

__all__ = ["SelfDistance", "self_distances", "self_pairs", "sphere_centres", "DEFAULT_TOLERANCE"]


#: coal's GJK/EPA tolerance, as :class:`robots.environment.Environment`'s default
DEFAULT_TOLERANCE = 1e-10


@dataclass(frozen=True)
class SelfDistance:
    """The signed distance between two collision objects of the robot, with its Jacobian.

    Attributes:
        geometry_a, geometry_b: the pair's collision object names (the pair's order).
        distance: signed distance (m; negative: penetration depth).
        point_a, point_b: witness points on ``A`` and ``B`` (world frame).
        normal: unit normal from ``A`` towards ``B`` (``d = n^T (b - a)``).
        jacobian: ``dd/dq = n^T (J_p(b) - J_p(a))`` (length nv of the configuration's model;
            empty when asked for distances only).
    """

    geometry_a: str
    geometry_b: str
    distance: float
    point_a: FloatArray
    point_b: FloatArray
    normal: FloatArray
    jacobian: FloatArray


@dataclass(frozen=True)
class _Pairs:
    """A collision model's active pairs and its geometries' bounding spheres (read once)."""

    pairs: list[tuple[int, int]]
    first: NDArray[np.intp]
    second: NDArray[np.intp]
    centres: FloatArray  # (G, 3) local AABB centres
    radii: FloatArray  # (G,)


#: id(collision model) -> (model, its pairs)
_CACHE: dict[int, tuple[Any, _Pairs]] = {}

_NO_JACOBIAN = np.zeros(0)
_NO_JACOBIAN.setflags(write=False)


def _cached(gm: Any) -> _Pairs:
    entry = _CACHE.get(id(gm))
    if entry is not None and entry[0] is gm:
        return entry[1]
    pairs = [(int(cp.first), int(cp.second)) for cp in gm.collisionPairs]
    centres, radii = local_bounding_spheres(gm)
    index = np.array(pairs, dtype=np.intp).reshape(-1, 2)
    out = _Pairs(pairs, index[:, 0], index[:, 1], centres, radii)
    if len(_CACHE) >= 16:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[id(gm)] = (gm, out)
    return out


def local_bounding_spheres(gm: Any) -> tuple[FloatArray, FloatArray]:
    """``(G, 3)`` centres (in each geometry's own frame) and ``(G,)`` radii of the spheres
    circumscribing the collision geometries' local AABBs (coal), for the broad phases."""
    centres, radii = [], []
    for obj in gm.geometryObjects:
        geo = obj.geometry
        geo.computeLocalAABB()
        centres.append(np.array(geo.aabb_center, dtype=float))
        radii.append(float(geo.aabb_radius))
    return np.array(centres).reshape(-1, 3), np.array(radii)


def sphere_centres(transforms: FloatArray, local_centres: FloatArray) -> FloatArray:
    """``(G, 3)`` world centres ``R_g c_g + t_g`` of the geometries' bounding spheres, from
    their ``(G, 4, 4)`` poses (:attr:`robots.configuration.Configuration.geometry_transforms`)."""
    if len(local_centres) == 0:
        return np.zeros((0, 3))
    R = np.ascontiguousarray(transforms[:, :3, :3])
    t = np.ascontiguousarray(transforms[:, :3, 3])
    return np.einsum("gij,gj->gi", R, local_centres) + t


def witnessed_distance(
    geometry_a: Any,
    transform_a: Any,
    geometry_b: Any,
    transform_b: Any,
    request: Any,
    max_distance: float,
) -> tuple[float, FloatArray, FloatArray, FloatArray] | None:
    """The signed distance ``d`` (coal's) between two placed geometries (``transform_*``:
    their ``coal.Transform3s`` in the world frame; ``request``: a ``coal.DistanceRequest``)
    with its witnesses, ``(d, a, b, n)``: the nearest point of each geometry (world frame) and
    coal's normal from ``a`` to ``b``; ``None`` when ``d > max_distance`` (witnesses unread)."""
    import coal

    result = coal.DistanceResult()
    d = float(coal.distance(geometry_a, transform_a, geometry_b, transform_b, request, result))
    if d > max_distance:
        return None
    a = np.array(result.getNearestPoint1())
    b = np.array(result.getNearestPoint2())
    return d, a, b, np.array(result.normal)


def self_pairs(configuration: Configuration) -> list[tuple[str, str]]:
    """The active self-collision pairs of the configuration's model, by name, in row order."""
    gm = configuration.collision_model
    objs = gm.geometryObjects
    return [(str(objs[a].name), str(objs[b].name)) for a, b in _cached(gm).pairs]


#: a fresh ``coal.DistanceRequest``'s GJK starting direction and support-function hints
_FRESH_GUESS = np.array([1.0, 0.0, 0.0])
_FRESH_SUPPORT = np.array([0, 0], dtype=np.int32)


def _tune(request: Any, tol: float) -> None:
    """A pair's ``coal.DistanceRequest`` with the GJK/EPA tolerance ``tol`` and 1000
    iterations each, and a fresh request's starting guesses: Pinocchio keeps the last call's
    (``updateGuess``), which would make a distance depend on the calls before it (in its last
    bits, through GJK's path), so every call starts as a new request does."""
    if request.gjk_tolerance != tol or request.epa_tolerance != tol:
        request.gjk_tolerance = tol
        request.epa_tolerance = tol
        request.gjk_max_iterations = 1000
        request.epa_max_iterations = 1000
    request.cached_gjk_guess = _FRESH_GUESS
    request.cached_support_func_guess = _FRESH_SUPPORT


def self_distances(
    configuration: Configuration,
    max_distance: float = np.inf,
    tolerance: float = DEFAULT_TOLERANCE,
    jacobians: bool = True,
    subset: np.ndarray | None = None,
) -> list[SelfDistance]:
    """Every active self-collision pair's :class:`SelfDistance` at ``configuration`` (module
    docstring), in :func:`self_pairs` order (``subset``: only those of these indices into it).

    Args:
        configuration: the robot's configuration (physical or virtual model).
        max_distance: leave out pairs farther apart than this; the default keeps them all.
        tolerance: coal's GJK/EPA tolerance (m).
        jacobians: compute the Jacobian rows (``False``: distances only, each ``jacobian``
            an empty array; a validity check needs no more).
        subset: indices into :func:`self_pairs`' list: only these pairs (``None``: all).
    """
    import pinocchio as pin

    tol = as_positive("tolerance", tolerance)
    gm = configuration.collision_model
    cache = _cached(gm)
    objs = gm.geometryObjects
    chosen = np.arange(len(cache.pairs)) if subset is None else np.asarray(subset, dtype=np.intp)
    if np.isfinite(max_distance):
        c = sphere_centres(configuration.geometry_transforms, cache.centres)
        fa, fb = cache.first[chosen], cache.second[chosen]
        bound = np.linalg.norm(c[fa] - c[fb], axis=1) - cache.radii[fa] - cache.radii[fb]
        # the broad phase: pairs whose bound already exceeds max_distance are not measured
        chosen = chosen[bound <= max_distance]
    gd = configuration.geometry_data
    requests = gd.distanceRequests
    out = []
    for k in chosen.tolist():
        ia, ib = cache.pairs[k]
        # Pinocchio's own call: coal on the placements it holds (no Python transforms)
        _tune(requests[k], tol)
        res = pin.computeDistance(gm, gd, k)
        d = float(res.min_distance)
        if d > max_distance:
            continue
        a, b = np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2())
        n = np.array(res.normal)
        row = _NO_JACOBIAN
        if jacobians:
            Ja = configuration.point_jacobian(int(objs[ia].parentJoint), a)
            Jb = configuration.point_jacobian(int(objs[ib].parentJoint), b)
            row = n @ (Jb - Ja)
        out.append(SelfDistance(str(objs[ia].name), str(objs[ib].name), d, a, b, n, row))
    return out
