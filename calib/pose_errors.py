r"""The robot's pose errors: how large they are, from the views themselves.

A view's board pose from PnP, :math:`T_i`, and the chain :math:`X^{-1} M_i Y` disagree by the
rigid *discrepancy* :math:`C_i = X T_i Y^{-1} M_i^{-1}` (in the gripper frame for eye-in-hand; the
base frame for eye-to-hand), written :math:`c_i = (w_i, v_i)`,
:math:`C_i = (\operatorname{Exp}(w_i), v_i)`. It has two causes: the PnP pose's own noise, of
covariance :math:`\Sigma_i = A_i\,
\hat\sigma^2 (J_i^\top J_i)^{-1} A_i^\top` (:math:`J_i` the PnP Jacobian,
:func:`calib.pnp.pose_jacobian`; :math:`A_i` maps its perturbation coordinates to those of
:math:`C_i`: :math:`\omega_g = R_X R\,\omega`, :math:`v_g = R_X(\delta t + [t]_\times R\omega) +
[t_X]_\times \omega_g`), and the robot's pose error, modelled as :math:`N(0, D)`, :math:`D =
\operatorname{diag}(\tau_R^2 I_3, \tau_t^2 I_3)`. :func:`estimate_pose_errors` maximises the
likelihood of the discrepancies,

.. math:: \min_{\tau_R, \tau_t} \sum_i \log\det(\Sigma_i + D) + c_i^\top (\Sigma_i + D)^{-1} c_i,

then scales :math:`\tau^2` by :math:`6n / (6n - 12)` (X and Y, 12 parameters, were fitted to the
same :math:`6n` numbers), and calls the errors *present* when the likelihood ratio against
:math:`D = 0` exceeds :data:`LR_THRESHOLD`. Then the refinement models them
(:func:`calib.joint_refinement.fit_chain_with_pose_errors`); otherwise the corner noise explains
the data and the plain refinement is the maximum-likelihood estimate.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.frames import invert_transform, skew, so3_log
from calib.joint_refinement import ChainData
from calib.pnp import pose_jacobian

__all__ = ["PoseErrors", "discrepancies", "estimate_pose_errors", "LR_THRESHOLD"]


#: Log-likelihood gain (of the discrepancies, against no robot error) beyond which the robot's
#: pose errors count as present: 2 x 4.6 = 9.2 is chi-square(2)'s 1 % point.
LR_THRESHOLD = 4.6


@dataclass(frozen=True)
class PoseErrors:
    """The robot pose errors the views show.

    Attributes:
        tau_rad, tau_m: per-axis standard deviations of the robot's rotation and translation error
            (0 where none shows beyond the PnP noise).
        pnp_rad, pnp_m: the PnP noise's own per-axis deviations in the same coordinates (median
            over views).
        discrepancy: ``(n, 6)`` the ``(w_i, v_i)`` at the X and Y they were measured at.
        score: per view ``sum (w^2 / (tau_R^2 + s_w^2) + v^2 / (tau_t^2 + s_v^2))`` (about 6 for
            a typical view; large for a view whose pose is wrong).
        active: the errors exceed the PnP noise (the refinement should model them).
    """

    tau_rad: float
    tau_m: float
    pnp_rad: float
    pnp_m: float
    discrepancy: FloatArray
    score: FloatArray
    active: bool


def discrepancies(
    d: ChainData, T: Sequence[FloatArray], X: FloatArray, Y: FloatArray
) -> FloatArray:
    """``(n, 6)`` discrepancies ``(w_i, v_i)`` of ``C_i = X T_i Y^-1 M_i^-1``."""
    out = []
    Yi = invert_transform(Y)
    for Ti, Mi in zip(T, d.M):
        C = X @ Ti @ Yi @ invert_transform(Mi)
        out.append(np.r_[so3_log(C[:3, :3]), C[:3, 3]])
    return np.array(out)


def _pnp_covariances(
    d: ChainData, T: Sequence[FloatArray], X: FloatArray, sigma2: float
) -> FloatArray:
    RX, tX = X[:3, :3], X[:3, 3]
    A2 = np.block([[RX, np.zeros((3, 3))], [skew(tX) @ RX, RX]])
    out = []
    for i, Ti in enumerate(T):
        J = pose_jacobian(d.points[d.view == i], Ti, d.f, d.c)
        R, t = Ti[:3, :3], Ti[:3, 3]
        A1 = np.block([[R, np.zeros((3, 3))], [skew(t) @ R, np.eye(3)]])
        A = A2 @ A1
        out.append(A @ (sigma2 * np.linalg.pinv(J.T @ J)) @ A.T)
    return np.array(out)


def _neg_log_likelihood(D: FloatArray, S: FloatArray, tau2: FloatArray) -> float:
    C = S + np.diag(np.r_[np.full(3, tau2[0]), np.full(3, tau2[1])])
    sign, logdet = np.linalg.slogdet(C)
    quad = np.einsum("ni,ni->n", D, np.linalg.solve(C, D[:, :, None])[:, :, 0])
    return float(np.sum(logdet) + np.sum(quad))


def estimate_pose_errors(
    d: ChainData, T: Sequence[FloatArray], X: FloatArray, Y: FloatArray, sigma2: float
) -> PoseErrors:
    """Estimate the robot's pose errors from the discrepancies at ``X``, ``Y`` (module
    docstring); ``sigma2`` is the corner noise's variance per coordinate (px^2)."""
    from scipy.optimize import minimize

    D = discrepancies(d, T, X, Y)
    S = _pnp_covariances(d, T, X, sigma2)
    s_w = float(np.median(np.trace(S[:, :3, :3], axis1=1, axis2=2) / 3.0))
    s_v = float(np.median(np.trace(S[:, 3:, 3:], axis1=1, axis2=2) / 3.0))
    scale = np.array([s_w, s_v])  # search log(tau^2 / pnp variance)

    def nll(z: FloatArray) -> float:
        return _neg_log_likelihood(D, S, scale * np.exp(z))

    z0 = (
        np.log(np.maximum(np.mean(D[:, :3] ** 2) / s_w, 1e-3)),
        np.log(np.maximum(np.mean(D[:, 3:] ** 2) / s_v, 1e-3)),
    )
    sol = minimize(nll, np.array(z0), method="L-BFGS-B", bounds=[(-12.0, 12.0)] * 2)
    n = len(D)
    tau2 = scale * np.exp(sol.x) * (6 * n / max(6 * n - 12, 1))
    lr = _neg_log_likelihood(D, S, np.zeros(2)) - float(sol.fun)
    active = bool(lr > LR_THRESHOLD)
    if not active:
        tau2 = np.zeros(2)
    dw = np.diagonal(S[:, :3, :3], axis1=1, axis2=2) + tau2[0]
    dv = np.diagonal(S[:, 3:, 3:], axis1=1, axis2=2) + tau2[1]
    score = np.sum(D[:, :3] ** 2 / dw, axis=1) + np.sum(D[:, 3:] ** 2 / dv, axis=1)
    return PoseErrors(
        float(np.sqrt(tau2[0])), float(np.sqrt(tau2[1])), np.sqrt(s_w), np.sqrt(s_v), D, score,
        active,
    )  # fmt: skip
