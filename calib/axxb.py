r"""The classic AX=XB solvers (2.1)-(2.2): Tsai, Park, Horaud, Andreff, Daniilidis.

All take relative motions :math:`A_k = G_j^{-1} G_i` (gripper) and :math:`B_k = T_j T_i^{-1}`
(camera-to-target), with :math:`A_k X = X B_k`, and return ``X = camera_in_gripper``. The rotation
part is :math:`R_A R_X = R_X R_B`, the translation part :math:`(R_A - I) t_X = R_X t_B - t_A` (2.2).

* **Tsai** (Tsai & Lenz 1989): modified Rodrigues vectors :math:`P = 2\sin(\theta/2)\,a`;
  :math:`[P_A + P_B]_\times P' = P_B - P_A` in least squares, :math:`P_X = 2P'/\sqrt{1 + |P'|^2}`,
  :math:`R_X = (1 - |P_X|^2/2) I + \tfrac12(P_X P_X^\top + \sqrt{4 - |P_X|^2}[P_X]_\times)`;
  motions rotating 120 degrees or more are left out (as OpenCV does).
* **Park** (Park & Martin 1994): :math:`\alpha = \log R_A`, :math:`\beta = \log R_B`,
  :math:`\mathcal M = \sum \beta\alpha^\top`, :math:`R_X = (\mathcal M^\top \mathcal M)^{-1/2}
  \mathcal M^\top` (computed from the SVD of :math:`\mathcal M`, exact also at rank 2, i.e. with
  two motions).
* **Horaud** (Horaud & Dornaika 1995): unit quaternions, :math:`q_A q_X = q_X q_B`, i.e.
  :math:`(L(q_A) - R(q_B)) q_X = 0`; :math:`q_X` is the eigenvector of the smallest eigenvalue of
  :math:`\sum (L - R)^\top (L - R)`.
* **Andreff** (Andreff, Horaud & Espiau 2001): the linear system in ``[vec R_X; t_X]`` :math:`(I_3
  \otimes R_A - R_B^\top \otimes I_3)\operatorname{vec} R_X = 0`, :math:`(R_A - I) t_X - (t_B^\top
  \otimes I_3)\operatorname{vec} R_X = -t_A` solved simultaneously in least squares; :math:`R_X` is
  then normalised (:math:`\det^{-1/3}`) and projected onto SO(3).
* **Daniilidis** (1999): dual quaternions :math:`\check q = q + \epsilon q'`; each motion gives six
  rows :math:`[[a - b, [a + b]_\times, 0, 0], [a' - b', [a' + b']_\times, a - b, [a + b]_\times]]`
  (vector parts); the two right singular vectors of the smallest singular values span the solution,
  fixed by :math:`|q| = 1` and :math:`q^\top q' = 0`.

Tsai, Park and Horaud then solve the translation equation in least squares.

**Half turns.** Tsai, Park, Horaud and Daniilidis take every motion's rotation from one place,
:func:`calib.motions.motion_quaternions`, whose quaternion signs agree between :math:`A_k` and
:math:`B_k` also for motions of (nearly) 180 degrees, where the sign of the axis is otherwise set by
rounding. When the rotations leave :math:`R_X` undetermined (half turns about perpendicular axes,
:func:`calib.motions.rotation_gap`), those four methods raise :class:`InputError`; Andreff's system
also uses the translations.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.frames import (
    make_transform,
    matrix_from_quat,
    project_to_rotation,
    quat_conjugate,
    quat_multiply,
    skew,
)
from armhand.core.validation import as_choice
from calib.kabsch import rotation_from_cross_covariance
from calib.motions import check_rotation_determined, motion_quaternions, quat_rotvec
from calib.poses import HandEyePoses
from calib.result import HandEyeResult

__all__ = [
    "AXXB_METHODS",
    "tsai",
    "park",
    "horaud",
    "andreff",
    "daniilidis",
    "translation_lstsq",
    "calibrate_axxb",
]


def translation_lstsq(
    A: Sequence[FloatArray], B: Sequence[FloatArray], R_X: FloatArray
) -> FloatArray:
    """Least-squares ``t_X`` of ``(R_A - I) t_X = R_X t_B - t_A`` (2.2) stacked over motions."""
    M = np.vstack([a[:3, :3] - np.eye(3) for a in A])
    rhs = np.concatenate([R_X @ b[:3, 3] - a[:3, 3] for a, b in zip(A, B)])
    return np.linalg.lstsq(M, rhs, rcond=None)[0]


def tsai(A: Sequence[FloatArray], B: Sequence[FloatArray]) -> FloatArray:
    """Tsai-Lenz: ``X`` (4x4) from motions ``A X = X B`` (see the module docstring).

    The modified Rodrigues vectors are twice the vector parts of the sign-consistent motion
    quaternions (:func:`calib.motions.motion_quaternions`): ``P = 2 sin(theta/2) a = 2 v``, which
    keeps half turns (``|P| = 2``, the sign of ``a`` otherwise arbitrary) consistent between
    ``A`` and ``B``. Motions whose gripper rotation is 120 degrees or more (``tr R_A <= 0``) are
    left out of both least-squares systems when at least two others about distinct axes remain:
    there ``P`` is nearly flat in ``theta`` and the rows ``[P_A + P_B]x`` are badly conditioned.
    This is also what OpenCV 4.x does (its ``calibrateHandEye`` TSAI result is reproduced to 1e-13
    on the ViSP data with this rule). Otherwise all motions are used.
    """
    QA, QB = motion_quaternions(A, B)
    keep = [k for k, a in enumerate(A) if np.trace(a[:3, :3]) > 0.0]
    if len(keep) >= 2 and np.linalg.matrix_rank(QA[keep, 1:], tol=1e-9) >= 2:
        A = [A[k] for k in keep]
        B = [B[k] for k in keep]
        QA, QB = QA[keep], QB[keep]
    rows, rhs = [], []
    for qa, qb in zip(QA, QB):
        Pa, Pb = 2.0 * qa[1:], 2.0 * qb[1:]
        rows.append(skew(Pa + Pb))
        rhs.append(Pb - Pa)
    Pp = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
    P = 2.0 * Pp / np.sqrt(1.0 + Pp @ Pp)
    n2 = float(P @ P)
    R = (1.0 - n2 / 2.0) * np.eye(3) + 0.5 * (
        np.outer(P, P) + np.sqrt(max(4.0 - n2, 0.0)) * skew(P)
    )
    R = project_to_rotation(R)
    return make_transform(R, translation_lstsq(A, B, R))


def park(A: Sequence[FloatArray], B: Sequence[FloatArray]) -> FloatArray:
    """Park-Martin: ``R_X = (M^T M)^(-1/2) M^T`` with ``M = sum beta alpha^T``; t by least
    squares.

    ``alpha``, ``beta`` are the rotation vectors of the sign-consistent motion quaternions
    (:func:`calib.motions.motion_quaternions`, so half turns agree). With ``M = U S V^T``,
    ``(M^T M)^(-1/2) M^T = V U^T``: the orthogonal Procrustes solution of ``alpha = R_X beta``,
    computed as Kabsch's ``V diag(1, 1, det(V U^T)) U^T``. That form needs no inverse square root,
    so it stays exact when ``M`` has rank 2 (two motions: the third axis is the cross product of
    the two) and never returns a reflection.
    """
    QA, QB = motion_quaternions(A, B)
    M = np.zeros((3, 3))
    for qa, qb in zip(QA, QB):
        M += np.outer(quat_rotvec(qb), quat_rotvec(qa))
    R, _ = rotation_from_cross_covariance(M)
    return make_transform(R, translation_lstsq(A, B, R))


def _qmat_left(q: FloatArray) -> FloatArray:
    w, x, y, z = q
    return np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])


def _qmat_right(q: FloatArray) -> FloatArray:
    w, x, y, z = q
    return np.array([[w, -x, -y, -z], [x, w, z, -y], [y, -z, w, x], [z, y, -x, w]])


def horaud(A: Sequence[FloatArray], B: Sequence[FloatArray]) -> FloatArray:
    """Horaud-Dornaika: ``q_X`` minimising ``sum |q_A q_X - q_X q_B|^2``; t by least squares."""
    QA, QB = motion_quaternions(A, B)
    S = np.zeros((4, 4))
    for qa, qb in zip(QA, QB):
        D = _qmat_left(qa) - _qmat_right(qb)
        S += D.T @ D
    _, V = np.linalg.eigh(S)
    R = matrix_from_quat(V[:, 0])
    return make_transform(R, translation_lstsq(A, B, R))


def andreff(A: Sequence[FloatArray], B: Sequence[FloatArray]) -> FloatArray:
    """Andreff: rotation and translation from one linear (Kronecker) least-squares system."""
    I3 = np.eye(3)
    rows, rhs = [], []
    for a, b in zip(A, B):
        Ra, ta, Rb, tb = a[:3, :3], a[:3, 3], b[:3, :3], b[:3, 3]
        rows.append(np.hstack([np.kron(I3, Ra) - np.kron(Rb.T, I3), np.zeros((9, 3))]))
        rhs.append(np.zeros(9))
        rows.append(np.hstack([-np.kron(tb[None, :], I3), Ra - I3]))
        rhs.append(-ta)
    x = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
    Rv = x[:9].reshape(3, 3, order="F")  # column-major vec
    d = np.linalg.det(Rv)
    if abs(d) < 1e-12:
        raise InputError("gripper_in_base", "Andreff's system is singular (degenerate motion)")
    Rv = Rv / (np.sign(d) * abs(d) ** (1.0 / 3.0))
    return make_transform(project_to_rotation(Rv), x[9:])


def _dual_part(T: FloatArray, q: FloatArray) -> FloatArray:
    """The dual part ``q' = t q / 2`` of the unit dual quaternion of ``T`` with real part ``q``."""
    return 0.5 * quat_multiply(np.concatenate([[0.0], T[:3, 3]]), q)


