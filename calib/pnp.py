r"""The pose of a planar board in one view (PnP), without OpenCV.

1. **Homography** (DLT on Hartley-normalised points): the normalised image points :math:`m =
   K^{-1}(u, v, 1)` of corners :math:`(X, Y, 0)` satisfy :math:`m \sim H (X, Y, 1)` with
   :math:`H = \lambda [r_1\; r_2\; t]` (Zhang 2000). :math:`\lambda = 2 / (|h_1| + |h_2|)`,
   signed so the board is in front (:math:`t_z > 0`); :math:`R` is :math:`[r_1, r_2, r_1 \times
   r_2]` projected onto SO(3).
2. **Refinement**: Gauss-Newton/Levenberg-Marquardt (``scipy.optimize.least_squares``, analytic
   Jacobian of :mod:`calib.reprojection`) on the reprojection error in ideal pixels.

Checked against ``cv2.solvePnP`` in the tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.frames import make_transform, project_to_rotation
from calib.reprojection import pinhole, pinhole_jacobian, right_jacobian, rotation_of, skew_rows

__all__ = ["PnPResult", "homography", "planar_pnp", "pose_jacobian", "PNP_MAX_EVALUATIONS"]


#: Cap on the refinement's function evaluations.
PNP_MAX_EVALUATIONS = 100


@dataclass(frozen=True)
class PnPResult:
    """One view's board pose.

    Attributes:
        target_in_camera: 4x4 pose of the board in the camera.
        rms_px: reprojection RMS (ideal pixels).
        evaluations: function evaluations of the refinement.
    """

    target_in_camera: FloatArray
    rms_px: float
    evaluations: int


def _normaliser(P: FloatArray) -> FloatArray:
    c = P.mean(axis=0)
    s = np.sqrt(2.0) / max(float(np.mean(np.linalg.norm(P - c, axis=1))), 1e-12)
    return np.array([[s, 0.0, -s * c[0]], [0.0, s, -s * c[1]], [0.0, 0.0, 1.0]])


def homography(src: FloatArray, dst: FloatArray) -> FloatArray:
    """The 3x3 ``H`` with ``dst ~ H src`` (``(k, 2)`` points, k >= 4) by the normalised DLT."""
    Ts, Td = _normaliser(src), _normaliser(dst)
    s = np.column_stack([src, np.ones(len(src))]) @ Ts.T
    d = np.column_stack([dst, np.ones(len(dst))]) @ Td.T
    rows = []
    for (x, y, w), (u, v, q) in zip(s, d):
        rows.append([0, 0, 0, -q * x, -q * y, -q * w, v * x, v * y, v * w])
        rows.append([q * x, q * y, q * w, 0, 0, 0, -u * x, -u * y, -u * w])
    _, _, Vt = np.linalg.svd(np.asarray(rows, dtype=float), full_matrices=False)
    Hn = Vt[-1].reshape(3, 3)
    H = np.linalg.inv(Td) @ Hn @ Ts
    return np.asarray(H / H[2, 2], dtype=float)


def _initial(obj: FloatArray, m: FloatArray) -> FloatArray:
    H = homography(obj[:, :2], m)
    h1, h2, h3 = H[:, 0], H[:, 1], H[:, 2]
    lam = 2.0 / (np.linalg.norm(h1) + np.linalg.norm(h2))
    if lam * h3[2] < 0:
        lam = -lam
    r1, r2, t = lam * h1, lam * h2, lam * h3
    R = project_to_rotation(np.column_stack([r1, r2, np.cross(r1, r2)]))
    return make_transform(R, t)


def pose_jacobian(
    corners_in_target: FloatArray, T: FloatArray, f: FloatArray, c: FloatArray
) -> FloatArray:
    """``(2k, 6)`` derivatives of the pixels of the corners seen at pose ``T`` with respect to
    ``(w, t)``, ``T = (R Exp(w), t)``, at ``w = 0``."""
    del c  # the derivatives do not depend on the principal point
    R = T[:3, :3]
    Pc = corners_in_target @ R.T + T[:3, 3]
    Jp = pinhole_jacobian(f, Pc)
    Jw = -R @ skew_rows(corners_in_target)
    return np.concatenate([Jp @ Jw, Jp], axis=2).reshape(-1, 6)


def planar_pnp(
    corners_in_target: FloatArray, pixels: FloatArray, f: FloatArray, c: FloatArray
) -> PnPResult:
    """The board pose from ``(k, 3)`` planar corners (``z = 0``) and their ``(k, 2)`` ideal
    pixels, focal lengths ``f = (fx, fy)`` and principal point ``c``.

    Raises:
        InputError: fewer than 4 corners, or corners not on the plane ``z = 0``.
    """
    obj = np.asarray(corners_in_target, dtype=float)
    px = np.asarray(pixels, dtype=float)
    if len(obj) < 4 or len(px) != len(obj):
        raise InputError("corners", f"expected >= 4 corners with as many pixels, got {len(obj)}")
    if np.any(np.abs(obj[:, 2]) > 1e-12):
        raise InputError("corners_in_target", "planar PnP needs corners on the plane z = 0")
    m = (px - c) / f
    T0 = _initial(obj, m)
    R0 = T0[:3, :3]
    S = skew_rows(obj)

    def fun(x: FloatArray) -> FloatArray:
        Pc = obj @ rotation_of(R0, x[:3]).T + x[3:]
        return (pinhole(f, c, Pc) - px).ravel()

    def jac(x: FloatArray) -> FloatArray:
        R = rotation_of(R0, x[:3])
        Pc = obj @ R.T + x[3:]
        Jp = pinhole_jacobian(f, Pc)
        Jw = -np.einsum("ij,njk,kl->nil", R, S, right_jacobian(x[:3]))
        J = np.concatenate([np.einsum("nij,njk->nik", Jp, Jw), Jp], axis=2)
        return J.reshape(-1, 6)

    x0 = np.concatenate([np.zeros(3), T0[:3, 3]])
    sol = least_squares(fun, x0, jac=jac, method="lm", max_nfev=PNP_MAX_EVALUATIONS)
    T = make_transform(rotation_of(R0, sol.x[:3]), sol.x[3:])
    rms = float(np.sqrt(np.mean(sol.fun.reshape(-1, 2) ** 2) * 2.0))
    return PnPResult(T, rms, int(sol.nfev))
