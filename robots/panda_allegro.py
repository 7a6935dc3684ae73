"""Franka Panda arm + Allegro right hand (23 DoF), composed from example-robot-data.

The Panda's own gripper (``panda_hand`` and its fingers) is removed and the Allegro palm is
mounted on the flange ``panda_link8``, 10 mm out along its z-axis (an adapter plate) plus the
palm's own depth, fingers pointing along the flange axis.

Fingers, thumb first: ``thumb``, ``index``, ``middle``, ``ring``. Each contact point lies on the
fingertip pad, the collision sphere (radius 12 mm) centred at the origin of the Allegro's
``link_*_tip`` frame, on its palmar side: the point ``r x`` of that frame, whose outward surface
normal, the tip frame's +x axis (the direction the fingers flex), is the contact normal (the
push direction). (``link_*_tip`` already sits 26.7 mm, on the thumb 42.3 mm, beyond the last
joint: the pad's centre is the frame's origin.) Joint limits are the URDFs' own.

Joints: the Panda's ``panda_joint1`` ... ``panda_joint7``, then the hand's, renamed after the
finger and the joint's role (:data:`JOINT_NAMES` maps the Allegro URDF's names to these):

==============  ===================  ===========================================================
Allegro         here                 role
==============  ===================  ===========================================================
joint_0.0       index_spread         about the finger's long axis at the knuckle (ab/adduction)
joint_1.0       index_mcp            flexion at the knuckle (metacarpophalangeal)
joint_2.0       index_pip            flexion of the middle phalanx (proximal interphalangeal)
joint_3.0       index_dip            flexion of the distal phalanx (distal interphalangeal)
joint_4.0-7.0   middle_*             the same for the middle finger
joint_8.0-11.0  ring_*               the same for the ring finger
joint_12.0      thumb_opposition     swings the thumb under the palm (about the palm's -x axis)
joint_13.0      thumb_twist          about the thumb's long axis
joint_14.0      thumb_mcp            flexion of the proximal phalanx (metacarpophalangeal)
joint_15.0      thumb_ip             flexion of the distal phalanx (interphalangeal)
==============  ===================  ===========================================================
"""

from __future__ import annotations

import numpy as np

from robots.arm_hand import ArmHand
from robots.composed import CompositionSpec, FingerSpec, compose, composed_urdf

__all__ = ["JOINT_NAMES", "SPEC", "load", "urdf"]

_R = 0.012  # Allegro fingertip sphere radius
_PALM_DEPTH = 0.095  # the Allegro palm box spans z in [-0.095, 0] of palm_link
_MOUNT = np.eye(4)
_MOUNT[2, 3] = 0.010 + _PALM_DEPTH

_ROLES = ("spread", "mcp", "pip", "dip")
_THUMB_ROLES = ("opposition", "twist", "mcp", "ip")
#: Allegro URDF joint name -> the name in this system (finger, then the joint's role).
JOINT_NAMES: dict[str, str] = {
    **{f"joint_{4 * k + i}.0": f"{finger}_{role}"
       for k, finger in enumerate(("index", "middle", "ring")) for i, role in enumerate(_ROLES)},
    **{f"joint_{12 + i}.0": f"thumb_{role}" for i, role in enumerate(_THUMB_ROLES)},
}  # fmt: skip


def _finger(name: str, tip_link: str, joints: tuple[str, ...]) -> FingerSpec:
    """A finger whose contact is the pad sphere's palmar point ``r x`` in ``tip_link``."""
    return FingerSpec(name, tip_link, (_R, 0.0, 0.0), (1.0, 0.0, 0.0),
                      tuple(JOINT_NAMES[j] for j in joints), f"{tip_link}_0", _R)  # fmt: skip


SPEC = CompositionSpec(
    name="panda_allegro",
    description="Franka Panda + Allegro right hand, 23 DoF (example-robot-data, appendModel)",
    arm="panda",
    hand="allegro_right_hand",
    flange_frame="panda_link8",
    mount=tuple(tuple(float(v) for v in row) for row in _MOUNT),
    fingers=(
        _finger("thumb", "link_15.0_tip", ("joint_12.0", "joint_13.0", "joint_14.0", "joint_15.0")),
        _finger("index", "link_3.0_tip", ("joint_0.0", "joint_1.0", "joint_2.0", "joint_3.0")),
        _finger("middle", "link_7.0_tip", ("joint_4.0", "joint_5.0", "joint_6.0", "joint_7.0")),
        _finger("ring", "link_11.0_tip", ("joint_8.0", "joint_9.0", "joint_10.0", "joint_11.0")),
    ),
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
    joint_names=tuple(JOINT_NAMES.items()),
    collision_exclusions=(
        # The thumb's base link (on thumb_twist, two joints from the palm) and the palm box
        # overlap in 69 % of 2000 random in-limit configurations (median -6.8 mm, at most
        # +8.3 mm apart): the primitives meet where the real thumb base is mounted.
        ("palm_link_0", "link_13.0_0", "structural: thumb base overlaps the palm box"),
    ),
)


def load() -> ArmHand:
    """Build the Panda-Allegro system."""
    return compose(SPEC)  # no URDF text kept: :func:`urdf` generates it on demand


def urdf() -> str:
    """The composed system as one URDF (arm and hand URDFs merged)."""
    return composed_urdf(SPEC)
