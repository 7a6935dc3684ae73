r"""Joint refinement of the hand-eye transform and the board pose on the reprojection error.

Every view :math:`i` sees the board through the chain :math:`{}^C_W T_i = X^{-1} M_i Y`:

* eye-in-hand: :math:`X` = ``camera_in_gripper``, :math:`Y` = ``target_in_base``, :math:`M_i =
  G_i^{-1}` (``base_in_gripper``);
* eye-to-hand: :math:`X` = ``camera_in_base``, :math:`Y` = ``target_in_gripper``, :math:`M_i =
  G_i`.

The refinement minimises :math:`\sum_i \sum_j \rho(\|\pi(X^{-1} M_i Y p_j) - u_{ij}\|^2)` over the
12 parameters of :math:`X` and :math:`Y` (:mod:`calib.reprojection`: ideal pixels, analytic
Jacobian), with ``scipy.optimize.least_squares`` (trust region reflective) and a robust loss
:math:`\rho` (``soft_l1`` with a scale of :data:`LOSS_SCALE_PX` by default). The Jacobian is dense:
every corner depends on all 12 parameters (the structure a sparse Jacobian would exploit appears
only when per-view unknowns are added).

**Covariance.** At the optimum of the plain least-squares problem the parameters' covariance is
:math:`\Sigma = \hat\sigma^2 (J^\top J)^{-1}`, :math:`\hat\sigma^2 = \|r\|^2 / (2N - 12)` (N
corners): the first-order propagation of independent corner noise of equal variance. The
perturbation coordinates are those of :mod:`calib.reprojection` (:math:`R = \hat R
\operatorname{Exp}(\omega)`, so :math:`\omega` is a rotation error in :math:`X`'s own frame, and
:math:`t` additive in the parent frame).

**Leverage and influence.** A view's leverage is :math:`h_v = \operatorname{tr}(J_v (J^\top
J)^{-1} J_v^\top)` (they sum to 12); its influence is the change of :math:`X` when the view is left
out, predicted by one Gauss-Newton step :math:`\Delta\theta = (J^\top J - J_v^\top J_v)^{-1}
J_v^\top r_v`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from armhand.core.arrays import FloatArray
from armhand.core.frames import make_transform, so3_exp
from calib.reprojection import pinhole, pinhole_jacobian, right_jacobian, rotation_of, skew_rows

__all__ = [
    "ChainData",
    "ChainFit",
    "LOSS_SCALE_PX",
    "REFINE_MAX_EVALUATIONS",
    "fit_chain",
    "chain_residuals",
    "chain_jacobian",
]


#: Scale of the robust loss (px): residuals beyond it count linearly, not quadratically.
LOSS_SCALE_PX = 1.0
#: Cap on the refinement's function evaluations.
REFINE_MAX_EVALUATIONS = 200
#: Up to this many parameters (12 + 6 per view: 64 views) the pose-error refinement solves the
#: densified block-sparse Jacobian with MINPACK's Levenberg-Marquardt: for 8 views 0.3 s against
#: 3.6 s for the sparse trust-region solver (LSMR), which takes over beyond it.
DENSE_MAX_PARAMETERS = 400


@dataclass(frozen=True)
class ChainData:
    """The observations of the chain ``X^-1 M_i Y``, stacked over views.

    Attributes:
        M: ``(n_views, 4, 4)`` the known middle transforms.
        points: ``(N, 3)`` corners in the target frame.
        pixels: ``(N, 2)`` ideal pixels.
        view: ``(N,)`` the view of each corner.
        f, c: focal lengths and principal point (px).
    """

    M: FloatArray
    points: FloatArray
    pixels: FloatArray
    view: NDArray[np.int64]
    f: FloatArray
    c: FloatArray

    @classmethod
    def make(
        cls,
        M: Sequence[FloatArray],
        points: Sequence[FloatArray],
        pixels: Sequence[FloatArray],
        f: FloatArray,
        c: FloatArray,
    ) -> ChainData:
        """Stack per-view corner arrays."""
        view = np.concatenate([np.full(len(p), i, dtype=np.int64) for i, p in enumerate(points)])
        return cls(
            np.asarray(M, dtype=float),
            np.vstack(points),
            np.vstack(pixels),
            view,
            np.asarray(f, dtype=float),
            np.asarray(c, dtype=float),
        )

    def subset(self, views: Sequence[int]) -> ChainData:
        """The data of ``views`` only (renumbered in that order)."""
        views = list(views)
        keep = np.isin(self.view, views)
        remap = {v: k for k, v in enumerate(views)}
        return ChainData(
            self.M[views],
            self.points[keep],
            self.pixels[keep],
            np.array([remap[int(v)] for v in self.view[keep]], dtype=np.int64),
            self.f,
            self.c,
        )


def _poses(R0X: FloatArray, R0Y: FloatArray, x: FloatArray) -> tuple[FloatArray, ...]:
    RX = rotation_of(R0X, x[0:3])
    RY = rotation_of(R0Y, x[6:9])
    return RX, x[3:6], RY, x[9:12]


def _camera_points(d: ChainData, RX: FloatArray, tX: FloatArray, RY: FloatArray, tY: FloatArray):  # type: ignore[no-untyped-def]
    RM, tM = d.M[d.view, :3, :3], d.M[d.view, :3, 3]
    q = np.einsum("nij,nj->ni", RM, d.points @ RY.T + tY) + tM
    return (q - tX) @ RX, RM


def chain_residuals(d: ChainData, R0X: FloatArray, R0Y: FloatArray, x: FloatArray) -> FloatArray:
    """``(2N,)`` pixel residuals of the chain at parameters ``x = (w_X, t_X, w_Y, t_Y)``."""
    RX, tX, RY, tY = _poses(R0X, R0Y, x)
    Pc, _ = _camera_points(d, RX, tX, RY, tY)
    return np.asarray((pinhole(d.f, d.c, Pc) - d.pixels).ravel(), dtype=float)


def chain_jacobian(d: ChainData, R0X: FloatArray, R0Y: FloatArray, x: FloatArray) -> FloatArray:
    """``(2N, 12)`` analytic Jacobian of :func:`chain_residuals` (module docstring)."""
    RX, tX, RY, tY = _poses(R0X, R0Y, x)
    Pc, RM = _camera_points(d, RX, tX, RY, tY)
    Jp = pinhole_jacobian(d.f, Pc)
    RXt_RM = np.einsum("ji,njk->nik", RX, RM)
    J = np.empty((len(Pc), 2, 12))
    JpR = Jp @ RXt_RM
    J[:, :, 0:3] = (Jp @ skew_rows(Pc)) @ right_jacobian(x[0:3])
    J[:, :, 3:6] = -Jp @ RX.T
    J[:, :, 6:9] = -((JpR @ RY) @ skew_rows(d.points)) @ right_jacobian(x[6:9])
    J[:, :, 9:12] = JpR
    return J.reshape(-1, 12)


@dataclass(frozen=True)
class ChainFit:
    """The refined chain.

    Attributes:
        X, Y: 4x4 transforms.
        residuals: ``(N, 2)`` pixel residuals at the optimum.
        jacobian: ``(2N, 12)`` at the optimum (in the perturbation coordinates about ``X``, ``Y``).
        evaluations: function evaluations.
        status: ``least_squares``'s status code (> 0: a convergence test passed; 0: the cap).
        prior: residuals of the prior rows that follow the corners' rows in ``jacobian``
            (:func:`fit_chain_with_pose_errors`; empty for :func:`fit_chain`).
        corrections: ``(n, 6)`` the views' pose corrections (empty for :func:`fit_chain`).
    """

    X: FloatArray
    Y: FloatArray
    residuals: FloatArray
    jacobian: FloatArray
    evaluations: int
    status: int
    prior: FloatArray = field(default_factory=lambda: np.zeros(0))
    corrections: FloatArray = field(default_factory=lambda: np.zeros((0, 6)))

    @property
    def all_residuals(self) -> FloatArray:
        """The residuals of every row of :attr:`jacobian` (corners, then priors)."""
        return np.r_[self.residuals.ravel(), self.prior]


def fit_chain(
    d: ChainData, X0: FloatArray, Y0: FloatArray, loss: str = "soft_l1",
    max_evaluations: int = REFINE_MAX_EVALUATIONS,
) -> ChainFit:  # fmt: skip
    """Minimise the (robust) reprojection error over ``X`` and ``Y`` from ``X0``, ``Y0``.

    The returned Jacobian is re-evaluated at the optimum about the optimum itself (``w = 0``), the
    coordinates of the covariance (module docstring).
    """
    R0X, R0Y = X0[:3, :3], Y0[:3, :3]
    x0 = np.concatenate([np.zeros(3), X0[:3, 3], np.zeros(3), Y0[:3, 3]])
    sol = least_squares(
        lambda x: chain_residuals(d, R0X, R0Y, x),
        x0,
        jac=lambda x: chain_jacobian(d, R0X, R0Y, x),
        method="trf",
        loss=loss,
        f_scale=LOSS_SCALE_PX,
        x_scale="jac",
        max_nfev=max_evaluations,
    )
    RX, tX, RY, tY = _poses(R0X, R0Y, sol.x)
    X, Y = make_transform(RX, tX), make_transform(RY, tY)
    xs = np.concatenate([np.zeros(3), tX, np.zeros(3), tY])
    r = chain_residuals(d, RX, RY, xs).reshape(-1, 2)
    return ChainFit(X, Y, r, chain_jacobian(d, RX, RY, xs), int(sol.nfev), int(sol.status))


def _corrected(d: ChainData, corr: FloatArray) -> ChainData:
    """``d`` with each ``M_i`` replaced by ``C_i M_i``, ``C_i = (Exp(w_i), v_i)``."""
    M = d.M.copy()
    for i, (w, v) in enumerate(zip(corr[:, :3], corr[:, 3:])):
        M[i] = make_transform(so3_exp(w), v) @ d.M[i]
    return ChainData(M, d.points, d.pixels, d.view, d.f, d.c)


def _pose_error_jacobian(
    d: ChainData, RX: FloatArray, tX: FloatArray, RY: FloatArray, tY: FloatArray,
    corr: FloatArray,
) -> FloatArray:  # fmt: skip
    """``(N, 2, 6)`` derivatives of the pixels with respect to each corner's view correction."""
    q = np.einsum("nij,nj->ni", d.M[d.view, :3, :3], d.points @ RY.T + tY) + d.M[d.view, :3, 3]
    Rc = np.array([so3_exp(w) for w in corr[:, :3]])[d.view]
    Jr = np.array([right_jacobian(w) for w in corr[:, :3]])[d.view]
    qc = np.einsum("nij,nj->ni", Rc, q) + corr[d.view, 3:]
    Pc = (qc - tX) @ RX
    Jp = pinhole_jacobian(d.f, Pc) @ RX.T
    out = np.empty((len(q), 2, 6))
    out[:, :, :3] = -((Jp @ Rc) @ skew_rows(q)) @ Jr
    out[:, :, 3:] = Jp
    return out


