"""Rigid-body frames: rotations and homogeneous transforms (the single home for frame maths).

Conventions used everywhere in armhand:

* ``X_in_Y`` is the pose of frame X expressed in frame Y, a 4x4 matrix that maps coordinates in X
  to coordinates in Y: ``p_Y = X_in_Y @ [p_X, 1]`` (OpenCV's "X2Y").
* Rotation vectors are axis * angle (the SO(3) log map, thesis erratum 4 / the remark after (4.15)):
  orientation errors are ``log(R_target R^T)``, never Euler-angle differences.
* Lengths are metres, angles radians.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray

__all__ = [
    "skew",
    "so3_exp",
    "so3_log",
    "rotation_angle",
    "make_transform",
    "invert_transform",
    "transform_points",
    "random_rotation",
    "rotation_about",
    "orthonormal_frame",
    "chordal_mean",
]


def skew(v: ArrayLike) -> FloatArray:
    """Return the 3x3 cross-product matrix ``[v]x`` with ``[v]x w = v x w``."""
    x, y, z = np.asarray(v, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def so3_exp(w: ArrayLike) -> FloatArray:
    """Rodrigues' formula: rotation matrix ``exp([w]x)`` of the rotation vector ``w``."""
    w = np.asarray(w, dtype=float)
    theta = float(np.linalg.norm(w))
    K = skew(w)
    if theta < 1e-8:
        return np.eye(3) + K + 0.5 * K @ K
    return np.eye(3) + np.sin(theta) / theta * K + (1 - np.cos(theta)) / theta**2 * K @ K


def so3_log(R: ArrayLike) -> FloatArray:
    """Rotation vector ``w`` with ``exp([w]x) = R`` and ``|w| <= pi`` (stable near 0 and pi)."""
    R = np.asarray(R, dtype=float)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    # sin(theta) = |v| / 2 and cos(theta) = (tr R - 1) / 2: atan2 is accurate at every angle.
    theta = float(np.arctan2(0.5 * np.linalg.norm(v), 0.5 * (np.trace(R) - 1.0)))
    if theta < 1e-6:
        return 0.5 * v
    if np.pi - theta < 1e-6:
        # Near pi the axis comes from the symmetric part, (R + R^T)/2 - cos(theta) I =
        # (1 - cos theta) a a^T exactly (R + I would add the skew part sin(theta) [a]x, an axis
        # error of order pi - theta); take its column of largest norm, signed like v.
        M = 0.5 * (R + R.T) - 0.5 * (np.trace(R) - 1.0) * np.eye(3)
        k = int(np.argmax(np.linalg.norm(M, axis=0)))
        a = M[:, k] / np.linalg.norm(M[:, k])
        if np.dot(a, v) < 0:
            a = -a
        return a * theta
    return theta / (2.0 * np.sin(theta)) * v


def rotation_angle(R_a: ArrayLike, R_b: ArrayLike) -> float:
    """Geodesic angle (rad) between two rotations: ``|log(R_a^T R_b)|``."""
    M = np.asarray(R_a, dtype=float).T @ np.asarray(R_b, dtype=float)
    return float(np.arccos(np.clip((np.trace(M) - 1.0) / 2.0, -1.0, 1.0)))


def make_transform(R: ArrayLike | None = None, t: ArrayLike | None = None) -> FloatArray:
    """Build the 4x4 transform ``[[R, t], [0, 1]]`` (identity parts where omitted)."""
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = np.asarray(R, dtype=float)
    if t is not None:
        T[:3, 3] = np.asarray(t, dtype=float).reshape(3)
    return T


def invert_transform(T: ArrayLike) -> FloatArray:
    """Inverse of a rigid transform: ``[[R^T, -R^T t], [0, 1]]``."""
    T = np.asarray(T, dtype=float)
    R, t = T[:3, :3], T[:3, 3]
    return make_transform(R.T, -R.T @ t)


def transform_points(T: ArrayLike, points: ArrayLike) -> FloatArray:
    """Apply a rigid transform to an ``(N, 3)`` (or ``(3,)``) array of points."""
    T = np.asarray(T, dtype=float)
    p = np.asarray(points, dtype=float)
    return p @ T[:3, :3].T + T[:3, 3]


def random_rotation(rng: np.random.Generator) -> FloatArray:
    """A rotation drawn uniformly from SO(3) (normalised Gaussian quaternion)."""
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def rotation_about(axis: ArrayLike, angle: float) -> FloatArray:
    """Rotation by ``angle`` about the (not necessarily unit) ``axis``."""
    a = np.asarray(axis, dtype=float)
    return so3_exp(a / np.linalg.norm(a) * angle)


def orthonormal_frame(n: ArrayLike) -> FloatArray:
    """A right-handed rotation whose third column is the unit vector ``n`` (contact frames).

    The first column is chosen deterministically (the axis least aligned with ``n``, projected), so
    the same normal always gives the same frame.
    """
    nu = np.asarray(n, dtype=float)
    nu = nu / np.linalg.norm(nu)
    k = int(np.argmin(np.abs(nu)))
    t1 = -nu[k] * nu  # e_k - (e_k . nu) nu
    t1[k] += 1.0
    t1 /= np.linalg.norm(t1)
    R = np.empty((3, 3))
    R[:, 0] = t1
    R[:, 1] = (  # nu x t1, written out (np.cross's general machinery costs ~10 us)
        nu[1] * t1[2] - nu[2] * t1[1],
        nu[2] * t1[0] - nu[0] * t1[2],
        nu[0] * t1[1] - nu[1] * t1[0],
    )
    R[:, 2] = nu
    return R