def daniilidis(A: Sequence[FloatArray], B: Sequence[FloatArray]) -> FloatArray:
    """Daniilidis: dual-quaternion SVD solution (rotation and translation together)."""
    QA, QB = motion_quaternions(A, B)  # screw congruence needs consistent signs
    blocks = []
    for a, b, qa, qb in zip(A, B, QA, QB):
        qa_d, qb_d = _dual_part(a, qa), _dual_part(b, qb)
        av, bv, avd, bvd = qa[1:], qb[1:], qa_d[1:], qb_d[1:]
        S = np.zeros((6, 8))
        S[:3, 0] = av - bv
        S[:3, 1:4] = skew(av + bv)
        S[3:, 0] = avd - bvd
        S[3:, 1:4] = skew(avd + bvd)
        S[3:, 4] = av - bv
        S[3:, 5:8] = skew(av + bv)
        blocks.append(S)
    _, _, Vt = np.linalg.svd(np.vstack(blocks), full_matrices=False)
    v7, v8 = Vt[6], Vt[7]
    u1, w1 = v7[:4], v7[4:]
    u2, w2 = v8[:4], v8[4:]
    # lambda1 v7 + lambda2 v8 with |q| = 1 and q . q' = 0; s = lambda1 / lambda2
    a_, b_, c_ = u1 @ w1, u1 @ w2 + u2 @ w1, u2 @ w2
    if abs(a_) < 1e-15:
        roots = [-c_ / b_] if abs(b_) > 1e-15 else [0.0]
    else:
        disc = max(b_ * b_ - 4 * a_ * c_, 0.0)
        roots = [(-b_ + np.sqrt(disc)) / (2 * a_), (-b_ - np.sqrt(disc)) / (2 * a_)]
    vals = [s * s * (u1 @ u1) + 2 * s * (u1 @ u2) + u2 @ u2 for s in roots]
    k = int(np.argmax(vals))
    s = float(roots[k])
    lam2 = 1.0 / np.sqrt(vals[k])
    lam1 = s * lam2
    q = lam1 * u1 + lam2 * u2
    qd = lam1 * w1 + lam2 * w2
    t = 2.0 * quat_multiply(qd, quat_conjugate(q))[1:]
    return make_transform(matrix_from_quat(q), t)


