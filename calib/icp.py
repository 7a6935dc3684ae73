r"""ICP (Besl & McKay 1992), the point-set baseline of Tables 2.2-2.4, point-to-point.

Each iteration matches every camera point :math:`c_i` to a base point :math:`b_{j(i)}` and replaces
the estimate by the closed-form optimum (:mod:`calib.kabsch`) of (2.6) over those matches:
:math:`(\hat R_{k+1}, \hat p_{k+1}) = \arg\min \sum_i \|R c_i + p - b_{j(i)}\|^2`. Matches are
either *known* (``j(i) = i``, the hand-eye case: one step reaches the optimum) or the *nearest*
neighbour of :math:`\hat R_k c_i + \hat p_k` (``scipy.spatial.cKDTree``). The stop is the thesis'
three-iteration test (:mod:`calib.convergence`), tolerance 1e-4 and cap 1e4 (Table 2.1).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armhand.validation import as_choice, as_points, as_positive
from calib.convergence import ThreeIterationTest
from calib.initial_guess import initial_guess
from calib.kabsch import kabsch_rt
from calib.point_pairs import PointPairs, check_spread
from calib.result import Registration

__all__ = ["icp", "CORRESPONDENCES", "unpaired_sets"]

FloatArray = NDArray[np.float64]

#: How ICP matches points: ``"known"`` (row i with row i) or ``"nearest"`` (k-d tree).
CORRESPONDENCES = ("known", "nearest")


def unpaired_sets(
    camera: Any, base: Any, names: tuple[str, str] = ("camera", "base")
) -> PointPairs:
    """Validate two point sets whose sizes may differ (ICP with nearest neighbours, CPD).

    Each must hold >= 3 finite, non-collinear points (``names`` label the errors). The result's
    ``camera`` and ``base`` are the sets as given (not paired).
    """
    C = as_points(names[0], camera, min_count=3)
    B = as_points(names[1], base, min_count=3)
    check_spread(names[0], C)
    check_spread(names[1], B)
    return PointPairs(C, B)


def _paired_cost(C: FloatArray, B: FloatArray, R: FloatArray, p: FloatArray) -> float:
    """(2.6) with row correspondences when the counts agree, else to the nearest base points."""
    moved = C @ R.T + p
    if len(C) == len(B):
        r = moved - B
        return float(np.einsum("ij,ij->", r, r)) / len(C)
    from scipy.spatial import cKDTree

    d, _ = cKDTree(B).query(moved)
    return float(np.mean(d**2))


def icp(
    camera: Any,
    base: Any,
    *,
    correspondence: str = "nearest",
    init: str = "random",
    R0: Any = None,
    p0: Any = None,
    tol: float = 1e-4,
    max_iter: int = 10_000,
    max_time_s: float = 10.0,
    rng: np.random.Generator | int | None = None,
    record_history: bool = True,
) -> Registration:
    """Estimate ``base ~ R camera + p`` by ICP.

    Args:
        camera: ``(n, 3)`` camera-frame points.
        base: ``(m, 3)`` base-frame points (``m = n``, row-paired, for ``"known"``).
        correspondence: ``"known"`` or ``"nearest"``.
        init: ``"random"`` (Table 2.1), ``"svd"`` (Table 2.4, needs row pairs) or ``"identity"``.
        R0: explicit initial rotation.
        p0: explicit initial translation.
        tol: three-iteration tolerance sigma (Table 2.1: 1e-4).
        max_iter: iteration cap (Table 2.1: 1e4).
        max_time_s: wall-time cap.
        rng: generator or seed for the random start.
        record_history: keep per-iteration cost, dR, dp.

    Returns:
        A :class:`Registration`. ``rms`` is the residual over row pairs when the counts agree (the
        thesis' RAE with the true correspondence), otherwise to the nearest base points.
    """
    from scipy.spatial import cKDTree

    t0 = time.perf_counter()
    correspondence = as_choice("correspondence", correspondence, list(CORRESPONDENCES))
    if correspondence == "known" or init == "svd":
        pairs = PointPairs.make(camera, base)
    else:
        pairs = unpaired_sets(camera, base)
    C, B = pairs.camera, pairs.base
    R, p = initial_guess(pairs, init, R0, p0, rng)
    tol = as_positive("tol", tol)
    tree = cKDTree(B) if correspondence == "nearest" else None
    test = ThreeIterationTest(tol)
    test.update(R, p)
    hist: dict[str, list[float]] = {"cost": [], "dR": [], "dp": [], "match_rms": []}
    status = "max_iterations"
    k = 0
    while True:
        if record_history:
            hist["cost"].append(_paired_cost(C, B, R, p))
        if k >= max_iter:
            break
        if time.perf_counter() - t0 > max_time_s:
            status = "max_time"
            break
        if tree is None:
            matched = B
        else:
            d, idx = tree.query(C @ R.T + p)
            matched = B[idx]
            if record_history:
                hist["match_rms"].append(float(np.sqrt(np.mean(d**2))))
        R, p = kabsch_rt(C, matched)
        k += 1
        done = test.update(R, p)
        if record_history:
            hist["dR"].append(test.dR)
            hist["dp"].append(test.dp)
        if done:
            status = "converged"
            if record_history:
                hist["cost"].append(_paired_cost(C, B, R, p))
            break
    rms = math.sqrt(_paired_cost(C, B, R, p))
    return Registration.of_iterations(
        "icp", R, p, rms, k, t0, status, hist if record_history else None
    )
