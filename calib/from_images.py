"""Hand-eye calibration from board images and gripper poses: detection, then
:func:`calib.from_corners.calibrate_from_corners`.

:func:`calibrate_from_images` detects the board in every image
(:func:`calib.detection.detect_board`, OpenCV), leaves out the images without it (a warning
names each), and calibrates from the rest;
:func:`calibrate_from_files` reads the images, poses, intrinsics and board from files as ``armhand
calib images`` does (:mod:`calib.view_files`, :func:`calib.camera.load_intrinsics`).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from armhand.core.errors import InputError
from calib.board import Board
from calib.camera import Intrinsics, load_intrinsics
from calib.detection import detect_board
from calib.from_corners import ImageCalibration, calibrate_from_corners
from calib.view_files import pair_views

__all__ = ["calibrate_from_images", "calibrate_from_files"]


def calibrate_from_images(
    images: Sequence[Any],
    gripper_in_base: Sequence[Any],
    board: Board,
    intrinsics: Intrinsics,
    eye_to_hand: bool = False,
    loss: str = "soft_l1",
    drop_outliers: bool = True,
    names: Sequence[str] | None = None,
    model_pose_errors: bool = True,
) -> ImageCalibration:
    """Calibrate ``camera_in_gripper`` (or ``camera_in_base`` with ``eye_to_hand``) from images.

    Args:
        images: image paths or grey/BGR arrays, one per gripper pose.
        gripper_in_base: 4x4 gripper poses.
        board: the board's geometry.
        intrinsics: the camera's intrinsics.
        eye_to_hand: a fixed camera, the board on the gripper.
        loss: the refinement's robust loss (:data:`calib.from_corners.LOSSES`).
        drop_outliers: leave outlier views out of the final fit.
        model_pose_errors: model the robot's pose errors when the views show them.
        names: the views' names (default: the file names, or ``view i``).

    Raises:
        InputError: counts differ, fewer than 3 images show the board, or the poses leave X
            undetermined.
    """
    t0 = time.perf_counter()
    if len(images) != len(gripper_in_base):
        raise InputError(
            "gripper_in_base",
            f"has {len(gripper_in_base)} poses but there are {len(images)} images",
        )
    views, poses, missed = [], [], []
    for i, (im, g) in enumerate(zip(images, gripper_in_base)):
        name = (
            names[i] if names else (Path(im).name if isinstance(im, (str, Path)) else f"view {i}")
        )
        det = detect_board(im, board, name)
        if det is None:
            missed.append(name)
            continue
        views.append(det)
        poses.append(g)
    if len(views) < 3:
        raise InputError(
            "images",
            f"the board ({board.label()}) was found in {len(views)} of {len(images)} images; "
            "at least 3 are needed (check --board: inner corners, columns x rows)",
        )
    t_detect = time.perf_counter() - t0
    res = calibrate_from_corners(
        views, poses, board, intrinsics, eye_to_hand, loss, drop_outliers, model_pose_errors
    )
    warnings = [f"{n}: board not found, left out" for n in missed] + res.warnings
    times = {"detect": t_detect, **res.phases, "total": time.perf_counter() - t0}
    return replace(res, warnings=warnings, phases=times)


def calibrate_from_files(
    images: str,
    poses: str,
    board: Board,
    intrinsics: str | Path | Intrinsics,
    eye_to_hand: bool = False,
    loss: str = "soft_l1",
    drop_outliers: bool = True,
    model_pose_errors: bool = True,
) -> ImageCalibration:
    """Calibrate from an image glob, a pose glob (ViSP YAML) or poses JSON, and an intrinsics
    file (:mod:`calib.view_files`)."""
    pairs = pair_views(images, poses)
    cam = intrinsics if isinstance(intrinsics, Intrinsics) else load_intrinsics(intrinsics)
    return calibrate_from_images(
        [str(p) for p, _ in pairs], [g for _, g in pairs], board, cam, eye_to_hand, loss,
        drop_outliers, [p.name for p, _ in pairs], model_pose_errors,
    )  # fmt: skip
