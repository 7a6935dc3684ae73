r"""A synthetic eye-in-hand experiment like Section 2.5: stereo camera, touched board, 100 views.

* A 9 x 6 board (54 corners like the thesis') lies fixed in the base frame (``target_in_base``).
* The robot *touches* each corner once: the base points are the true corners plus isotropic encoder
  noise ``touch_noise_m`` (the thesis' :math:`\{{}^B P\}`, Fig. 2.3a).
* ``n_views`` camera poses look at the board from 0.35-0.7 m with random roll; the gripper pose is
  ``G_i = camera_in_base_i X^-1`` with the true ``X = camera_in_gripper``; the *recorded* G_i carry
  encoder noise (``gripper_rot_noise_rad``, ``gripper_trans_noise_m``).
* The stereo camera triangulates each corner (the thesis' :math:`\{{}^C P\}`) with noise that grows
  with depth: lateral :math:`\sigma_{xy} = z\sigma_{px}/f`, depth :math:`\sigma_z = z^2 \sqrt 2
  \sigma_{px} / (f b)` (disparity noise), focal ``focal_px``, baseline ``baseline_m``.
* ``target_in_camera`` (the AX=XB input :math:`B_i`) is the board model fitted to the noisy corners.
* The views are split 70/30 into training and validation (``train``, ``val``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.frames import (
    invert_transform,
    make_transform,
    random_rotation,
    rotation_about,
    so3_exp,
    transform_points,
)
from calib.kabsch import kabsch_rt

__all__ = ["SyntheticSetup", "SyntheticData", "make_synthetic", "board_corners", "point_scene"]


def board_corners(cols: int = 9, rows: int = 6, square_m: float = 0.025) -> FloatArray:
    """``(cols * rows, 3)`` inner-corner coordinates in the target frame (z = 0), row-major."""
    g = np.stack(np.meshgrid(np.arange(cols), np.arange(rows)), -1).reshape(-1, 2) * square_m
    return np.column_stack([g, np.zeros(len(g))])


@dataclass(frozen=True)
class SyntheticSetup:
    """Parameters of :func:`make_synthetic` (metres, radians, pixels)."""

    n_views: int = 100
    cols: int = 9
    rows: int = 6
    square_m: float = 0.025
    focal_px: float = 615.0
    baseline_m: float = 0.05
    pixel_noise: float = 0.3
    touch_noise_m: float = 0.5e-3
    gripper_rot_noise_rad: float = 2e-4
    gripper_trans_noise_m: float = 0.2e-3
    distance_range_m: tuple[float, float] = (0.35, 0.7)
    train_fraction: float = 0.7


@dataclass
class SyntheticData:
    """One synthetic data set (see the module docstring); lists are indexed by view."""

    setup: SyntheticSetup
    camera_in_gripper: FloatArray  # the truth X
    target_in_base: FloatArray
    corners_in_target: FloatArray
    corners_in_base_true: FloatArray
    corners_in_base: FloatArray  # touched (noisy), shared by all views
    gripper_in_base_true: list[FloatArray] = field(default_factory=list)
    gripper_in_base: list[FloatArray] = field(default_factory=list)  # recorded (noisy)
    corners_in_camera: list[FloatArray] = field(default_factory=list)  # triangulated (noisy)
    target_in_camera: list[FloatArray] = field(default_factory=list)  # fitted
    train: list[int] = field(default_factory=list)
    val: list[int] = field(default_factory=list)


def _look_at(eye: FloatArray, target: FloatArray, roll: float) -> FloatArray:
    z = target - eye
    z /= np.linalg.norm(z)
    up = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
    x = np.cross(up, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.column_stack([x, y, z]) @ rotation_about([0, 0, 1], roll)
    return make_transform(R, eye)


def make_synthetic(
    setup: SyntheticSetup | None = None, seed: int | np.random.Generator = 0, noise: bool = True
) -> SyntheticData:
    """Generate the experiment's data (``noise=False``: exact measurements, for recovery tests)."""
    s = setup or SyntheticSetup()
    rng = np.random.default_rng(seed)
    X = make_transform(
        rotation_about([0.1, 0.2, 1.0], 0.4) @ rotation_about([1, 0, 0], 0.1), [0.05, -0.03, 0.09]
    )
    corners_t = board_corners(s.cols, s.rows, s.square_m)
    centre_t = corners_t.mean(axis=0)
    target_in_base = make_transform(rotation_about([0, 0, 1], 0.3), [0.55, 0.05, 0.02])
    corners_b = transform_points(target_in_base, corners_t)
    centre_b = transform_points(target_in_base, centre_t)
    k = 1.0 if noise else 0.0
    touched = corners_b + k * rng.normal(scale=s.touch_noise_m, size=corners_b.shape)
    data = SyntheticData(s, X, target_in_base, corners_t, corners_b, touched)
    X_inv = invert_transform(X)
    for _ in range(s.n_views):
        d = rng.uniform(*s.distance_range_m)
        polar = rng.uniform(0.0, np.radians(40.0))
        az = rng.uniform(0.0, 2 * np.pi)
        eye = centre_b + d * np.array(
            [np.sin(polar) * np.cos(az), np.sin(polar) * np.sin(az), np.cos(polar)]
        )
        aim = centre_b + rng.normal(scale=0.02, size=3)
        cam_in_base = _look_at(eye, aim, rng.uniform(-np.pi, np.pi))
        G_true = cam_in_base @ X_inv
        G_rec = make_transform(
            so3_exp(k * rng.normal(scale=s.gripper_rot_noise_rad, size=3)) @ G_true[:3, :3],
            G_true[:3, 3] + k * rng.normal(scale=s.gripper_trans_noise_m, size=3),
        )
        pc = transform_points(invert_transform(cam_in_base), corners_b)
        z = pc[:, 2:3]
        sig_xy = z * s.pixel_noise / s.focal_px
        sig_z = z**2 * np.sqrt(2.0) * s.pixel_noise / (s.focal_px * s.baseline_m)
        noisy = pc + k * rng.normal(size=pc.shape) * np.hstack([sig_xy, sig_xy, sig_z])
        R_tc, t_tc = kabsch_rt(corners_t, noisy)
        data.gripper_in_base_true.append(G_true)
        data.gripper_in_base.append(G_rec)
        data.corners_in_camera.append(noisy)
        data.target_in_camera.append(make_transform(R_tc, t_tc))
    order = rng.permutation(s.n_views)
    n_train = int(round(s.train_fraction * s.n_views))
    data.train = sorted(int(i) for i in order[:n_train])
    data.val = sorted(int(i) for i in order[n_train:])
    return data


def point_scene(
    seed: int | np.random.Generator = 0, noise_m: float = 0.0, depth_m: float = 0.5
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """One registration problem: a slightly warped 9 x 6 grid seen at ``depth_m``.

    Returns:
        ``(camera_points, base_points, camera_in_base)``: 54 points in the camera frame, the same
        points in the base frame (``camera_in_base`` applied), both with isotropic Gaussian noise
        ``noise_m`` added when non-zero.
    """
    rng = np.random.default_rng(seed)
    g = board_corners()[:, :2]
    grid = np.column_stack([g - g.mean(axis=0), 0.01 * rng.normal(size=len(g))])
    C = grid @ random_rotation(rng).T + np.array([0.02, -0.03, depth_m])
    T = make_transform(random_rotation(rng), rng.uniform(-0.5, 0.5, size=3))
    B = transform_points(T, C)
    if noise_m:
        C = C + rng.normal(scale=noise_m, size=C.shape)
        B = B + rng.normal(scale=noise_m, size=B.shape)
    return C, B, T
