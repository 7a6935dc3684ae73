r"""Robot-world / hand-eye AX=YB solvers: Shah (2013) and Li, Wang & Wu (2010).

A fixed target gives :math:`G_i\, {}^G_C T\, T_i = {}^B_W T` (gripper pose :math:`G_i`, target pose
:math:`T_i` in the camera). Written as :math:`A_i X = Y B_i` with :math:`A_i = T_i`
(``target_in_camera``), :math:`B_i = G_i^{-1}` (``base_in_gripper``), the unknowns are :math:`X =
({}^B_W T)^{-1}` (``base_in_target``) and :math:`Y = ({}^G_C T)^{-1}` (``gripper_in_camera``); this
is the form of OpenCV's ``calibrateRobotWorldHandEye``, so the least-squares residuals (and results)
coincide with it. Rotation: :math:`R_{A} R_X = R_Y R_{B}`; translation: :math:`R_A t_X - t_Y = R_Y
t_B - t_A`. :func:`calibrate_axyb` returns ``camera_in_gripper`` and ``target_in_base``.

* **Shah**: :math:`R_{A_i} R_X R_{B_i}^\top = R_Y` gives :math:`K = \sum_i R_{B_i} \otimes R_{A_i}`
  with :math:`K \operatorname{vec} R_X = m \operatorname{vec} R_Y`; the leading singular pair of
  :math:`K` gives :math:`\operatorname{vec} R_Y \propto u_1`, :math:`\operatorname{vec} R_X \propto
  v_1`, scaled by :math:`\det^{-1/3}` and projected onto SO(3); then :math:`[R_A, -I][t_X; t_Y] =
  R_Y t_B - t_A` in least squares.
* **Li**: one linear least-squares system in :math:`[\operatorname{vec} R_X; \operatorname{vec} R_Y;
  t_X; t_Y]` (24 unknowns, 12 rows per pose): :math:`(I \otimes R_A)\operatorname{vec} R_X -
  (R_B^\top \otimes I)\operatorname{vec} R_Y = 0`, :math:`R_A t_X - t_Y - (t_B^\top \otimes
  I)\operatorname{vec} R_Y = -t_A`; rotations normalised and projected onto SO(3); the translations
  are kept from the same solve (as OpenCV; they are biased on noisy data).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.frames import invert_transform, make_transform, project_to_rotation
from armhand.core.validation import as_choice
from calib.motions import check_rotation_determined
from calib.poses import HandEyePoses
from calib.result import HandEyeResult

__all__ = ["AXYB_METHODS", "shah", "li", "calibrate_axyb"]


def _scaled_rotation(v: FloatArray, name: str) -> FloatArray:
    M = v.reshape(3, 3, order="F")
    d = np.linalg.det(M)
    if abs(d) < 1e-12:
        raise InputError(name, "the Kronecker system is singular (degenerate motion)")
    return project_to_rotation(M / (np.sign(d) * abs(d) ** (1.0 / 3.0)))


def _translations(
    A: Sequence[FloatArray], B: Sequence[FloatArray], R_Y: FloatArray
) -> tuple[FloatArray, FloatArray]:
    M = np.vstack([np.hstack([a[:3, :3], -np.eye(3)]) for a in A])
    rhs = np.concatenate([R_Y @ b[:3, 3] - a[:3, 3] for a, b in zip(A, B)])
    x = np.linalg.lstsq(M, rhs, rcond=None)[0]
    return x[:3], x[3:]


def shah(A: Sequence[FloatArray], B: Sequence[FloatArray]) -> tuple[FloatArray, FloatArray]:
    """Shah's Kronecker-product solution of ``A_i X = Y B_i``: returns ``(X, Y)``."""
    K = sum(np.kron(b[:3, :3], a[:3, :3]) for a, b in zip(A, B))
    U, _, Vt = np.linalg.svd(np.asarray(K))
    R_Y = _scaled_rotation(U[:, 0], "target_in_camera")
    R_X = _scaled_rotation(Vt[0], "gripper_in_base")
    t_X, t_Y = _translations(A, B, R_Y)
    return make_transform(R_X, t_X), make_transform(R_Y, t_Y)


def li(A: Sequence[FloatArray], B: Sequence[FloatArray]) -> tuple[FloatArray, FloatArray]:
    """Li-Wang-Wu's simultaneous linear solution of ``A_i X = Y B_i``: returns ``(X, Y)``."""
    I3 = np.eye(3)
    rows, rhs = [], []
    for a, b in zip(A, B):
        Ra, ta, Rb, tb = a[:3, :3], a[:3, 3], b[:3, :3], b[:3, 3]
        rows.append(np.hstack([np.kron(I3, Ra), -np.kron(Rb.T, I3), np.zeros((9, 6))]))
        rhs.append(np.zeros(9))
        rows.append(np.hstack([np.zeros((3, 9)), -np.kron(tb[None, :], I3), Ra, -I3]))
        rhs.append(-ta)
    x = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
    R_X = _scaled_rotation(x[:9], "gripper_in_base")
    R_Y = _scaled_rotation(x[9:18], "target_in_camera")
    return make_transform(R_X, x[18:21]), make_transform(R_Y, x[21:24])


#: ``--method`` name -> solver on ``(A_i, B_i)`` lists returning ``(X, Y)``.
AXYB_METHODS: dict[
    str, Callable[[Sequence[FloatArray], Sequence[FloatArray]], tuple[FloatArray, FloatArray]]
] = {"shah": shah, "li": li}


def calibrate_axyb(
    gripper_in_base: Sequence[Any] | HandEyePoses,
    target_in_camera: Sequence[Any] | None = None,
    method: str = "shah",
) -> HandEyeResult:
    """``camera_in_gripper`` (X) and ``target_in_base`` (Y) by an AX=YB method.

    Raises:
        InputError: unknown method, < 3 poses, malformed poses or degenerate motion.
    """
    t0 = time.perf_counter()
    method = as_choice("method", method, list(AXYB_METHODS))
    poses = HandEyePoses.of(gripper_in_base, target_in_camera)
    A_rel, _ = poses.motions("all")
    poses.check_motions(A_rel)
    if method == "shah":  # its rotations come from the rotations alone
        check_rotation_determined(A_rel, method)
    A = poses.target_in_camera
    B = [invert_transform(g) for g in poses.gripper_in_base]
    base_in_target, gripper_in_camera = AXYB_METHODS[method](A, B)
    return HandEyeResult(
        invert_transform(gripper_in_camera),
        method,
        time.perf_counter() - t0,
        invert_transform(base_in_target),
    )
