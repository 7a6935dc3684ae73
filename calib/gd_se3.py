r"""GD-SE(3) (Alg. 2.1): Riemannian gradient descent on SE(3) with the AdaDelta step size.

For the cost (2.6) and homogeneous points :math:`C_i = [c_i; 1]`, :math:`B_i = [b_i; 1]`, the
right-invariant gradient (2.17) is :math:`\operatorname{grad} f = \hat T\, \mathbb P(U)` with

.. math:: U = \frac{2}{n}\sum_i (C_i - \hat T^{-1} B_i) C_i^\top

and :math:`\mathbb P` the projection (2.14) onto se(3) (skew part of the 3x3 block, the top-right
column, zero last row). The update (2.18) is
:math:`\hat T_{k+1} = \hat T_k \exp(-\alpha\, \hat T_k^{-1} \operatorname{grad} f)
= \hat T_k \exp(-\alpha\, \mathbb P(U))`, with AdaDelta's scalar rate (2.19):
:math:`E[g^2] \leftarrow \rho E[g^2] + (1-\rho) g^2`,
:math:`\alpha = \sqrt{(E[\Delta x^2] + \tau)/(E[g^2] + \tau)}`,
:math:`E[\Delta x^2] \leftarrow \rho E[\Delta x^2] + (1-\rho)(\alpha g)^2`, where
:math:`g = \|\operatorname{grad} f\|_F` (Alg. 2.1 lines 20-21). The thesis gives no values for
:math:`\rho, \tau`; the defaults are AdaDelta's (Zeiler 2012: 0.95 and 1e-6).

**Step cap (a deviation, needed for convergence).** As both AdaDelta accumulators decay near the
optimum, :math:`\alpha \to 1`. Near the optimum the twist :math:`\xi` of the error evolves as
:math:`\xi \leftarrow (I - \alpha D H)\xi` with :math:`H = \frac{2}{n}\sum_i J_i^\top J_i`,
:math:`J_i = [-[c_i]_\times, I]` and :math:`D = \operatorname{diag}(\tfrac12 I, I)` (the
Frobenius metric (2.10) counts a rotation twice), which is stable only for
:math:`\alpha < 2/L`, :math:`L = \lambda_{max}(D^{1/2} H D^{1/2}) > 2`. Run as printed, Alg. 2.1
then settles into a limit cycle (checked: a board at 0.5 m stalls at 247 mm RMS after 1e6
iterations). The rate is therefore capped at :math:`1/L` (:func:`gd_step_cap`; ``alpha_max``;
``float("inf")`` runs the printed algorithm).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.frames import se3_exp
from armhand.core.status import DIVERGED
from armhand.core.validation import as_positive
from calib.convergence import SolverLoop
from calib.initial_guess import initial_guess
from calib.point_pairs import PointPairs
from calib.result import Registration

__all__ = ["gd_se3", "gd_step_cap"]


def gd_step_cap(camera: FloatArray) -> float:
    """``1/L``: the largest safe GD-SE(3) rate for these camera points (see the module
    docstring)."""
    n = len(camera)
    sq = float(np.einsum("ij,ij->", camera, camera))
    H = np.zeros((6, 6))
    H[:3, :3] = sq * np.eye(3) - camera.T @ camera  # sum [c]x^T [c]x
    s = camera.sum(axis=0)
    Ks = np.array([[0.0, -s[2], s[1]], [s[2], 0.0, -s[0]], [-s[1], s[0], 0.0]])
    H[:3, 3:] = Ks  # sum -[c]x^T = sum [c]x
    H[3:, :3] = Ks.T
    H[3:, 3:] = n * np.eye(3)
    H *= 2.0 / n
    d = np.sqrt(np.array([0.5, 0.5, 0.5, 1.0, 1.0, 1.0]))
    L = float(np.linalg.eigvalsh(d[:, None] * H * d[None, :])[-1])
    return 1.0 / L


def _rate_cap(alpha_max: float) -> float:
    """``alpha_max`` checked: a float > 0, or ``inf`` (no cap: the printed Alg. 2.1)."""
    if isinstance(alpha_max, (int, float)) and alpha_max == math.inf:
        return math.inf
    return as_positive("alpha_max", alpha_max)


def gd_se3(
    camera: Any,
    base: Any,
    *,
    init: str = "svd",
    R0: Any = None,
    p0: Any = None,
    tol: float = 1e-7,
    max_iterations: int = 1_000_000,
    time_budget_s: float = 60.0,
    rho: float = 0.95,
    tau: float = 1e-6,
    alpha_max: float | None = None,
    rng: np.random.Generator | int | None = 0,
    record_history: bool = True,
) -> Registration:
    """Estimate ``base ~ R camera + p`` with GD-SE(3) (Alg. 2.1, gradient (2.17), update (2.18)).

    Args:
        camera: ``(n, 3)`` camera-frame points.
        base: ``(n, 3)`` corresponding base-frame points.
        init: ``"svd"`` (the default), ``"random"`` (Table 2.1, drawn from ``rng``) or
            ``"identity"``; ``R0``/``p0`` override it.
        R0: explicit initial rotation.
        p0: explicit initial translation.
        tol: tolerance sigma of the three-iteration test (Table 2.1: 1e-7) on the steps (rad, m):
            it bounds the change over the last three iterations, not the error.
        max_iterations: iteration cap N (Table 2.1: 1e6).
        time_budget_s: wall-time cap.
        rho: AdaDelta decay constant.
        tau: AdaDelta smoothing term.
        alpha_max: cap on the AdaDelta rate (default ``1/L``, see the module docstring;
            ``float("inf")`` for the printed Alg. 2.1).
        rng: seed (or generator) of the random start; the fixed default 0 makes default runs
            reproducible; ``None`` draws fresh entropy.
        record_history: keep per-iteration cost, dR, dp.

    Returns:
        A :class:`Registration`; ``converged`` is ``False`` when a cap stopped the loop.
    """
    t0 = time.perf_counter()
    pairs = PointPairs.make(camera, base)
    C, B, n = pairs.camera, pairs.base, pairs.n
    R, p = initial_guess(pairs, init, R0, p0, rng)
    tol = as_positive("tol", tol)
    rho = as_positive("rho", rho)
    tau = as_positive("tau", tau)
    a_max = gd_step_cap(C) if alpha_max is None else _rate_cap(alpha_max)
    loop = SolverLoop(tol, max_iterations, t0 + time_budget_s, record_history, ("alpha",))
    Eg2 = 0.0
    Edx2 = 0.0
    while True:
        Bl = (B - p) @ R  # rows R^T (b_i - p): the base points in the current camera estimate
        r = C - Bl  # top 3 entries of C_i - T^-1 B_i (the 4th is 0)
        if not float(np.abs(r).max()) < 1e50:
            loop.status = DIVERGED
            break
        if loop.record:
            loop.hist["cost"].append(float(np.einsum("ij,ij->", r, r)) / n)
        if loop.capped():
            break
        om, v, g2 = _projected_gradient(r, C, n)  # (2.14), (2.17)
        if not math.isfinite(g2):
            loop.status = DIVERGED
            break
        Eg2 = rho * Eg2 + (1.0 - rho) * g2  # line 20
        alpha = min(math.sqrt((Edx2 + tau) / (Eg2 + tau)), a_max)
        Edx2 = rho * Edx2 + (1.0 - rho) * alpha * alpha * g2  # line 21
        R, p, th, dp = _step(R, p, om, v, alpha)  # (2.18), line 22
        if loop.record:
            loop.hist["alpha"].append(alpha)
        if loop.stepped(loop.test.push(min(th, 2 * math.pi - th) / 2.0, dp)):
            if loop.record:  # the final cost as pairs.cost computes it (not the loop's formula)
                loop.hist["cost"].append(pairs.cost(R, p))
            break
    rms = math.sqrt(pairs.cost(R, p))
    return Registration.of_iterations("gd_se3", R, p, rms, loop.k, t0, loop.status, loop.history())


def _projected_gradient(
    r: FloatArray, C: FloatArray, n: int
) -> tuple[FloatArray, FloatArray, float]:
    """``P(U)`` (2.14) of ``U = 2/n sum_i (C_i - T^-1 B_i) C_i^T`` (2.17, Alg. 2.1 line 17) from
    the residuals ``r`` (the top 3 entries of each ``C_i - T^-1 B_i``): ``omega = vee(skew(A))``
    of its 3x3 block ``A``, its top-right column ``v``, and ``|P(U)|_F^2 = |grad f|_F^2``."""
    A = (2.0 / n) * (r.T @ C)  # 3x3 block of U (line 17)
    v = (2.0 / n) * r.sum(axis=0)  # top-right column of U
    # P(U) (2.14): omega = vee(skew(A)), v as is
    om = 0.5 * np.array([A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1]])
    g2 = 2.0 * float(om @ om) + float(v @ v)  # |P(U)|_F^2 = |grad f|_F^2 (T is rigid)
    return om, v, g2


def _step(
    R: FloatArray, p: FloatArray, om: FloatArray, v: FloatArray, alpha: float
) -> tuple[FloatArray, FloatArray, float, float]:
    """The update (2.18) ``T_{k+1} = T_k exp(-alpha P(U))`` (Alg. 2.1 line 22): the new ``R``
    and ``p``, the rotation step's angle ``|alpha omega|`` and the translation step's length."""
    step = se3_exp(np.concatenate([-alpha * om, -alpha * v]))  # line 22
    R_new = R @ step[:3, :3]
    p_new = R @ step[:3, 3] + p
    th = float(np.linalg.norm(alpha * om))
    dp = float(np.linalg.norm(p_new - p))
    return R_new, p_new, th, dp