#: The methods that need ``R_X`` determined by the rotations alone (Tsai, Park, Horaud solve it
#: from them; Daniilidis' screw congruence takes its half turns' quaternion signs from them); they
#: refuse motions that leave it undetermined (:func:`calib.motions.check_rotation_determined`).
#: Andreff's simultaneous system also uses the translations.
ROTATION_ONLY = ("tsai", "park", "horaud", "daniilidis")

#: ``--method`` name -> solver on motion lists.
AXXB_METHODS: dict[str, Callable[[Sequence[FloatArray], Sequence[FloatArray]], FloatArray]] = {
    "tsai": tsai,
    "park": park,
    "horaud": horaud,
    "andreff": andreff,
    "daniilidis": daniilidis,
}


def calibrate_axxb(
    gripper_in_base: Sequence[Any] | HandEyePoses,
    target_in_camera: Sequence[Any] | None = None,
    method: str = "park",
    pairing: str = "all",
) -> HandEyeResult:
    """Eye-in-hand ``camera_in_gripper`` by an AX=XB method.

    Args:
        gripper_in_base: ``m >= 3`` 4x4 gripper poses, or a :class:`HandEyePoses`.
        target_in_camera: ``m`` 4x4 target poses (omitted with a :class:`HandEyePoses`).
        method: a key of :data:`AXXB_METHODS`.
        pairing: motion pairs ``"all"`` (i < j) or ``"consecutive"``.

    Raises:
        InputError: unknown method, < 3 poses, malformed poses, or degenerate motion (fewer than
            two non-parallel rotation axes; for :data:`ROTATION_ONLY` methods also rotations that
            determine ``R_X`` only up to a half turn).
    """
    t0 = time.perf_counter()
    method = as_choice("method", method, list(AXXB_METHODS))
    poses = HandEyePoses.of(gripper_in_base, target_in_camera)
    A, B = poses.motions(pairing)
    poses.check_motions(A)
    if method in ROTATION_ONLY:
        check_rotation_determined(A, method)
    X = AXXB_METHODS[method](A, B)
    return HandEyeResult(X, method, time.perf_counter() - t0)
