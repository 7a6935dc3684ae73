"""The Qhull-m baseline (Ferrari and Canny; thesis Section 3.4.1), inscribed and circumscribed.

Each friction cone is replaced by an m-sided pyramid (:func:`quality.contact.friction_cone_edges`)
at unit normal force, giving the primitive wrenches ``PW_i = {G_i f_k}`` (3.51, 3.52). The grasp
wrench set is approximated by

* L-inf: the Minkowski sum of the per-contact polytopes ``conv({0} u PW_i)`` (every combination of
  one primitive wrench or zero per contact);
* L1: ``conv({0} u PW_1 u ... u PW_N)``;

and Q is the smallest distance from the origin to a facet of its convex hull (scipy's Qhull), or 0
when the origin is not inside. With INSCRIBED pyramids the polytope lies inside the exact wrench set
(so ``Q_inner(m) <= Q``); with CIRCUMSCRIBED pyramids (edge radius ``mu / cos(pi/m)``) it
contains it (``Q <= Q_outer(m)``), so the two bracket the exact Q and close on it as m grows. (The
thesis used the inscribed form only; its Table 3.2-3.4 values swing with m because of it.)

The Minkowski sum is built one contact at a time, keeping only the hull vertices of each partial
sum once it is full-dimensional: mathematically the same polytope as all ``(m+1)^N`` combinations,
far fewer points.

**Cost.** The method is not iterative: its cost is fixed by the number of points of the sum,
``P = (k m + 1)^N`` for L-inf (``k = 1`` hard, ``2`` soft: a soft contact's pyramid has ``2m``
edges) and ``N k m + 1`` for L1, and grows without bound in ``m`` and ``N`` (seconds at
``N = 4, m = 8``, minutes at ``N = 5``). :func:`qhull_cost_s` estimates the wall time from ``P``
before anything runs, so that callers (the ``armhand quality`` command, the benchmark) can refuse
or budget a run.
"""

from __future__ import annotations

import math
import time
from typing import Literal

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from armhand.core.arrays import FloatArray
from armhand.core.errors import SolverError
from armhand.core.status import CONVERGED
from armhand.core.validation import as_choice
from quality.contact import friction_cone_edges
from quality.grasp import Grasp
from quality.grasp_matrix import grasp_matrices
from quality.result import QualityResult
from quality.wrench_set import Metric, check_metric

__all__ = ["primitive_wrenches", "qhull_quality", "qhull_points", "qhull_cost_s", "Variant"]


#: ``"inner"`` (inscribed pyramids), ``"outer"`` (circumscribed) or ``"both"`` (a bracket).
Variant = Literal["inner", "outer", "both"]


#: Fit of the wall time ``t`` (s) of one Qhull-m hull (inner or outer) to the point count ``P``
#: of :func:`qhull_points`: ``ln t = a0 + a1 ln P + a2 (ln P)^2``, least squares over 21 runs on
#: this project's machine (2 shared cores; random box grasps and box_grasp, hard and soft, 2 to 5
#: contacts, m = 3 to 10, P = 64 to 83521). Single runs lie within a factor of about 2 of it
#: (box_grasp's symmetric 4-contact grasp at m = 8: 11 to 18 s against 10 s estimated).
_COST_FIT = (-12.85, 2.459, -0.0837)

#: Above the ``ln P`` where the fit's slope falls to 1, the estimate grows linearly in ``P`` (every
#: point is read at least once), which keeps it increasing and not optimistic for large sums.
_LINEAR_FROM = (1.0 - _COST_FIT[1]) / (2.0 * _COST_FIT[2])


def qhull_points(
    n_contacts: int, m: int, contact: str = "hard", metric: Metric | str = "linf"
) -> int:
    """Points of the Qhull-m polytope before any reduction: ``(k m + 1)^N`` (L-inf), ``N k m + 1``.

    ``k = 2`` for a soft contact (its pyramid has ``2 m`` edges, :func:`primitive_wrenches`),
    else 1; the ``+ 1`` is the origin (zero force) of each contact's ``conv({0} u PW_i)``.
    """
    k = 2 if contact == "soft" else 1
    if check_metric("metric", metric) == "l1":
        return n_contacts * k * m + 1
    return (k * m + 1) ** n_contacts