def fit_chain_with_pose_errors(
    d: ChainData, X0: FloatArray, Y0: FloatArray, sigma_px: float, tau_rad: float, tau_m: float,
    loss: str = "linear", max_evaluations: int = REFINE_MAX_EVALUATIONS,
) -> ChainFit:  # fmt: skip
    r"""The refinement with a rigid correction :math:`C_i` of every view's robot pose.

    The chain becomes :math:`X^{-1} C_i M_i Y`, :math:`C_i = (\operatorname{Exp}(w_i), v_i)`, with
    the prior :math:`w_i \sim N(0, \tau_R^2 I)`, :math:`v_i \sim N(0, \tau_t^2 I)`: the
    maximum-likelihood estimate under corner noise :math:`\sigma` and robot pose errors
    minimises :math:`\sum |r|^2 + \sigma^2 \sum_i (|w_i|^2/\tau_R^2 + |v_i|^2/\tau_t^2)` over
    the 12 + 6n parameters. The Jacobian is block sparse (a view's corners depend on X, Y and its
    own correction only), built as a sparse matrix, and handed to ``least_squares`` densified up
    to :data:`DENSE_MAX_PARAMETERS` parameters, sparse beyond. Returns the fit: its Jacobian
    over all parameters, prior rows included, about the optimum, and the corrections.
    """
    from scipy.sparse import csr_matrix

    n = len(d.M)
    n_rows = 2 * len(d.view)
    scale = np.tile(np.r_[np.full(3, sigma_px / tau_rad), np.full(3, sigma_px / tau_m)], n)
    rows = np.arange(n_rows)
    r_idx = np.r_[np.repeat(rows, 12), np.repeat(rows, 6), n_rows + np.arange(6 * n)]
    vcols = 12 + 6 * np.repeat(d.view, 2)[:, None] + np.arange(6)
    c_idx = np.r_[np.tile(np.arange(12), n_rows), vcols.ravel(), 12 + np.arange(6 * n)]

    def fun(x: FloatArray, R0X: FloatArray, R0Y: FloatArray) -> FloatArray:
        corr = x[12:].reshape(n, 6)
        return np.r_[chain_residuals(_corrected(d, corr), R0X, R0Y, x[:12]), scale * x[12:]]

    def jac(x: FloatArray, R0X: FloatArray, R0Y: FloatArray) -> Any:
        corr = x[12:].reshape(n, 6)
        RX, tX, RY, tY = _poses(R0X, R0Y, x[:12])
        J12 = chain_jacobian(_corrected(d, corr), R0X, R0Y, x[:12])
        Jc = _pose_error_jacobian(d, RX, tX, RY, tY, corr).reshape(-1, 6)
        data = np.r_[J12.ravel(), Jc.ravel(), scale]
        return csr_matrix((data, (r_idx, c_idx)), shape=(n_rows + 6 * n, 12 + 6 * n))

    R0X, R0Y = X0[:3, :3], Y0[:3, :3]
    x0 = np.r_[np.zeros(3), X0[:3, 3], np.zeros(3), Y0[:3, 3], np.zeros(6 * n)]
    if 12 + 6 * n <= DENSE_MAX_PARAMETERS:  # MINPACK's LM on the densified block matrix
        sol = least_squares(
            fun, x0, jac=lambda x, a, b: jac(x, a, b).toarray(), args=(R0X, R0Y), method="lm",
            x_scale="jac", max_nfev=max_evaluations,
        )  # fmt: skip
    else:  # the sparse trust-region solver
        sol = least_squares(
            fun, x0, jac=jac, args=(R0X, R0Y), method="trf", x_scale="jac", tr_solver="lsmr",
            max_nfev=max_evaluations,
        )  # fmt: skip
    RX, tX, RY, tY = _poses(R0X, R0Y, sol.x[:12])
    xs = np.r_[np.zeros(3), tX, np.zeros(3), tY, sol.x[12:]]
    r = fun(xs, RX, RY)
    J = jac(xs, RX, RY).toarray()
    return ChainFit(
        make_transform(RX, tX), make_transform(RY, tY), r[:n_rows].reshape(-1, 2), J,
        int(sol.nfev), int(sol.status), r[n_rows:], sol.x[12:].reshape(n, 6),
    )  # fmt: skip
