r"""Rigid Coherent Point Drift (Myronenko & Song 2010): registration without correspondences.

The camera points :math:`y_m` are the centroids of a Gaussian mixture moved by :math:`T(y) = R y +
t` and the base points :math:`x_n` are its data. EM: the E-step posteriors

.. math:: P_{mn} = \frac{\exp(-\|x_n - T(y_m)\|^2 / 2\sigma^2)}
          {\sum_k \exp(-\|x_n - T(y_k)\|^2 / 2\sigma^2) +
          (2\pi\sigma^2)^{3/2}\frac{w}{1-w}\frac{M}{N}},

then with :math:`N_P = \mathbf 1^\top P \mathbf 1`, :math:`\mu_x = X^\top P^\top \mathbf 1 / N_P`,
:math:`\mu_y = Y^\top P \mathbf 1 / N_P`, :math:`\hat X = X - \mathbf 1\mu_x^\top`, :math:`\hat Y =
Y - \mathbf 1\mu_y^\top`, :math:`A = \hat X^\top P^\top \hat Y = U S V^\top`: :math:`R = U
\operatorname{diag}(1, 1, \det(U V^\top)) V^\top`, :math:`t = \mu_x - R\mu_y` and :math:`\sigma^2 =
\sum_{mn} P_{mn}\|x_n - T(y_m)\|^2 / (3 N_P)`. No scale (rigid hand-eye). The stop is the thesis'
three-iteration test on :math:`(R, t)`.

EM is a local method: from the identity it failed on 19 of 26 scenes (issue 9). By default it runs
from several starts (:func:`calib.initial_guess.multistart`), keeps the end point with the lowest
nearest-neighbour residual, and reports ``"local_minimum"`` when that residual is far above the
noise (:func:`calib.icp.spacing_threshold`).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.validation import as_choice, as_positive
from calib.convergence import SolverLoop
from calib.icp import _paired_cost, best_registration, unpaired_sets
from calib.initial_guess import INITS, MULTISTART, RESTARTS, solver_starts
from calib.point_pairs import PointPairs
from calib.result import Registration

__all__ = ["cpd"]


def _cpd_from(
    Y: FloatArray,
    X: FloatArray,
    R: FloatArray,
    t: FloatArray,
    w: float,
    tol: float,
    max_iterations: int,
    deadline: float,
    record_history: bool,
) -> tuple[FloatArray, FloatArray, int, str, dict[str, list[float]]]:
    """One EM run from ``(R, t)``: ``(R, t, iterations, status, history)``."""
    M, N = len(Y), len(X)
    TY = Y @ R.T + t
    d2 = ((X[None, :, :] - TY[:, None, :]) ** 2).sum(-1)  # (M, N)
    sigma2 = float(d2.sum()) / (3 * M * N)
    loop = SolverLoop(tol, max_iterations, deadline, record_history, ("sigma2",))
    loop.test.update(R, t)
    while True:
        if loop.record:
            loop.hist["cost"].append(_paired_cost(Y, X, R, t))
            loop.hist["sigma2"].append(sigma2)
        if loop.finished():
            break
        # E-step, stabilised in the log domain
        a = -d2 / (2.0 * sigma2)
        log_c = (
            1.5 * math.log(2 * math.pi * sigma2) + math.log(w / (1 - w)) + math.log(M / N)
            if w > 0
            else -math.inf
        )
        amax = np.maximum(a.max(axis=0), log_c)
        E = np.exp(a - amax)
        P = E / (E.sum(axis=0) + np.exp(log_c - amax))
        # M-step
        p1 = P.sum(axis=1)
        pt1 = P.sum(axis=0)
        Np = float(p1.sum())
        mu_x = pt1 @ X / Np
        mu_y = p1 @ Y / Np
        Xh = X - mu_x
        Yh = Y - mu_y
        A = Xh.T @ P.T @ Yh
        U, _, Vt = np.linalg.svd(A)
        D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt)) or 1.0])
        R = U @ D @ Vt
        t = mu_x - R @ mu_y
        TY = Y @ R.T + t
        d2 = ((X[None, :, :] - TY[:, None, :]) ** 2).sum(-1)
        sigma2 = max(float((P * d2).sum()) / (3.0 * Np), 1e-16)
        loop.stepped(loop.test.update(R, t))
    return R, t, loop.k, loop.status, loop.hist


def cpd(
    camera: Any,
    base: Any,
    *,
    w: float = 0.0,
    init: str = MULTISTART,
    R0: Any = None,
    p0: Any = None,
    tol: float = 1e-6,
    max_iterations: int = 1000,
    time_budget_s: float = 10.0,
    rng: np.random.Generator | int | None = 0,
    restarts: int = RESTARTS,
    noise_m: float | None = None,
    record_history: bool = True,
) -> Registration:
    """Estimate ``base ~ R camera + t`` by rigid CPD (correspondences not used).

    Args:
        camera: ``(M, 3)`` camera-frame points (the GMM centroids).
        base: ``(N, 3)`` base-frame points (the data).
        w: outlier weight in [0, 1).
        init: ``"principal_axes"`` (the default: EM from every start of
            :func:`calib.initial_guess.multistart`, keeping the lowest nearest-neighbour
            residual), ``"identity"`` (CPD's usual single start), ``"random"`` or ``"svd"``;
            ``R0``/``p0`` give a single explicit start instead.
        R0: explicit initial rotation.
        p0: explicit initial translation.
        tol: three-iteration tolerance on the change of (R, t) (rad, m); it bounds the step, not
            the error.
        max_iterations: EM iteration cap, per start.
        time_budget_s: wall-time cap, all starts together.
        rng: seed (or generator) of every random choice (random starts); the fixed default 0 makes
            default runs reproducible; ``None`` draws fresh entropy.
        restarts: random starts added to the four principal-axes ones.
        noise_m: expected residual for the local-minimum test (see
            :func:`calib.icp.spacing_threshold`).
        record_history: keep per-iteration cost, sigma2, dR, dp (of the run returned).

    Returns:
        A :class:`Registration`; ``rms`` is over row pairs when the counts agree, else to the
        nearest base points; ``iterations`` counts all starts; status ``"local_minimum"`` when the
        run passed the stopping test but its nearest-neighbour residual is above the threshold.
    """
    from scipy.spatial import cKDTree

    t0 = time.perf_counter()
    if not 0.0 <= float(w) < 1.0:
        raise InputError("w", f"must be in [0, 1), got {w}")
    init = as_choice("init", init, [MULTISTART, *INITS])
    pairs = PointPairs.make(camera, base) if init == "svd" else unpaired_sets(camera, base)
    Y, X = pairs.camera, pairs.base
    tol = as_positive("tol", tol)
    starts = solver_starts(pairs, init, R0, p0, rng, restarts)
    tree = cKDTree(X)
    deadline = t0 + time_budget_s
    return best_registration(
        "cpd",
        starts,
        lambda R, t: _cpd_from(Y, X, R, t, float(w), tol, max_iterations, deadline, record_history),
        Y,
        X,
        tree,
        noise_m,
        t0,
        record_history,
    )
