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
  \mathcal M^\top`.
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
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armhand.errors import InputError
from armhand.frames import (
    make_transform,
    matrix_from_quat,
    project_to_rotation,
    quat_conjugate,
    quat_from_matrix,
    quat_multiply,
    skew,
    so3_log,
)
from armhand.validation import as_choice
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

FloatArray = NDArray[np.float64]


def translation_lstsq(
    A: Sequence[FloatArray], B: Sequence[FloatArray], R_X: FloatArray
) -> FloatArray:
    """Least-squares ``t_X`` of ``(R_A - I) t_X = R_X t_B - t_A`` (2.2) stacked over motions."""
    M = np.vstack([a[:3, :3] - np.eye(3) for a in A])
    rhs = np.concatenate([R_X @ b[:3, 3] - a[:3, 3] for a, b in zip(A, B)])
    return np.linalg.lstsq(M, rhs, rcond=None)[0]


def _modified_rodrigues(R: FloatArray) -> FloatArray:
    w = so3_log(R)
    th = float(np.linalg.norm(w))
    return np.zeros(3) if th < 1e-12 else 2.0 * np.sin(th / 2.0) * w / th


def tsai(A: Sequence[FloatArray], B: Sequence[FloatArray]) -> FloatArray:
    """Tsai-Lenz: ``X`` (4x4) from motions ``A X = X B`` (see the module docstring).

    Motions whose gripper rotation is 120 degrees or more (``tr R_A <= 0``) are left out of both
    least-squares systems when at least two others remain: there ``P = 2 sin(theta/2) a`` is
    nearly flat in ``theta`` and the rows ``[P_A + P_B]x`` are badly conditioned. This is also
    what OpenCV 4.x does (its ``calibrateHandEye`` TSAI result is reproduced to 1e-13 on the ViSP
    data with this rule). Without two such motions about distinct axes, all motions are used.
    """
    keep = [k for k, a in enumerate(A) if np.trace(a[:3, :3]) > 0.0]
    axes = np.array([_modified_rodrigues(A[k][:3, :3]) for k in keep]).reshape(-1, 3)
    if len(keep) >= 2 and np.linalg.matrix_rank(axes, tol=1e-9) >= 2:
        A = [A[k] for k in keep]
        B = [B[k] for k in keep]
    rows, rhs = [], []
    for a, b in zip(A, B):
        Pa = _modified_rodrigues(a[:3, :3])
        Pb = _modified_rodrigues(b[:3, :3])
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
    squares."""
    M = np.zeros((3, 3))
    for a, b in zip(A, B):
        M += np.outer(so3_log(b[:3, :3]), so3_log(a[:3, :3]))
    lam, V = np.linalg.eigh(M.T @ M)
    R = V @ np.diag(1.0 / np.sqrt(lam)) @ V.T @ M.T
    R = project_to_rotation(R)
    return make_transform(R, translation_lstsq(A, B, R))


def _qmat_left(q: FloatArray) -> FloatArray:
    w, x, y, z = q
    return np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])


def _qmat_right(q: FloatArray) -> FloatArray:
    w, x, y, z = q
    return np.array([[w, -x, -y, -z], [x, w, z, -y], [y, -z, w, x], [z, y, -x, w]])


def horaud(A: Sequence[FloatArray], B: Sequence[FloatArray]) -> FloatArray:
    """Horaud-Dornaika: ``q_X`` minimising ``sum |q_A q_X - q_X q_B|^2``; t by least squares."""
    S = np.zeros((4, 4))
    for a, b in zip(A, B):
        qa = quat_from_matrix(a[:3, :3])
        qb = quat_from_matrix(b[:3, :3])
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


def _dual_quat(T: FloatArray) -> tuple[FloatArray, FloatArray]:
    q = quat_from_matrix(T[:3, :3])
    qd = 0.5 * quat_multiply(np.concatenate([[0.0], T[:3, 3]]), q)
    return q, qd


def daniilidis(A: Sequence[FloatArray], B: Sequence[FloatArray]) -> FloatArray:
    """Daniilidis: dual-quaternion SVD solution (rotation and translation together)."""
    blocks = []
    for a, b in zip(A, B):
        qa, qa_d = _dual_quat(a)
        qb, qb_d = _dual_quat(b)
        if qa[0] * qb[0] < 0:  # screw congruence needs equal scalar parts
            qb, qb_d = -qb, -qb_d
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
            two non-parallel rotation axes).
    """
    t0 = time.perf_counter()
    method = as_choice("method", method, list(AXXB_METHODS))
    poses = (
        gripper_in_base
        if isinstance(gripper_in_base, HandEyePoses)
        else HandEyePoses.make(gripper_in_base, target_in_camera or [])
    )
    A, B = poses.motions(pairing)
    poses.check_motions(A)
    X = AXXB_METHODS[method](A, B)
    return HandEyeResult(X, method, time.perf_counter() - t0)
