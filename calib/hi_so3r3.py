r"""HI-SO(3)R3 (Alg. 2.2): the decoupled discrete nonlinear estimator on SO(3) x R^3.

With :math:`e_i = b_i - (\hat R_k c_i + \hat p_k)` (2.20), the centre :math:`\bar b` of the base
points and the innovations :math:`\Delta_R = \sum_i e_i (b_i - \bar b)^\top` (2.21) and
:math:`\Delta_p = \sum_i e_i` (2.22), one step is (2.23)-(2.24), with the sign of (2.23)
corrected (see the erratum below):

.. math::
    \mathcal R = \exp\big(+\tfrac{\alpha_R}{2}(\Delta_R - \Delta_R^\top)\big), \quad
    \hat R_{k+1} = \mathcal R \hat R_k, \quad
    \hat p_{k+1} = \mathcal R(\hat p_k + \alpha_p \Delta_p - \bar b) + \bar b.

Gains: (2.30) asks :math:`0 < \alpha_R(\operatorname{tr}\mathcal M - \lambda_i) < 1` with
:math:`\mathcal M = \sum_i (b_i - \bar b)(b_i - \bar b)^\top` (2.27, 2.31), and (2.35)
:math:`0 < n\alpha_p < 1`; the defaults are Table 2.1's
:math:`\alpha_R = 1.5 / (\operatorname{tr}\mathcal M - \lambda_{min})` and
:math:`\alpha_p = 0.9/n`. The stop is the three-iteration test (:mod:`calib.convergence`).
The fixed point (:math:`\Delta_p = 0`, :math:`\Delta_R` symmetric) is the stationary point of
(2.6), i.e. the closed-form optimum of :mod:`calib.kabsch` (erratum 2).

**Erratum: the sign of (2.23).** With (2.20)-(2.21) as printed, a small rotation error
:math:`E = I + [\theta]_\times` (2.25) gives
:math:`\Delta_R - \Delta_R^\top = [(\operatorname{tr}\mathcal M\, I - \mathcal M)\theta]_\times`,
and the printed update :math:`\mathcal R = \exp(-\tfrac{\alpha_R}{2}(\Delta_R - \Delta_R^\top))`
turns (2.28) into
:math:`\theta_{k+1} = (I + \tfrac{\alpha_R}{2}(\operatorname{tr}\mathcal M\, I - \mathcal M))
\theta_k`: the truth *repels*. From a random start the printed update converges to the
180-degree flip about the eigenvector of :math:`\lambda_{min}(\mathcal M)` (checked: noise-free
data end 180 degrees off; the ReCoDE set ends at 36.7 mm RMS instead of 0.802 mm). With the
``+`` sign, :math:`\theta_{k+1} = (I - \tfrac{\alpha_R}{2}(\operatorname{tr}\mathcal M\, I -
\mathcal M))\theta_k` contracts whenever
:math:`0 < \alpha_R(\operatorname{tr}\mathcal M - \lambda_i) < 4`, which (2.30) implies (and the
measured Fig. 2.9 sweep converges up to a gain scale of 3, not 4, on a near-planar board). The
translation analysis (2.34) is unchanged. ``printed_sign=True`` runs the update as printed.

**What ``tol`` bounds, and when the result is "converged".** The three-iteration test bounds the
*steps* (the mean rotation angle and translation length of the last three updates), not the
distance to the optimum: where the contraction is slow (three points; a start near one of the
cost's saddle points, the half turns of the optimum about the principal axes) the steps are tiny
while the iterate is far off (issue 9: 2.1e-4 rad error "converged" at tol 1e-5; from random starts
on three points up to 3.0 rad). The run therefore stops only when, besides the step test, the
first-order distance to the stationary point is below ``tol``: with :math:`K = \sum_i (c_i - \bar
c)(b_i - \bar b)^\top`, :math:`N = \hat R K` (symmetric at a stationary point) and :math:`H =
\operatorname{tr}(N_s) I - N_s`, :math:`N_s = (N + N^\top)/2`, the rotation error
:math:`\hat R = \exp([\theta]_\times) R^*` is :math:`\theta \approx H^{-1}
\operatorname{vee}(N - N^\top)` and the translation error :math:`p^* - \hat p \approx \Delta_p /
n + \theta \times \hat R \bar c`; and :math:`H` is positive definite (the stationary point is the
minimum, not a saddle). Then ``converged`` means: within about ``tol`` (rad, m) of the closed-form
optimum (:mod:`calib.kabsch`).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.status import DIVERGED
from armhand.core.validation import as_positive
from calib.convergence import SolverLoop
from calib.initial_guess import initial_guess
from calib.point_pairs import PointPairs
from calib.result import Registration

__all__ = ["hi_so3r3", "hi_gains"]

#: Residuals above this (metres) mean the iteration has diverged.
_DIVERGED = 1e50

_EYE3 = np.eye(3)


def hi_gains(base: FloatArray, scale_R: float = 1.5, scale_p: float = 0.9) -> tuple[float, float]:
    """Table 2.1 gains ``alpha_R = scale_R / (tr M - lambda_min(M))``, ``alpha_p = scale_p / n``.

    ``scale_R < 1`` and ``scale_p < 1`` satisfy the sufficient bounds (2.30) and (2.35); Table 2.1
    uses 1.5 and 0.9 (the thesis' remarks: slightly above the bound still converges in practice).
    """
    d = base - base.mean(axis=0)
    M = d.T @ d  # (2.27)
    lam = np.linalg.eigvalsh(M)
    return scale_R / (float(np.trace(M)) - float(lam[0])), scale_p / len(base)


def _near_optimum(
    R: FloatArray, p: FloatArray, K: FloatArray, B: FloatArray, C: FloatArray, tol: float
) -> bool:
    """Whether ``(R, p)`` is within ``tol`` (first order) of the minimum of (2.6) (docstring)."""
    N = R @ K
    Ns = 0.5 * (N + N.T)
    H = np.trace(Ns) * np.eye(3) - Ns
    lam = np.linalg.eigvalsh(H)
    if not lam[0] > 1e-12 * max(abs(float(lam[-1])), 1e-300):
        return False  # at (or near) a saddle point of the cost: not the minimum
    g = np.array([N[2, 1] - N[1, 2], N[0, 2] - N[2, 0], N[1, 0] - N[0, 1]])
    theta = np.linalg.solve(H, g)
    n = len(B)
    dp = (B.sum(axis=0) - C.sum(axis=0) @ R.T) / n - p + np.cross(theta, R @ C.mean(axis=0))
    return bool(np.linalg.norm(theta) < tol and np.linalg.norm(dp) < tol)


def hi_so3r3(
    camera: Any,
    base: Any,
    *,
    init: str = "svd",
    R0: Any = None,
    p0: Any = None,
    alpha_R: float | None = None,
    alpha_p: float | None = None,
    tol: float = 1e-5,
    max_iterations: int = 10_000,
    time_budget_s: float = 10.0,
    rng: np.random.Generator | int | None = 0,
    record_history: bool = True,
    printed_sign: bool = False,
) -> Registration:
    """Estimate ``base ~ R camera + p`` with HI-SO(3)R3 (Alg. 2.2, update (2.23)-(2.24)).

    Args:
        camera: ``(n, 3)`` camera-frame points :math:`{}^C X_i`.
        base: ``(n, 3)`` corresponding base-frame points :math:`{}^B X_i`.
        init: ``"svd"`` (the default, Table 2.4), ``"random"`` (Table 2.1: random R_0, p_0 = 0,
            drawn from ``rng``) or ``"identity"``; ``R0``/``p0`` override it.
        R0: explicit initial rotation.
        p0: explicit initial translation.
        alpha_R: rotation gain (default Table 2.1, :func:`hi_gains`).
        alpha_p: translation gain (default ``0.9 / n``).
        tol: the tolerance sigma (rad, m) of the three-iteration test on the steps (Table 2.1 has
            1e-4; the thesis recommends 1e-5, the default) and of the first-order distance to the
            optimum (module docstring).
        max_iterations: iteration cap N (Table 2.1: 1e4).
        time_budget_s: wall-time cap.
        rng: seed (or generator) of the random start; the fixed default 0 makes default runs
            reproducible; ``None`` draws fresh entropy.
        record_history: keep per-iteration cost, dR, dp (Figs. 2.7-2.8).
        printed_sign: use (2.23) exactly as printed (diverges from the optimum; see the erratum).

    Returns:
        A :class:`Registration`; ``converged`` (status ``"converged"``) means the step test passed
        and the first-order distance to the optimum is below ``tol``; a cap stopping the loop
        gives ``"max_iterations"`` or ``"max_time"``.

    Raises:
        InputError: bad points (see :class:`calib.point_pairs.PointPairs`) or gains.
    """
    t0 = time.perf_counter()
    pairs = PointPairs.make(camera, base)
    C, B, n = pairs.camera, pairs.base, pairs.n
    R, p = initial_guess(pairs, init, R0, p0, rng)
    aR, ap = _gains(B, alpha_R, alpha_p)
    tol = as_positive("tol", tol)
    Bc = B.mean(axis=0)
    Bd = B - Bc
    Cc = C.mean(axis=0)
    Kcb = (C - Cc).T @ Bd  # cross-covariance of the stationarity test
    sign = -1.0 if printed_sign else 1.0
    loop = SolverLoop(tol, max_iterations, t0 + time_budget_s, record_history)
    while True:
        e = B - C @ R.T - p  # (2.20)
        if not float(np.abs(e).max()) < _DIVERGED:
            loop.status = DIVERGED  # gains far above (2.30)/(2.35): keep the last finite iterate
            break
        if loop.record:
            loop.hist["cost"].append(float(np.einsum("ij,ij->", e, e)) / n)
        if loop.finished():
            break
        update = _update(R, p, e, Bd, Bc, aR, ap, sign)  # (2.21)-(2.24)
        if update is None:
            loop.status = DIVERGED  # gains far above (2.30)/(2.35): keep the last finite iterate
            break
        R, p, half, step_p = update
        loop.stepped(loop.test.push(half, step_p) and _near_optimum(R, p, Kcb, B, C, tol))
    rms = math.sqrt(pairs.cost(R, p))
    return Registration.of_iterations(
        "hi_so3r3", R, p, rms, loop.k, t0, loop.status, loop.history()
    )


def _gains(B: FloatArray, alpha_R: float | None, alpha_p: float | None) -> tuple[float, float]:
    """The gains ``alpha_R``, ``alpha_p``: as given (checked positive), else Table 2.1's
    (:func:`hi_gains`)."""
    aR_def, ap_def = hi_gains(B)
    aR = aR_def if alpha_R is None else as_positive("alpha_R", alpha_R)
    ap = ap_def if alpha_p is None else as_positive("alpha_p", alpha_p)
    return aR, ap


def _update(
    R: FloatArray, p: FloatArray, e: FloatArray, Bd: FloatArray, Bc: FloatArray, aR: float,
    ap: float, sign: float,
) -> tuple[FloatArray, FloatArray, float, float] | None:  # fmt: skip
    """One step (2.21)-(2.24) from the residuals ``e`` (2.20) (``Bd``: the base points less
    their centre ``Bc``): the new ``R`` and ``p``, the step's quaternion angle and its
    translation length; ``None`` when the step is not finite (diverged)."""
    dP = e.sum(axis=0)  # (2.22)
    step = _rotation_step(e.T @ Bd, aR, sign)  # (2.21), (2.23)
    if step is None or not np.all(np.isfinite(dP)):
        return None
    Rd, th = step
    R_new = Rd @ R  # (2.23)
    p_new = Rd @ (p + ap * dP - Bc) + Bc  # (2.24)
    step_p = p_new - p
    # Quaternion angle of the step exp([w]x) is |w|/2 (= acos(q_k . q_{k+1})), |w| <= pi.
    half = min(th, 2 * math.pi - th) / 2.0 if th > math.pi else th / 2.0
    return R_new, p_new, half, float(np.linalg.norm(step_p))


def _rotation_step(DR: FloatArray, aR: float, sign: float) -> tuple[FloatArray, float] | None:
    """The factor ``exp([w]x)`` of (2.23) with ``w = vee(sign alpha_R / 2 (DR - DR^T))`` (the
    sign-corrected update; ``sign = -1``: as printed) and its angle ``|w|``; ``None`` when
    ``w`` is not finite."""
    w = sign * aR * np.array([DR[2, 1] - DR[1, 2], DR[0, 2] - DR[2, 0], DR[1, 0] - DR[0, 1]]) / 2.0
    th = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    if not math.isfinite(th):
        return None
    K = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if th < 1e-8:
        return _EYE3 + K + 0.5 * K @ K, th
    return _EYE3 + (math.sin(th) / th) * K + ((1.0 - math.cos(th)) / (th * th)) * K @ K, th