# ------------------------------------------------------------------------------------------------
# Quaternions, SE(3) exp/log and rotation projection (added for calib; general frame maths).
# Quaternions are unit 4-vectors in scalar-first order ``(w, x, y, z)``.
# ------------------------------------------------------------------------------------------------

__all__ += [
    "quat_from_matrix",
    "matrix_from_quat",
    "quat_multiply",
    "quat_conjugate",
    "quat_angle",
    "se3_exp",
    "se3_log",
    "project_to_rotation",
]


def quat_from_matrix(R: ArrayLike) -> FloatArray:
    """Unit quaternion ``(w, x, y, z)`` of a rotation matrix, with ``w >= 0`` (Shepperd's method).

    The largest of ``(1 + tr R, 1 + 2 R_kk - tr R)`` picks the numerically safe branch.
    """
    R = np.asarray(R, dtype=float)
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    cands = np.array([tr, R[0, 0], R[1, 1], R[2, 2]])
    k = int(np.argmax(cands))
    if k == 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q = np.array(
            [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
        )
    elif k == 1:
        s = 2.0 * np.sqrt(max(1.0 + R[0, 0] - R[1, 1] - R[2, 2], 0.0))
        q = np.array(
            [(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
        )
    elif k == 2:
        s = 2.0 * np.sqrt(max(1.0 + R[1, 1] - R[0, 0] - R[2, 2], 0.0))
        q = np.array(
            [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s]
        )
    else:
        s = 2.0 * np.sqrt(max(1.0 + R[2, 2] - R[0, 0] - R[1, 1], 0.0))
        q = np.array(
            [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s]
        )
    q /= np.linalg.norm(q)
    return -q if q[0] < 0 else q


def matrix_from_quat(q: ArrayLike) -> FloatArray:
    """Rotation matrix of the quaternion ``(w, x, y, z)`` (normalised first; must be non-zero)."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quat_multiply(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Hamilton product ``a b`` of quaternions ``(w, x, y, z)``: ``R(a b) = R(a) R(b)``."""
    aw, av = float(np.asarray(a)[0]), np.asarray(a, dtype=float)[1:]
    bw, bv = float(np.asarray(b)[0]), np.asarray(b, dtype=float)[1:]
    return np.concatenate([[aw * bw - av @ bv], aw * bv + bw * av + np.cross(av, bv)])


def quat_conjugate(q: ArrayLike) -> FloatArray:
    """Conjugate ``(w, -x, -y, -z)`` (the inverse of a unit quaternion)."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[:1], -q[1:]])


def quat_angle(q_a: ArrayLike, q_b: ArrayLike) -> float:
    """``acos(|q_a . q_b| / (|q_a| |q_b|))``: half the rotation angle between two orientations.

    Computed as ``2 atan2(|a - b|, |a + b|)`` for the normalised, sign-aligned quaternions, which
    equals the arccosine but keeps full precision for tiny angles (where ``acos`` loses half the
    digits). This is the per-step quantity of the thesis' convergence test (Alg. 2.1/2.2 lines 5-7).
    """
    a = np.asarray(q_a, dtype=float)
    b = np.asarray(q_b, dtype=float)
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    if a @ b < 0:
        b = -b
    return float(2.0 * np.arctan2(np.linalg.norm(a - b), np.linalg.norm(a + b)))


def _so3_left_jacobian(w: FloatArray) -> FloatArray:
    theta = float(np.linalg.norm(w))
    K = skew(w)
    if theta < 1e-6:
        return np.eye(3) + 0.5 * K + K @ K / 6.0
    return (
        np.eye(3) + (1 - np.cos(theta)) / theta**2 * K + (theta - np.sin(theta)) / theta**3 * K @ K
    )


def se3_exp(xi: ArrayLike) -> FloatArray:
    """Matrix exponential of the twist ``xi = (omega, v)``: ``exp([[omega]x, v; 0, 0])`` (4x4).

    ``R = exp([omega]x)`` (Rodrigues) and ``t = J(omega) v`` with the left Jacobian
    ``J = I + (1 - cos t)/t^2 K + (t - sin t)/t^3 K^2``.
    """
    xi = np.asarray(xi, dtype=float).reshape(6)
    w, v = xi[:3], xi[3:]
    return make_transform(so3_exp(w), _so3_left_jacobian(w) @ v)


def se3_log(T: ArrayLike) -> FloatArray:
    """Inverse of :func:`se3_exp`: the twist ``(omega, v)`` with ``|omega| <= pi``."""
    T = np.asarray(T, dtype=float)
    w = so3_log(T[:3, :3])
    return np.concatenate([w, np.linalg.solve(_so3_left_jacobian(w), T[:3, 3])])


def project_to_rotation(M: ArrayLike) -> FloatArray:
    """Nearest rotation to a 3x3 matrix in the Frobenius norm: ``U diag(1, 1, det(U V^T)) V^T``."""
    U, _, Vt = np.linalg.svd(np.asarray(M, dtype=float))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt)) or 1.0])
    return U @ D @ Vt


def chordal_mean(transforms: Sequence[ArrayLike]) -> FloatArray:
    """The chordal mean of rigid transforms: the rotation nearest ``sum R_i``
    (:func:`project_to_rotation`) and the mean translation."""
    Ts = [np.asarray(T, dtype=float) for T in transforms]
    R = project_to_rotation(sum(T[:3, :3] for T in Ts))
    return make_transform(R, np.mean([T[:3, 3] for T in Ts], axis=0))