def qhull_cost_s(
    n_contacts: int,
    m: int,
    contact: str = "hard",
    metric: Metric | str = "linf",
    variant: Variant | str = "inner",
) -> float:
    """Estimated wall time (s) of :func:`qhull_quality` (``_COST_FIT`` of :func:`qhull_points`).

    Increasing in ``m`` and in ``n_contacts``; ``variant="both"`` costs two hulls. An estimate on
    this project's reference machine, for refusing or budgeting runs, not a promise.
    """
    as_choice("variant", variant, ("inner", "outer", "both"))
    a0, a1, a2 = _COST_FIT
    lp = math.log(qhull_points(n_contacts, m, contact, metric))
    l1 = min(lp, _LINEAR_FROM)
    one = math.exp(a0 + a1 * l1 + a2 * l1 * l1 + (lp - l1))
    return 2.0 * one if variant == "both" else one


def primitive_wrenches(grasp: Grasp, m: int, circumscribed: bool = False) -> FloatArray:
    """Primitive wrenches ``G_i f_k`` (3.51/3.52): ``(N, m, 6)`` (hard) or ``(N, 2m, 6)`` (soft)."""
    edges = friction_cone_edges(
        grasp.mu, m, circumscribed, gamma=grasp.gamma if grasp.contact == "soft" else None
    )
    return np.einsum("idk,pk->ipd", grasp_matrices(grasp), edges)


def _hull(points: FloatArray) -> ConvexHull:
    try:
        return ConvexHull(points)
    except QhullError:
        return ConvexHull(points, qhull_options="QJ")


def _hull_vertices(points: FloatArray) -> FloatArray:
    try:
        return points[ConvexHull(points).vertices]
    except (QhullError, ValueError):
        return points  # not yet full-dimensional


def _polytope_points(prims: FloatArray, metric: Metric, max_points: int) -> FloatArray:
    zero = np.zeros((1, 6))
    if metric == "l1":
        return np.vstack([zero, prims.reshape(-1, 6)])
    S = zero
    for Pi in prims:
        if len(S) * (len(Pi) + 1) > max_points:
            raise SolverError(
                f"Qhull-m: the Minkowski sum would have {len(S) * (len(Pi) + 1)} points "
                f"(max_points={max_points}); use fewer edges or the exact method"
            )
        opts = np.vstack([zero, Pi])
        S = (S[:, None, :] + opts[None, :, :]).reshape(-1, 6)
        if len(S) > 64:
            S = _hull_vertices(S)
    return S


def _q_of_hull(points: FloatArray) -> tuple[float, FloatArray | None]:
    try:
        hull = _hull(points)
    except (QhullError, ValueError):
        return 0.0, None  # lower-dimensional: the origin is on the boundary
    off = -hull.equations[:, 6]
    j = int(np.argmin(off))
    # below Qhull's precision (and its joggle, QJ) the origin counts as on the boundary
    tiny = 1e-9 * float(np.abs(points).max())
    return (float(off[j]) if off[j] > tiny else 0.0), hull.equations[j, :6].copy()


def qhull_quality(
    grasp: Grasp,
    m: int = 8,
    metric: Metric | str = "linf",
    variant: Variant | str = "inner",
    max_points: int = 400_000,
) -> QualityResult:
    """Q-distance by the Qhull-m method with m-sided pyramids.

    Args:
        grasp: the grasp.
        m: pyramid sides (>= 3; the thesis used 5, 8, 9, 10, 13, 15, 17).
        metric: ``"linf"`` or ``"l1"``.
        variant: ``"inner"`` (the classic method: inscribed pyramids, ``q = lower = upper``),
            ``"outer"`` (circumscribed) or ``"both"`` (``q = lower`` = inner, ``upper`` = outer:
            a bracket of the exact Q).
        max_points: cap on the points of a partial Minkowski sum (the cost cap of this
            non-iterative method); above it :class:`armhand.core.errors.SolverError` is raised.
    """
    mt = check_metric("metric", metric)
    as_choice("variant", variant, ("inner", "outer", "both"))
    t0 = time.perf_counter()
    vals: dict[str, tuple[float, FloatArray | None]] = {}
    for name, circ in (("inner", False), ("outer", True)):
        if variant in (name, "both"):
            pts = _polytope_points(primitive_wrenches(grasp, m, circ), mt, max_points)
            vals[name] = _q_of_hull(pts)
    if variant == "both":
        lo, u = vals["inner"]
        up = vals["outer"][0]
        q, method = lo, f"qhull-{m}-bracket"
    else:
        q, u = vals[str(variant)]
        lo = up = q
        method = f"qhull-{m}" + ("-outer" if variant == "outer" else "")
    return QualityResult(q, lo, up, q > 0, 1, time.perf_counter() - t0, CONVERGED, u, method, mt)
