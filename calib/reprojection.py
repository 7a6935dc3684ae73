r"""Reprojection of board corners: the pinhole model on ideal pixels and its analytic Jacobians.

Rigid transforms are parametrised about a reference rotation :math:`R_0` as :math:`(R_0
\operatorname{Exp}(\omega), t)`; perturbing :math:`\omega` by :math:`\delta` gives :math:`R
\operatorname{Exp}(J_r(\omega)\delta)` with the right Jacobian of SO(3)

.. math:: J_r(\omega) = I - \frac{1 - \cos\theta}{\theta^2}[\omega]_\times
          + \frac{\theta - \sin\theta}{\theta^3}[\omega]_\times^2,

so every Jacobian below is exact at every :math:`\omega`, not only at 0.

* One view (PnP): :math:`p_c = R p + t`; :math:`\partial p_c/\partial t = I`,
  :math:`\partial p_c/\partial\omega = -R[p]_\times J_r(\omega)`.
* The hand-eye chain :math:`{}^C_W T_i = X^{-1} M_i Y` (:mod:`calib.from_corners`):
  :math:`q = R_{M_i}(R_Y p + t_Y) + t_{M_i}`, :math:`p_c = R_X^\top(q - t_X)`;
  :math:`\partial p_c/\partial t_X = -R_X^\top`, :math:`\partial p_c/\partial\omega_X =
  [p_c]_\times J_r(\omega_X)`, :math:`\partial p_c/\partial t_Y = R_X^\top R_{M_i}`,
  :math:`\partial p_c/\partial\omega_Y = -R_X^\top R_{M_i} R_Y [p]_\times J_r(\omega_Y)`.
* Pinhole on ideal pixels: :math:`u = f_x x/z + c_x`, :math:`v = f_y y/z + c_y`, with
  :math:`\partial(u, v)/\partial p_c = [[f_x/z, 0, -f_x x/z^2], [0, f_y/z, -f_y y/z^2]]`.
"""

from __future__ import annotations

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.frames import skew, so3_exp

__all__ = [
    "right_jacobian",
    "pinhole",
    "pinhole_jacobian",
    "skew_rows",
    "rotation_of",
]


def right_jacobian(w: FloatArray) -> FloatArray:
    r"""The right Jacobian :math:`J_r(\omega)` of SO(3) (module docstring)."""
    theta = float(np.linalg.norm(w))
    K = skew(w)
    if theta < 1e-6:
        return np.eye(3) - 0.5 * K + K @ K / 6.0
    return (
        np.eye(3) - (1 - np.cos(theta)) / theta**2 * K + (theta - np.sin(theta)) / theta**3 * K @ K
    )


def rotation_of(R0: FloatArray, w: FloatArray) -> FloatArray:
    r""":math:`R_0 \operatorname{Exp}(\omega)`."""
    return np.asarray(R0 @ so3_exp(w), dtype=float)


def skew_rows(P: FloatArray) -> FloatArray:
    """``(N, 3, 3)`` cross-product matrices ``[p]x`` of the rows of ``P``."""
    x, y, z = P[:, 0], P[:, 1], P[:, 2]
    S = np.zeros((len(P), 3, 3))
    S[:, 0, 1], S[:, 0, 2] = -z, y
    S[:, 1, 0], S[:, 1, 2] = z, -x
    S[:, 2, 0], S[:, 2, 1] = -y, x
    return S


def pinhole(f: FloatArray, c: FloatArray, Pc: FloatArray) -> FloatArray:
    """Ideal pixels ``(N, 2)`` of camera-frame points ``(N, 3)``: ``f * (x, y) / z + c``."""
    return f * Pc[:, :2] / Pc[:, 2:3] + c


def pinhole_jacobian(f: FloatArray, Pc: FloatArray) -> FloatArray:
    """``(N, 2, 3)`` derivatives of :func:`pinhole` with respect to the camera-frame point."""
    iz = 1.0 / Pc[:, 2]
    J = np.zeros((len(Pc), 2, 3))
    J[:, 0, 0] = f[0] * iz
    J[:, 0, 2] = -f[0] * Pc[:, 0] * iz * iz
    J[:, 1, 1] = f[1] * iz
    J[:, 1, 2] = -f[1] * Pc[:, 1] * iz * iz
    return J
