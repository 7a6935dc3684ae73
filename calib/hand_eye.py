r"""Hand-eye calibration from point sets (Section 2.2): eye-in-hand (2.4, 2.7) and eye-to-hand.

*Eye-to-hand* (a fixed camera): the unknown is ``camera_in_base`` itself, the registration
(2.5)-(2.6) of camera points to base points.

*Eye-in-hand* (camera on the gripper): at pose ``i`` the gripper is at :math:`G_i`
(``gripper_in_base``, from kinematics), the camera sees points :math:`c_{ij}` whose base coordinates
:math:`b_{ij}` are known (corners touched by the robot). The per-pose registration gives
:math:`{}^B_C\hat T_i`, and (2.4)/(2.7) :math:`X_i = G_i^{-1}\, {}^B_C\hat T_i`
(``camera_in_gripper``). Two ways to combine poses:

* ``"pooled"`` (default): since :math:`b_{ij} = G_i X c_{ij}` and :math:`G_i` is rigid,
  :math:`\sum_{ij} \|G_i X c_{ij} - b_{ij}\|^2 = \sum_{ij} \|X c_{ij} - G_i^{-1} b_{ij}\|^2`: one
  registration of all :math:`c_{ij}` to all :math:`G_i^{-1} b_{ij}` is the exact least-squares X.
* ``"mean"`` (the thesis' training: "averaging the results from the training data sets"): the
  chordal mean of the :math:`X_i` (rotation: projection of :math:`\sum R_i` onto SO(3); translation:
  the mean).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from armhand.core.errors import InputError
from armhand.core.frames import (
    chordal_mean,
    invert_transform,
    transform_points,
)
from armhand.core.validation import as_choice, as_points, as_transform
from calib.methods import register_points
from calib.result import HandEyeResult

__all__ = ["eye_to_hand", "eye_in_hand", "COMBINE"]


#: How eye-in-hand combines poses.
COMBINE = ("pooled", "mean")


def eye_to_hand(camera: Any, base: Any, method: str = "kabsch", **options: Any) -> HandEyeResult:
    """``camera_in_base`` of a fixed camera from corresponding points (2.5)-(2.6).

    Args:
        camera: ``(n, 3)`` points in the camera frame.
        base: ``(n, 3)`` the same points in the base frame.
        method: a point-set method (:data:`calib.methods.POINT_METHODS`).
        **options: passed to the method.
    """
    reg = register_points(method, camera, base, **options)
    return HandEyeResult(reg.transform, method, reg.time_s, None, "base", [reg])


def eye_in_hand(
    gripper_in_base: Sequence[Any],
    camera_points: Sequence[Any],
    base_points: Any,
    method: str = "kabsch",
    combine: str = "pooled",
    **options: Any,
) -> HandEyeResult:
    """``camera_in_gripper`` X from per-pose point sets (2.4, 2.7).

    Args:
        gripper_in_base: ``m`` 4x4 poses :math:`G_i` (m >= 1).
        camera_points: ``m`` arrays ``(n_i, 3)``: the points seen by the camera at pose ``i``.
        base_points: the same points in the base frame: one ``(n, 3)`` array shared by all poses
            (a fixed board, ``n_i = n``) or ``m`` arrays ``(n_i, 3)``.
        method: a point-set method (:data:`calib.methods.POINT_METHODS`).
        combine: ``"pooled"`` (exact least squares over all poses) or ``"mean"`` (per-pose X_i
            averaged, the thesis' procedure).
        **options: passed to the method.

    Raises:
        InputError: mismatched counts or bad poses/points.
    """
    t0 = time.perf_counter()
    combine = as_choice("combine", combine, list(COMBINE))
    m = len(gripper_in_base)
    if m < 1:
        raise InputError("gripper_in_base", "expected at least 1 pose")
    if len(camera_points) != m:
        raise InputError(
            "camera_points", f"has {len(camera_points)} sets but there are {m} gripper poses"
        )
    G = [as_transform(f"gripper_in_base[{i}]", g) for i, g in enumerate(gripper_in_base)]
    C = [as_points(f"camera_points[{i}]", c, 3) for i, c in enumerate(camera_points)]
    try:
        shared = np.asarray(base_points, dtype=float).ndim == 2
    except (TypeError, ValueError):  # ragged: one set per pose
        shared = False
    if shared:
        Bs = [as_points("base_points", base_points, 3)] * m
    else:
        if len(base_points) != m:
            raise InputError("base_points", f"has {len(base_points)} sets but there are {m} poses")
        Bs = [as_points(f"base_points[{i}]", b, 3) for i, b in enumerate(base_points)]
    for i in range(m):
        if len(C[i]) != len(Bs[i]):
            raise InputError(
                f"camera_points[{i}]", f"has {len(C[i])} points but base has {len(Bs[i])}"
            )
    if combine == "pooled":
        cam = np.vstack(C)
        grip = np.vstack([transform_points(invert_transform(G[i]), Bs[i]) for i in range(m)])
        reg = register_points(method, cam, grip, **options)
        return HandEyeResult(
            reg.transform, method, time.perf_counter() - t0, None, "gripper", [reg]
        )
    regs = [register_points(method, C[i], Bs[i], **options) for i in range(m)]
    Xs = [invert_transform(G[i]) @ regs[i].transform for i in range(m)]  # (2.7)
    return HandEyeResult(chordal_mean(Xs), method, time.perf_counter() - t0, None, "gripper", regs)
