"""Franka Panda arm + Allegro right hand (23 DoF), composed from example-robot-data.

The Panda's own gripper (``panda_hand`` and its fingers) is removed and the Allegro palm is
mounted on the flange ``panda_link8``, 10 mm out along its z-axis (an adapter plate) plus the
palm's own depth, fingers pointing along the flange axis.

Fingers, thumb first: ``thumb``, ``index``, ``middle``, ``ring``. Each contact point lies on the
fingertip pad, the collision sphere (radius 12 mm) centred at the origin of the Allegro's
``link_*_tip`` frame: the point ``r a`` of that frame, whose outward surface normal ``a`` is the
contact normal (the push direction) and the pad cone's axis. ``a`` lies :data:`PAD_TILT` from
the frame's +x axis (the palmar side, the direction the fingers flex) toward its +z axis (the
finger's tip). (``link_*_tip`` already sits 26.7 mm, on the thumb 42.3 mm, beyond the last
joint: the pad's centre is the frame's origin.) Joint limits are the URDFs' own.

**Why the tilt.** The pad sphere sits on the end face of the distal link's collision box
(19.6 x 27.5 mm), which reaches past the plane touching the pad as soon as that plane tilts
toward the finger's base (5 deg on the fingers, 3.5 deg on the thumb, within the IK's 0.8 mm;
:mod:`robots.pad_cone`): about the palmar axis no cone of pad directions is free of the box,
and the planner's 30 deg cone had the IK drive pads the box then kept off the surface (on
``armhand bench anywhere``'s cracker box, grasps ended millimetres off it and their seating
stalled against the box; the figures are in the issue's note, from ad hoc instrumentation).
About ``a`` the cone :data:`PAD_CONE` is free of it
(``free_pad_cone``), and the planner uses it (:attr:`robots.arm_hand.ArmHand.pad_cone`).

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

from dataclasses import replace

import numpy as np

from robots.arm_hand import ArmHand
from robots.composed import CompositionSpec, FingerSpec, compose, composed_urdf

__all__ = ["JOINT_NAMES", "PAD_CONE", "PAD_TILT", "SPEC", "load", "spec", "urdf"]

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


#: the pad axis's tilt from the palmar side (+x of ``link_*_tip``) toward the tip (+z) (rad)
PAD_TILT = float(np.deg2rad(50.0))
#: the pad cone about that axis (rad): every direction in it keeps the distal box within the
#: IK's 0.8 mm of the plane touching the pad (``free_pad_cone``, tests/test_robots_pad_cone.py)
PAD_CONE = float(np.deg2rad(27.0))


def _finger(name: str, tip_link: str, joints: tuple[str, ...], tilt: float) -> FingerSpec:
    """A finger whose contact is the pad sphere's point ``r a`` in ``tip_link``, ``a`` the
    palmar axis tilted by ``tilt`` toward the tip (module docstring)."""
    a = (float(np.cos(tilt)), 0.0, float(np.sin(tilt)))
    return FingerSpec(name, tip_link, (_R * a[0], 0.0, _R * a[2]), a,
                      tuple(JOINT_NAMES[j] for j in joints), f"{tip_link}_0", _R)  # fmt: skip


def spec(pad_tilt: float = PAD_TILT, pad_cone: float | None = PAD_CONE) -> CompositionSpec:
    """The composition with the pad axes tilted by ``pad_tilt`` (rad) and the planner's pad
    cone ``pad_cone`` (module docstring; :data:`SPEC` is the default)."""
    return replace(
        _BASE,
        fingers=tuple(_finger(n, t, j, float(pad_tilt)) for n, t, j in _FINGERS),
        pad_cone=pad_cone,
    )


_FINGERS = (
    ("thumb", "link_15.0_tip", ("joint_12.0", "joint_13.0", "joint_14.0", "joint_15.0")),
    ("index", "link_3.0_tip", ("joint_0.0", "joint_1.0", "joint_2.0", "joint_3.0")),
    ("middle", "link_7.0_tip", ("joint_4.0", "joint_5.0", "joint_6.0", "joint_7.0")),
    ("ring", "link_11.0_tip", ("joint_8.0", "joint_9.0", "joint_10.0", "joint_11.0")),
)

_BASE = CompositionSpec(
    name="panda_allegro",
    description="Franka Panda + Allegro right hand, 23 DoF (example-robot-data, appendModel)",
    arm="panda",
    hand="allegro_right_hand",
    flange_frame="panda_link8",
    mount=tuple(tuple(float(v) for v in row) for row in _MOUNT),
    fingers=(),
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


SPEC = spec()


def load() -> ArmHand:
    """Build the Panda-Allegro system."""
    return compose(SPEC)  # no URDF text kept: :func:`urdf` generates it on demand


def urdf() -> str:
    """The composed system as one URDF (arm and hand URDFs merged)."""
    return composed_urdf(SPEC)
