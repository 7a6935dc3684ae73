"""Franka Panda arm + Allegro right hand (23 DoF), composed from example-robot-data.

The Panda's own gripper (``panda_hand`` and its fingers) is removed and the Allegro palm is
mounted on the flange ``panda_link8``, 10 mm out along its z-axis (an adapter plate) plus the
palm's own depth, fingers pointing along the flange axis.

Fingers, thumb first: ``thumb`` (joints 12-15), ``index`` (0-3), ``middle`` (4-7), ``ring``
(8-11). Each contact point lies on the fingertip sphere (radius 12 mm) on its palmar side, the
tip link's +x axis, which is also the contact normal (the push direction). Joint limits are the
URDFs' own.
"""

from __future__ import annotations

import numpy as np

from robots.arm_hand import ArmHand
from robots.composed import CompositionSpec, FingerSpec, compose, composed_urdf

__all__ = ["SPEC", "load", "urdf"]

_R = 0.012  # Allegro fingertip sphere radius
_PALM_DEPTH = 0.095  # the Allegro palm box spans z in [-0.095, 0] of palm_link
_MOUNT = np.eye(4)
_MOUNT[2, 3] = 0.010 + _PALM_DEPTH

SPEC = CompositionSpec(
    name="panda_allegro",
    description="Franka Panda + Allegro right hand, 23 DoF (example-robot-data, appendModel)",
    arm="panda",
    hand="allegro_right_hand",
    flange_frame="panda_link8",
    mount=tuple(tuple(float(v) for v in row) for row in _MOUNT),
    fingers=(
        FingerSpec(
            "thumb",
            "link_15.0_tip",
            (_R, 0.0, 0.0423),
            (1.0, 0.0, 0.0),
            ("joint_12.0", "joint_13.0", "joint_14.0", "joint_15.0"),
            "link_15.0_tip_0",
        ),
        FingerSpec(
            "index",
            "link_3.0_tip",
            (_R, 0.0, 0.0267),
            (1.0, 0.0, 0.0),
            ("joint_0.0", "joint_1.0", "joint_2.0", "joint_3.0"),
            "link_3.0_tip_0",
        ),
        FingerSpec(
            "middle",
            "link_7.0_tip",
            (_R, 0.0, 0.0267),
            (1.0, 0.0, 0.0),
            ("joint_4.0", "joint_5.0", "joint_6.0", "joint_7.0"),
            "link_7.0_tip_0",
        ),
        FingerSpec(
            "ring",
            "link_11.0_tip",
            (_R, 0.0, 0.0267),
            (1.0, 0.0, 0.0),
            ("joint_8.0", "joint_9.0", "joint_10.0", "joint_11.0"),
            "link_11.0_tip_0",
        ),
    ),  # fmt: skip
    palm_frame="palm_link",
    # Panda "ready" posture; Allegro: index, thumb, middle, ring (model order), half open.
    q_home=(
        0.0,
        -0.785,
        0.0,
        -2.356,
        0.0,
        1.571,
        0.785,
        0.0,
        0.3,
        0.3,
        0.3,
        1.3,
        0.4,
        0.3,
        0.3,
        0.0,
        0.3,
        0.3,
        0.3,
        0.0,
        0.3,
        0.3,
        0.3,
    ),  # fmt: skip
    arm_lock_joints=("panda_finger_joint1", "panda_finger_joint2"),
    arm_drop_links=("panda_hand", "panda_leftfinger", "panda_rightfinger", "panda_hand_tcp"),
)


def load() -> ArmHand:
    """Build the Panda-Allegro system."""
    robot = compose(SPEC)
    robot.urdf = None  # generated on demand by :func:`urdf`
    return robot


def urdf() -> str:
    """The composed system as one URDF (arm and hand URDFs merged)."""
    return composed_urdf(SPEC)
