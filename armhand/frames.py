"""Rigid-body frames: rotations and homogeneous transforms (the single home for frame maths).

Conventions used everywhere in armhand:

* ``X_in_Y`` is the pose of frame X expressed in frame Y, a 4x4 matrix that maps coordinates in X
  to coordinates in Y: ``p_Y = X_in_Y @ [p_X, 1]`` (OpenCV's "X2Y").
* Rotation vectors are axis * angle (the SO(3) log map, thesis erratum 4 / the remark after (4.15)):
  orientation errors are ``log(R_target R^T)``, never Euler-angle differences.
* Lengths are metres, angles radians.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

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
]

FloatArray = NDArray[np.float64]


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
        # Near pi: R + I ~ 2 a a^T; take its column of largest norm, signed like v.
        M = R + np.eye(3)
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
    helper = np.eye(3)[int(np.argmin(np.abs(nu)))]
    t1 = helper - np.dot(helper, nu) * nu
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(nu, t1)
    return np.column_stack([t1, t2, nu])
