"""A small URDF writer: links, joints and primitive geometry from homogeneous transforms."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray

__all__ = ["rpy_from_matrix", "matrix_from_rpy", "origin_xml", "fmt"]


def fmt(x: float) -> str:
    """Shortest round-trip decimal of ``x`` (exact re-reading, no -0)."""
    v = float(x)
    if abs(v) < 1e-15:
        v = 0.0
    return repr(v)


def rpy_from_matrix(R: ArrayLike) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw (fixed axes X, Y, Z: ``R = Rz(yaw) Ry(pitch) Rx(roll)``) of ``R``."""
    M = np.asarray(R, dtype=float)
    pitch = float(np.arctan2(-M[2, 0], np.hypot(M[0, 0], M[1, 0])))
    if np.hypot(M[0, 0], M[1, 0]) > 1e-10:
        roll = float(np.arctan2(M[2, 1], M[2, 2]))
        yaw = float(np.arctan2(M[1, 0], M[0, 0]))
    else:  # gimbal lock: pitch = +-pi/2, only roll -+ yaw is defined; take yaw = 0
        yaw = 0.0
        roll = float(np.arctan2(-M[1, 2], M[1, 1]))
    return roll, pitch, yaw


def matrix_from_rpy(roll: float, pitch: float, yaw: float) -> FloatArray:
    """Inverse of :func:`rpy_from_matrix`: ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    cr, sr, cp, sp, cy, sy = (np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch),
                              np.cos(yaw), np.sin(yaw))  # fmt: skip
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def origin_xml(T: ArrayLike) -> str:
    """``<origin xyz=... rpy=.../>`` of a 4x4 transform."""
    M = np.asarray(T, dtype=float)
    r, p, y = rpy_from_matrix(M[:3, :3])
    xyz = " ".join(fmt(v) for v in M[:3, 3])
    return f'<origin xyz="{xyz}" rpy="{fmt(r)} {fmt(p)} {fmt(y)}"/>'
