r"""The initial grasp of a thumb contact (stage 4 of :func:`planning.planner.plan_ours`):
Alg. 5.4's Virtual Finger made concrete.

The other fingers go on the object's far side, around the point where the thumb's normal
leaves it (the VF contact, :func:`planning.candidates.virtual_finger_contact`), side by side
``spacing`` apart along the object's major axis (across the thumb's normal; at most 70 % of
the object's extent that way) or across it, each on the nearest cloud point a pad can touch
(:class:`planning.screens.Touchable`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from armhand.core.errors import InputError
from planning.candidates import ContactSet, major_axis, virtual_finger_contact
from planning.screens import Touchable

if TYPE_CHECKING:
    from robots.arm_hand import ArmHand

__all__ = ["initial_targets", "finger_spacing"]


def initial_targets(
    contacts: ContactSet,
    thumb: int,
    n_fingers: int,
    spacing: float,
    mode: str = "axis",
    touchable: Touchable | None = None,
    vf_slack: float = 0.0,
) -> tuple[np.ndarray, np.ndarray] | None:
    """The initial grasp: the thumb's contact and the other fingers around the VF contact,
    side by side along the object's major axis (``mode="axis"``) or across it (``"across"``),
    each on the nearest cloud point a pad can touch (``touchable``; default any cloud point).
    ``None`` when the VF contact has no far side, or (``touchable``) none a pad can touch within
    ``vf_slack`` of it: a thumb pushing down on a low object has its VF contact under it,
    on the table."""
    pt, nt = contacts.points[thumb], contacts.normals[thumb]
    try:
        p_vf, _ = virtual_finger_contact(contacts, pt, nt)
    except InputError:
        return None
    # the fingers side by side along the object's major axis (across the thumb's normal), as a
    # hand holds a can or a bottle; across it horizontally when the axis runs along the normal
    m = major_axis(contacts.cloud)
    side = m - (m @ nt) * nt
    if mode == "across":
        side = np.cross(nt, side) if np.linalg.norm(side) >= 0.3 else side
    if np.linalg.norm(side) < 0.3:
        side = np.cross(nt, [0.0, 0.0, 1.0])
        if np.linalg.norm(side) < 1e-6:
            side = np.cross(nt, [1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    k = n_fingers - 1
    extent = float(np.ptp(contacts.cloud @ side))
    half = min(spacing * (k - 1) / 2, 0.35 * extent)
    offsets = np.linspace(-half, half, k) if k > 1 else np.zeros(1)
    wanted = p_vf + offsets[:, None] * side
    if touchable is not None:
        vf = int(contacts.cloud_tree.query(p_vf)[1])
        if touchable.tree is None:
            return None
        if not touchable.mask[vf] and touchable.tree.query(p_vf)[0] > vf_slack:
            return None  # the far side is out of the pads' reach (under the object)
        idx = touchable.nearest(wanted)
    else:
        _, idx = contacts.cloud_tree.query(wanted)
    P = np.vstack([pt, contacts.cloud[idx]])
    N = np.vstack([nt, contacts.cloud_normals[idx]])
    return P, N


def finger_spacing(robot: ArmHand) -> float:
    """The non-thumb fingertips' mean adjacent spacing at ``q_home``, clipped to [30, 60] mm."""
    P = robot.fingertip_positions(robot.q_home)[1:]
    if len(P) < 2:
        return 0.05
    return float(np.clip(np.mean(np.linalg.norm(np.diff(P, axis=0), axis=1)), 0.03, 0.06))
