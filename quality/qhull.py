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
"""

from __future__ import annotations

import time
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError

from armhand.errors import SolverError
from armhand.validation import as_choice
from quality.contact import friction_cone_edges
from quality.grasp import Grasp
from quality.grasp_matrix import grasp_matrices
from quality.result import QualityResult
from quality.wrench_set import Metric, check_metric

__all__ = ["primitive_wrenches", "qhull_quality", "Variant"]

FloatArray = NDArray[np.float64]

#: ``"inner"`` (inscribed pyramids), ``"outer"`` (circumscribed) or ``"both"`` (a bracket).
Variant = Literal["inner", "outer", "both"]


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
            non-iterative method); above it :class:`armhand.errors.SolverError` is raised.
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
    return QualityResult(q, lo, up, q > 0, 1, time.perf_counter() - t0, "converged", u, method, mt)
