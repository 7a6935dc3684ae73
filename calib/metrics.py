"""Accuracy measures of Section 2.5.3: RAE (2.36), RMCE (2.37), rotation/translation errors."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from armhand.core.errors import InputError
from armhand.core.frames import rotation_angle, so3_log, transform_points
from armhand.core.validation import as_array, as_transform

__all__ = [
    "rae",
    "rmce",
    "rotation_error",
    "translation_error",
    "transform_error",
    "corner_spread",
]


def rae(estimated: Any, truth: Any) -> float:
    """Reconstruction accuracy error (2.36): ``sqrt(mean_i |est_i - truth_i|^2)`` (metres)."""
    E = as_array("estimated", estimated, (None, 3))
    T = as_array("truth", truth, (None, 3))
    if E.shape != T.shape:
        raise InputError("truth", f"has shape {T.shape}, estimated has {E.shape}")
    return float(np.sqrt(np.mean(np.einsum("ij,ij->i", E - T, E - T))))


def rmce(A: Sequence[Any], B: Sequence[Any], X: Any) -> float:
    """Root mean combined error (2.37): ``(1/m) sqrt(sum_i |A_i X - X B_i|_F^2)`` over m motions."""
    Xm = as_transform("X", X)
    if len(A) != len(B) or len(A) == 0:
        raise InputError("B", f"expected as many motions as A ({len(A)}), got {len(B)}")
    s = sum(float(np.sum((np.asarray(a) @ Xm - Xm @ np.asarray(b)) ** 2)) for a, b in zip(A, B))
    return float(np.sqrt(s)) / len(A)


def rotation_error(R_est: Any, R_true: Any) -> float:
    """Geodesic angle between two rotations, radians (stable for tiny angles)."""
    Ra = np.asarray(R_est, dtype=float)
    Rb = np.asarray(R_true, dtype=float)
    ang = float(np.linalg.norm(so3_log(Ra.T @ Rb)))
    return ang if ang < 1e-3 else rotation_angle(Ra, Rb)


def translation_error(t_est: Any, t_true: Any) -> float:
    """Euclidean distance between two translations (metres)."""
    return float(np.linalg.norm(np.asarray(t_est, dtype=float) - np.asarray(t_true, dtype=float)))


def transform_error(T_est: Any, T_true: Any) -> tuple[float, float]:
    """``(rotation error rad, translation error m)`` between two 4x4 transforms."""
    a = np.asarray(T_est, dtype=float)
    b = np.asarray(T_true, dtype=float)
    return rotation_error(a[:3, :3], b[:3, :3]), translation_error(a[:3, 3], b[:3, 3])


def corner_spread(
    gripper_in_base: Sequence[Any], camera_in_gripper: Any, corners_in_camera: Sequence[Any]
) -> float:
    """Mean distance (m) of the board corners mapped to the base, ``G_i X c_ij``, from their mean.

    A fixed board seen from ``m`` poses: each corner ``j`` maps to ``m`` base points, which coincide
    for a perfect X and kinematics; this is the mean distance of those points from corner ``j``'s
    centroid, over all ``i, j``.
    """
    X = as_transform("camera_in_gripper", camera_in_gripper)
    pts = np.array(
        [
            transform_points(np.asarray(g, dtype=float) @ X, np.asarray(c, dtype=float))
            for g, c in zip(gripper_in_base, corners_in_camera)
        ]
    )
    return float(np.mean(np.linalg.norm(pts - pts.mean(axis=0), axis=-1)))
