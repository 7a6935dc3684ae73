r"""The initial grasp of a thumb contact (stage 4 of :func:`planning.planner.plan_ours`):
Alg. 5.4's Virtual Finger made concrete.

The other fingers go on the object's far side, around the point where the thumb's normal
leaves it (the VF contact, :func:`planning.candidates.virtual_finger_contact`), side by side
``spacing`` apart along the object's major axis (across the thumb's normal; at most 70 % of
the object's extent that way) or across it, each on the nearest cloud point a pad can touch
(:class:`planning.screens.Touchable`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from armhand.core.errors import InputError
from planning.candidates import ContactSet, major_axis, virtual_finger_contact
from planning.screens import Touchable

if TYPE_CHECKING:
    from robots.arm_hand import ArmHand

__all__ = ["initial_targets", "finger_spacing", "HandRow", "hand_row"]

#: The finger row's sense is set by the hand (:class:`HandRow`) only where the wanted row is at
#: least this far from parallel to the thumb's push (``|u x n_t|``).
ROW_MIN_SINE = 0.3


@dataclass(frozen=True)
class HandRow:
    """Which way a hand's fingers line up: ``chirality`` and the palm's position at the start
    (``palm``, the base frame).

    The fingers' row ``r`` (first non-thumb fingertip to the last), the palm-to-fingers
    direction ``u`` and the thumb-to-fingers direction ``d`` are a frame of fixed handedness
    ``chi = sign(r . (u x d))`` on a hand (the Barrett: -1, the Allegro: +1, at ``q_home``).
    A grasp whose row runs against ``chi (u x n_t)`` (``n_t`` the thumb's push, ``u`` from the
    palm's start toward the grasp) needs the hand turned half a turn about the thumb's push,
    its fingers coming from the far side; or, from where the hand is, the fingers crossed
    (seen on the Panda-Allegro: the index and ring distal links 15-22 mm into each other at
    most of the IK's local minima on the YCB blue cup's grasps, some with every fingertip on
    its target).
    """

    chirality: float
    palm: np.ndarray

    def wanted(self, p_vf: np.ndarray, nt: np.ndarray) -> np.ndarray | None:
        """The row's wanted sense ``chi (u x n_t)`` for the VF contact ``p_vf`` and the thumb's
        push ``nt`` (``None`` where ``u`` lies within :data:`ROW_MIN_SINE` of ``nt``)."""
        u = p_vf - self.palm
        u /= max(float(np.linalg.norm(u)), 1e-12)
        w = self.chirality * np.cross(u, nt)
        return None if np.linalg.norm(w) < ROW_MIN_SINE else w


def hand_row(robot: ArmHand, start: np.ndarray) -> HandRow | None:
    """The :class:`HandRow` of ``robot`` (its chirality at ``q_home``) with the palm at
    ``start``; ``None`` for a hand of fewer than two non-thumb fingers or a degenerate frame."""
    q = robot.q_home
    P = robot.fingertip_positions(q)
    if len(P) < 3:
        return None
    u = P[1:].mean(axis=0) - robot.palm_pose(q)[:3, 3]
    d = P[1:].mean(axis=0) - P[0]
    frame = float((P[-1] - P[1]) @ np.cross(u, d))
    if abs(frame) < 1e-9:
        return None
    return HandRow(float(np.sign(frame)), np.asarray(robot.palm_pose(start)[:3, 3], dtype=float))


def initial_targets(
    contacts: ContactSet,
    thumb: int,
    n_fingers: int,
    spacing: float,
    mode: str = "axis",
    touchable: Touchable | None = None,
    vf_slack: float = 0.0,
    row: HandRow | None = None,
) -> tuple[np.ndarray, np.ndarray] | None:
    """The initial grasp: the thumb's contact and the other fingers around the VF contact,
    side by side along the object's major axis (``mode="axis"``) or across it (``"across"``),
    each on the nearest cloud point a pad can touch (``touchable``; default any cloud point).
    ``None`` when the VF contact has no far side, or (``touchable``) none a pad can touch within
    ``vf_slack`` of it: a thumb pushing down on a low object has its VF contact under it,
    on the table. ``row``: the fingers line up the way the hand's own row runs
    (:class:`HandRow`; default: the object's axis' sign as the eigenvector gives it)."""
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
    want = None if row is None else row.wanted(p_vf, nt)
    if want is not None and side @ want < 0:
        side = -side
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
