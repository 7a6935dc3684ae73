r"""Relative motions of AX=XB as sign-consistent quaternions: the solvers' one rotation extraction.

Every rotation solver of :mod:`calib.axxb` needs, per motion, a representation of :math:`R_A` and of
:math:`R_B` that satisfies the *linear* form of :math:`R_A = R_X R_B R_X^\top`: the rotation vectors
:math:`\alpha = R_X \beta` (Park), the modified Rodrigues vectors :math:`P_A`, :math:`P_B` (Tsai),
the quaternions :math:`q_A q_X = q_X q_B` (Horaud, Daniilidis). All of them are functions of the
unit quaternion, and the quaternion of a rotation is defined only up to sign: :math:`q` and
:math:`-q` are the same rotation, and only one sign of :math:`q_B` satisfies :math:`q_A = q_X q_B
q_X^*`.

Conjugation preserves the scalar part, :math:`w(q_X q_B q_X^*) = w(q_B)`, so with the convention
:math:`w \ge 0` (:func:`armhand.core.frames.quat_from_matrix`) the signs agree automatically
*unless* :math:`w = \cos(\theta/2) \approx 0`, i.e. the motion rotates by (nearly) 180 degrees.
There the sign is set by rounding (at exactly :math:`\pi` both :math:`\pm\beta` are logs of
:math:`R_B`), and a wrong sign turns the motion's equation into a wrong one: this was issue 9 item 3
(0.3-3 rad errors from Tsai, Park, Horaud and Daniilidis on exact data). :func:`motion_quaternions`
fixes the sign of each motion with :math:`|w_A| < ` :data:`NEAR_PI_W` against a sign-free estimate
:math:`R_0` of :math:`R_X`: the null vector of the Kronecker system :math:`(I \otimes R_A - R_B^\top
\otimes I)\operatorname{vec} R_X = 0` (the rotation rows of Andreff's method), which involves no log
and no quaternion, hence no sign.

The axis itself comes from :func:`armhand.core.frames.quat_from_matrix` (Shepperd's method), which
near :math:`\pi` takes the vector part from the *symmetric* part :math:`R + R^\top` of the matrix,
so it is accurate at every angle; :func:`quat_rotvec` turns it into the rotation vector
:math:`2\operatorname{atan2}(|v|, w)\, v/|v|` (its norm exceeds :math:`\pi` when the aligned
:math:`w` is negative: the other, equally valid, log of the same rotation).

**When the rotations alone do not determine** :math:`R_X`. If a rotation :math:`Q \ne I` commutes
with every :math:`R_{A_k}`, then :math:`Q R_X` solves the rotation equations as well as :math:`R_X`.
With two non-parallel motions that are not half turns this cannot happen, but half turns allow it:
motions of :math:`\pi` about x, y and z (and their products) all commute with the half turns about
x, y and z, and two half turns about any axes commute with the half turn about their common normal.
The commutant is the null space of :math:`\sum_k (I \otimes R_{A_k} - R_{A_k}^\top \otimes I)^\top
(\cdots)`, which always holds the identity; :func:`rotation_gap` is its second eigenvalue, zero
exactly when the rotation part is undetermined. Methods that solve the rotation from the rotations
alone (Tsai, Park, Horaud, Shah; Daniilidis takes its half turns' signs from :math:`R_0`) must then
refuse (:func:`check_rotation_determined`); the simultaneous methods (Andreff, Li) also use the
translations and may still determine X.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.frames import project_to_rotation, quat_from_matrix, quat_multiply

__all__ = [
    "NEAR_PI_W",
    "ROTATION_GAP_TOL",
    "rotation_from_rotations",
    "rotation_gap",
    "check_rotation_determined",
    "motion_quaternions",
    "quat_rotvec",
]


#: Motions whose quaternion scalar part ``|w| = |cos(theta/2)|`` is below this (rotations beyond
#: about 151 degrees) get their ``q_B`` sign from the sign-free estimate ``R_0``.
NEAR_PI_W = 0.25
#: :func:`rotation_gap` at or below this means the rotations leave ``R_X`` undetermined. The gap
#: of two motions of angle ``theta`` about axes at angle ``phi`` is of order ``(theta phi)^2``, so
#: this is the square of the existing tolerances (:data:`calib.poses.MIN_MOTION_ANGLE`,
#: :data:`calib.poses.PARALLEL_TOL`, both 1e-3); half turns about x and y rotated by ``pi - eps``
#: give a gap of about ``4 eps^2``.
ROTATION_GAP_TOL = 1e-12


def _kron_rows(Ra: FloatArray, Rb: FloatArray) -> FloatArray:
    """``I (x) R_A - R_B^T (x) I``: ``vec(R_A X - X R_B)`` for column-major ``vec X``."""
    I3 = np.eye(3)
    return np.asarray(np.kron(I3, Ra) - np.kron(Rb.T, I3), dtype=float)


def _kron_normal(RA: FloatArray, RB: FloatArray) -> FloatArray:
    """``sum_k C_k^T C_k`` of :func:`_kron_rows` for stacks ``(K, 3, 3)``, in one pass."""
    I3 = np.eye(3)
    K = len(RA)
    left = np.einsum("ab,kij->kaibj", I3, RA).reshape(K, 9, 9)  # I (x) R_A
    right = np.einsum("kba,ij->kaibj", RB, I3).reshape(K, 9, 9)  # R_B^T (x) I
    C = left - right
    return np.asarray(np.einsum("kji,kjl->il", C, C), dtype=float)


def rotation_from_rotations(A: Sequence[FloatArray], B: Sequence[FloatArray]) -> FloatArray:
    r"""A sign-free least-squares ``R_X`` of ``R_A R_X = R_X R_B``: the null vector of the
    Kronecker system, scaled to ``det = 1`` and projected onto SO(3) (unique when
    :func:`rotation_gap` is positive)."""
    RA = np.array([a[:3, :3] for a in A]).reshape(-1, 3, 3)
    RB = np.array([b[:3, :3] for b in B]).reshape(-1, 3, 3)
    _, V = np.linalg.eigh(_kron_normal(RA, RB))
    M = V[:, 0].reshape(3, 3, order="F")
    if np.linalg.det(M) < 0:
        M = -M
    return project_to_rotation(M)


def rotation_gap(A: Sequence[FloatArray]) -> float:
    """Second-smallest eigenvalue of ``sum_k C_k^T C_k``, ``C_k = I (x) R_Ak - R_Ak^T (x) I``.

    Its null space is the commutant of the gripper rotations (it always holds ``vec I``); a
    second null direction means a rotation ``Q != I`` commutes with every ``R_Ak`` and ``R_X`` is
    determined by the rotations only up to ``Q`` (see the module docstring).
    """
    RA = np.array([a[:3, :3] for a in A]).reshape(-1, 3, 3)
    return float(np.linalg.eigvalsh(_kron_normal(RA, RA))[1])


def check_rotation_determined(A: Sequence[FloatArray], method: str) -> None:
    """Raise :class:`InputError` when the rotations of ``A`` leave ``R_X`` undetermined.

    For the methods that solve the rotation from the rotations alone (``method`` names it in the
    message).
    """
    gap = rotation_gap(A)
    if gap <= ROTATION_GAP_TOL:
        raise InputError(
            "gripper_in_base",
            f"the relative rotations determine R_X only up to a half turn (they all commute with "
            f"a rotation other than the identity, e.g. 180-degree motions about perpendicular "
            f"axes; gap {gap:.1e}): {method} solves the rotation from the rotations alone; use "
            f"andreff, or add a motion about another axis (degenerate motion)",
        )


def quat_rotvec(q: FloatArray) -> FloatArray:
    """Rotation vector ``2 atan2(|v|, w) v / |v|`` of the quaternion ``(w, v)`` (norm in
    ``[0, 2 pi)``; ``> pi`` when ``w < 0``)."""
    v = q[1:]
    s = float(np.linalg.norm(v))
    if s == 0.0:
        return np.zeros(3)
    return (2.0 * np.arctan2(s, q[0]) / s) * v


def motion_quaternions(
    A: Sequence[FloatArray], B: Sequence[FloatArray]
) -> tuple[FloatArray, FloatArray]:
    """Unit quaternions ``(m, 4)`` of the ``R_A`` and ``R_B``, signed so ``q_A = q_X q_B q_X^*``.

    Both have ``w >= 0`` (conjugation preserves the scalar part, so that is the consistent sign),
    except that for motions with ``|w_A| <`` :data:`NEAR_PI_W` (near half turns) the sign of
    ``q_B`` maximises ``q_A . (q_0 q_B q_0^*)``, ``q_0`` the quaternion of
    :func:`rotation_from_rotations` (see the module docstring).
    """
    QA = np.array([quat_from_matrix(a[:3, :3]) for a in A]).reshape(-1, 4)
    QB = np.array([quat_from_matrix(b[:3, :3]) for b in B]).reshape(-1, 4)
    near = np.abs(QA[:, 0]) < NEAR_PI_W
    if np.any(near):
        q0 = quat_from_matrix(rotation_from_rotations(A, B))
        q0c = np.concatenate([q0[:1], -q0[1:]])
        for k in np.flatnonzero(near):
            if QA[k] @ quat_multiply(quat_multiply(q0, QB[k]), q0c) < 0:
                QB[k] = -QB[k]
    return QA, QB
