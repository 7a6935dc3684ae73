"""Judging a hand-eye X on real data without its truth: the reprojection of views it did not see.

On real data X is unknown, but a good X predicts where the board appears in a view left out of
the calibration. :func:`holdout_rms` calibrates on all views but one (by any method: ``solve``),
fits the board pose to the training views with that X held fixed (:func:`board_pose_for`, so every
method gets its best board pose), predicts the left-out view's corners through the chain
``X^-1 M_i Y`` and reports their RMS distance to the detected corners, for every view in turn.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy.optimize import least_squares

from armhand.core.arrays import FloatArray
from armhand.core.frames import invert_transform, make_transform
from calib.board import Board
from calib.camera import Intrinsics
from calib.detection import Detection
from calib.joint_refinement import (
    REFINE_MAX_EVALUATIONS,
    ChainData,
    chain_jacobian,
    chain_residuals,
)
from calib.pnp import planar_pnp
from calib.reprojection import rotation_of

__all__ = ["board_pose_for", "holdout_rms", "chain_data"]


#: ``solve(views, gripper_in_base) -> X``.
Solver = Callable[[Sequence[Detection], Sequence[FloatArray]], FloatArray]


def chain_data(
    views: Sequence[Detection],
    gripper_in_base: Sequence[FloatArray],
    board: Board,
    intrinsics: Intrinsics,
    eye_to_hand: bool = False,
) -> ChainData:
    """The views as :class:`calib.joint_refinement.ChainData` (ideal pixels)."""
    obj = board.corners_in_target()
    M = [g if eye_to_hand else invert_transform(g) for g in gripper_in_base]
    f = np.array([intrinsics.fx, intrinsics.fy])
    c = np.array([intrinsics.cx, intrinsics.cy])
    return ChainData.make(
        M, [obj[v.ids] for v in views], [intrinsics.undistort(v.pixels) for v in views], f, c
    )


def board_pose_for(d: ChainData, X: FloatArray) -> FloatArray:
    """The board pose ``Y`` of least reprojection error with ``X`` held fixed."""
    T0 = planar_pnp(d.points[d.view == 0], d.pixels[d.view == 0], d.f, d.c).target_in_camera
    Y0 = invert_transform(d.M[0]) @ X @ T0
    xX = np.r_[0.0, 0.0, 0.0, X[:3, 3]]

    def fun(y: FloatArray) -> FloatArray:
        return chain_residuals(d, X[:3, :3], Y0[:3, :3], np.r_[xX, y])

    def jac(y: FloatArray) -> FloatArray:
        return chain_jacobian(d, X[:3, :3], Y0[:3, :3], np.r_[xX, y])[:, 6:]

    y0 = np.r_[0.0, 0.0, 0.0, Y0[:3, 3]]
    sol = least_squares(fun, y0, jac=jac, method="lm", max_nfev=REFINE_MAX_EVALUATIONS)
    return make_transform(rotation_of(Y0[:3, :3], sol.x[:3]), sol.x[3:])


def holdout_rms(
    views: Sequence[Detection],
    gripper_in_base: Sequence[FloatArray],
    board: Board,
    intrinsics: Intrinsics,
    solve: Solver,
    eye_to_hand: bool = False,
) -> FloatArray:
    """Per view, the RMS (px) of its corners predicted by an X solved without it (module
    docstring)."""
    out = []
    n = len(views)
    for v in range(n):
        rest = [i for i in range(n) if i != v]
        X = solve([views[i] for i in rest], [gripper_in_base[i] for i in rest])
        train = chain_data(
            [views[i] for i in rest], [gripper_in_base[i] for i in rest], board, intrinsics,
            eye_to_hand,
        )  # fmt: skip
        Y = board_pose_for(train, X)
        test = chain_data([views[v]], [gripper_in_base[v]], board, intrinsics, eye_to_hand)
        x = np.r_[0.0, 0.0, 0.0, X[:3, 3], 0.0, 0.0, 0.0, Y[:3, 3]]
        r = chain_residuals(test, X[:3, :3], Y[:3, :3], x).reshape(-1, 2)
        out.append(float(np.sqrt(np.mean(np.sum(r * r, axis=1)))))
    return np.asarray(out)
