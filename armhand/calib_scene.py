"""The calibration drawn in meshcat (``armhand calib images --html``, the notebooks).

:func:`calibration_scene` is the picture: the gripper poses
(large triads), the camera on each (small triads, ``G_i X``; eye-to-hand: the one fixed camera
``X`` and the board on each gripper), the board as calibrated (black points) and, per view, the
board as that view's camera saw it mapped through the chain (coloured points): where they spread,
the views disagree (the robot's pose errors).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from armhand.viewer import Scene
    from calib.from_corners import ImageCalibration

__all__ = ["calibration_scene"]


def calibration_scene(
    res: ImageCalibration, gripper_in_base: Sequence[Any], scene: Scene | None = None
) -> Scene:
    """The calibration ``res`` of views taken at ``gripper_in_base`` (one pose per entry of
    ``res.views``; module docstring)."""
    import matplotlib.pyplot as plt

    from armhand.core.frames import transform_points
    from armhand.viewer import Scene

    if res.board is None:
        raise ValueError("the calibration carries no board")
    sc = scene or Scene()
    corners = res.board.corners_in_target()
    palette = plt.get_cmap("tab10")(np.linspace(0, 1, 10))[:, :3]
    used = [(v, np.asarray(g, dtype=float)) for v, g in zip(res.views, gripper_in_base) if v.used]
    if res.eye_to_hand:
        sc.add_frame("camera", res.X, scale=0.06)
    for k, (v, G) in enumerate(used):
        sc.add_frame(f"gripper/{k}", G, scale=0.05)
        if res.eye_to_hand:  # target_in_camera = X^-1 G Y  ->  seen in base: X T c
            seen = transform_points(res.X @ v.target_in_camera, corners)
            sc.add_points(f"board_on_gripper/{k}", transform_points(G @ res.board_pose, corners),
                          color=[0.1, 0.1, 0.1], size=0.004)  # fmt: skip
        else:  # the board is fixed in the base: seen through the camera on the gripper
            sc.add_frame(f"camera/{k}", G @ res.X, scale=0.025)
            seen = transform_points(G @ res.X @ v.target_in_camera, corners)
        sc.add_points(f"seen/{k}", seen, color=palette[k % 10], size=0.004)
    if not res.eye_to_hand:
        sc.add_points("board", transform_points(res.board_pose, corners), color=[0.1, 0.1, 0.1],
                      size=0.006)  # fmt: skip
    sc.set_camera(azimuth_deg=-60.0, elevation_deg=30.0)
    return sc
