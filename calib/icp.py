r"""ICP (Besl & McKay 1992), the point-set baseline of Tables 2.2-2.4, point-to-point.

Each iteration matches every camera point :math:`c_i` to a base point :math:`b_{j(i)}` and replaces
the estimate by the closed-form optimum (:mod:`calib.kabsch`) of (2.6) over those matches:
:math:`(\hat R_{k+1}, \hat p_{k+1}) = \arg\min \sum_i \|R c_i + p - b_{j(i)}\|^2`. Matches are
either *known* (``j(i) = i``, the hand-eye case: one step reaches the optimum) or the *nearest*
neighbour of :math:`\hat R_k c_i + \hat p_k` (``scipy.spatial.cKDTree``). The stop is the thesis'
three-iteration test (:mod:`calib.convergence`), tolerance 1e-4 and cap 1e4 (Table 2.1).

With nearest neighbours ICP is a local method: from a poor start it stops, "converged" by the
step test, in a wrong matching (issue 9: 2.5 rad off on exact data from a random start). The
default therefore runs from several starts (the principal-axes alignments and seeded random
rotations, :func:`calib.initial_guess.multistart`), keeps the end point with the lowest
nearest-neighbour residual, and reports ``"local_minimum"`` when even that residual is far above
the noise (:func:`spacing_threshold`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.status import CONVERGED, LOCAL_MINIMUM, MAX_TIME
from armhand.core.validation import as_choice, as_points, as_positive
from calib.convergence import SolverLoop
from calib.initial_guess import INITS, MULTISTART, RESTARTS, solver_starts
from calib.kabsch import kabsch_rt
from calib.point_pairs import PointPairs, check_spread
from calib.result import Registration

__all__ = ["icp", "CORRESPONDENCES", "unpaired_sets", "spacing_threshold"]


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


def spacing_threshold(base: FloatArray, noise_m: float | None) -> float:
    """The residual RMS above which a correspondence-free fit counts as a local minimum.

    ``3 noise_m`` when the noise level is given; otherwise a quarter of the median distance from a
    base point to its nearest other base point: at the true pose the residual is the noise, far
    below the point spacing, while a wrong nearest-neighbour matching (a local minimum) leaves
    residuals of the order of the spacing.
    """
    if noise_m is not None:
        return 3.0 * as_positive("noise_m", noise_m)
    from scipy.spatial import cKDTree

    d, _ = cKDTree(base).query(base, k=2)
    return 0.25 * float(np.median(d[:, 1]))


def _match_rms(tree: Any, C: FloatArray, R: FloatArray, p: FloatArray) -> float:
    d, _ = tree.query(C @ R.T + p)
    return float(np.sqrt(np.mean(d**2)))


#: One run of an iterative solver from one start: ``(R, p, iterations, status, history)``.
Run = tuple[FloatArray, FloatArray, int, str, dict[str, list[float]]]


def best_registration(
    method: str,
    starts: list[tuple[FloatArray, FloatArray]],
    run_from: Callable[[FloatArray, FloatArray], Run],
    C: FloatArray,
    B: FloatArray,
    tree: Any | None,
    noise_m: float | None,
    t0: float,
    record_history: bool,
) -> Registration:
    """The registration of the best of ``run_from``'s runs from ``starts`` (ICP, CPD).

    The starts run in turn until one runs out of time (only the first when ``tree`` is ``None``:
    with known pairs every start reaches the same optimum). The run kept has the lowest
    nearest-neighbour RMS of the camera points ``C`` moved onto the base points ``B`` (``tree``,
    a k-d tree of ``B``; the first on ties). Its status becomes ``"local_minimum"`` when it
    converged with that RMS above :func:`spacing_threshold`; ``rms`` is the root of
    :func:`_paired_cost` and ``iterations`` count every run.
    """
    best: tuple[float, Run] | None = None
    total = 0
    for R, p in starts:
        run = run_from(R, p)
        total += run[2]
        score = _match_rms(tree, C, run[0], run[1]) if tree is not None else 0.0
        if best is None or score < best[0]:
            best = (score, run)
        if run[3] == MAX_TIME or tree is None:
            break  # out of time; with known pairs every start reaches the same optimum
    assert best is not None
    score, (R, p, _, status, hist) = best
    if tree is not None and status == CONVERGED and score > spacing_threshold(B, noise_m):
        status = LOCAL_MINIMUM
    rms = math.sqrt(_paired_cost(C, B, R, p))
    return Registration.of_iterations(
        method, R, p, rms, total, t0, status, hist if record_history else None
    )


def _icp_from(
    C: FloatArray,
    B: FloatArray,
    tree: Any,
    R: FloatArray,
    p: FloatArray,
    tol: float,
    max_iterations: int,
    deadline: float,
    record_history: bool,
) -> tuple[FloatArray, FloatArray, int, str, dict[str, list[float]]]:
    """One ICP run from ``(R, p)``: ``(R, p, iterations, status, history)``."""
    loop = SolverLoop(tol, max_iterations, deadline, record_history, ("match_rms",))
    loop.test.update(R, p)
    while True:
        if loop.record:
            loop.hist["cost"].append(_paired_cost(C, B, R, p))
        if loop.finished():
            break
        if tree is None:
            matched = B
        else:
            d, idx = tree.query(C @ R.T + p)
            matched = B[idx]
            if loop.record:
                loop.hist["match_rms"].append(float(np.sqrt(np.mean(d**2))))
        R, p = kabsch_rt(C, matched)
        loop.stepped(loop.test.update(R, p))
    return R, p, loop.k, loop.status, loop.hist


def icp(
    camera: Any,
    base: Any,
    *,
    correspondence: str = "nearest",
    init: str = MULTISTART,
    R0: Any = None,
    p0: Any = None,
    tol: float = 1e-4,
    max_iterations: int = 10_000,
    time_budget_s: float = 10.0,
    rng: np.random.Generator | int | None = 0,
    restarts: int = RESTARTS,
    noise_m: float | None = None,
    record_history: bool = True,
) -> Registration:
    """Estimate ``base ~ R camera + p`` by ICP.

    Args:
        camera: ``(n, 3)`` camera-frame points.
        base: ``(m, 3)`` base-frame points (``m = n``, row-paired, for ``"known"``).
        correspondence: ``"nearest"`` (the default) or ``"known"``.
        init: ``"principal_axes"`` (the default: run from every start of
            :func:`calib.initial_guess.multistart` and keep the lowest nearest-neighbour residual),
            ``"random"`` (Table 2.1), ``"svd"`` (Table 2.4, needs row pairs) or ``"identity"``;
            ``R0``/``p0`` give a single explicit start instead.
        R0: explicit initial rotation.
        p0: explicit initial translation.
        tol: three-iteration tolerance sigma (Table 2.1: 1e-4) on the change of the iterate (rad
            and m over the last three steps); it bounds the step, not the error.
        max_iterations: iteration cap (Table 2.1: 1e4), per start.
        time_budget_s: wall-time cap, all starts together.
        rng: seed (or generator) of every random choice (random starts); the fixed default 0 makes
            default runs reproducible; ``None`` draws fresh entropy.
        restarts: random starts added to the four principal-axes ones (``"principal_axes"``).
        noise_m: expected residual (point noise, m) for the local-minimum test; default: a
            quarter of the base points' median nearest-neighbour spacing (see
            :func:`spacing_threshold`).
        record_history: keep per-iteration cost, dR, dp (of the run returned).

    Returns:
        A :class:`Registration`. ``rms`` is the residual over row pairs when the counts agree (the
        thesis' RAE with the true correspondence), otherwise to the nearest base points.
        ``iterations`` counts all starts. With nearest neighbours, a run that passed the stopping
        test but whose nearest-neighbour residual is above the threshold has status
        ``"local_minimum"`` (not converged).
    """
    from scipy.spatial import cKDTree

    t0 = time.perf_counter()
    correspondence = as_choice("correspondence", correspondence, list(CORRESPONDENCES))
    init = as_choice("init", init, [MULTISTART, *INITS])
    if correspondence == "known" or init == "svd":
        pairs = PointPairs.make(camera, base)
    else:
        pairs = unpaired_sets(camera, base)
    C, B = pairs.camera, pairs.base
    tol = as_positive("tol", tol)
    starts = solver_starts(pairs, init, R0, p0, rng, restarts)
    tree = cKDTree(B) if correspondence == "nearest" else None
    deadline = t0 + time_budget_s
    return best_registration(
        "icp",
        starts,
        lambda R, p: _icp_from(C, B, tree, R, p, tol, max_iterations, deadline, record_history),
        C,
        B,
        tree,
        noise_m,
        t0,
        record_history,
    )
