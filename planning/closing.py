r"""Closing the fingers on the true surface: what a hand does after it reaches a planned grasp.

A planned grasp puts each pad on the surface the planner MODELLED; a real hand then closes each
finger until it touches (the Barrett hand's breakaway clutches, a guarded move of the Allegro's
joints; GraspIt!'s "auto-grasp", Miller and Allen 2004, evaluates grasps the same way). On a
mesh the model is the truth and closing moves nothing; on a single-view cloud with a completed
back (:mod:`armhand.core.objects.completion`) the inferred surface is 1-5 mm off, and the
fingers on it touch the true object a little earlier or later than planned.

:func:`close_fingers` models that, finger by finger, the arm held still: the finger's own joints
(those of no other finger: not the Barrett's shared spread ``ab``) move as a compliant finger
pushing along its push axis ``n`` does: ``dq ~ W J^T n`` (``J`` the pad centre
``c = p - r n``'s Jacobian in those joints, ``J_p - r J_n``; ``W`` each joint's range, so the
Barrett's distal joint follows its proximal one at the ratio of their ranges, 0.34, near the
mechanism's 1/3), re-linearised every :data:`STEP_M` of pad travel and clipped to the joint
limits. A pad with a gap to the true surface (:func:`planning.true_surface.nearest_surface`,
less the pad radius) closes until the gap reaches 0; a pad inside it opens until it leaves (a
closing finger would have stopped there), each within :data:`TRAVEL_M`; the touch is bisected
on the last step. A finger that finds no surface within its travel (or is stopped by its joint
limits first) is ``"missed"`` and left as planned. The closed
configuration is then judged by :func:`planning.verdict.judge_grasp` like any other: the angle
at the new touch point, the exact Q there, no other link on the surface.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from planning.true_surface import nearest_surface

if TYPE_CHECKING:
    from armhand.core.objects import ObjectModel
    from robots.arm_hand import ArmHand

__all__ = ["Closure", "close_fingers", "TRAVEL_M", "STEP_M"]


#: How far a finger may close (or open) from the plan (m of pad travel).
TRAVEL_M = 0.015
#: The closing's step (m of pad travel).
STEP_M = 0.0005


@dataclass(frozen=True)
class Closure:
    """The fingers closed on the true surface (:func:`close_fingers`).

    Attributes:
        q: the closed configuration.
        travel_m: each finger's pad travel from the plan to its touch (m; > 0: it closed
            further, < 0: it stopped short; 0 where it did not touch).
        touched: whether each finger found the surface within its travel.
        status: per finger, ``"touched"`` or ``"missed"`` (no surface within the travel).
    """

    q: FloatArray
    travel_m: tuple[float, ...]
    touched: tuple[bool, ...]
    status: tuple[str, ...]


def _own_joints(robot: ArmHand) -> list[list[int]]:
    """Each finger's own joints (in ``q``): those of no other finger."""
    names = robot.joint_names
    count: dict[str, int] = {}
    for f in robot.fingers:
        for j in f.joints:
            count[j] = count.get(j, 0) + 1
    return [[names.index(j) for j in f.joints if count[j] == 1] for f in robot.fingers]


def _direction(robot: ArmHand, q: FloatArray, i: int, cols: list[int], r: float,
               lo: FloatArray, hi: FloatArray) -> FloatArray:  # fmt: skip
    """The finger's closing step direction at ``q`` (module docstring): ``W J^T n`` over its own
    joints, scaled to move the pad centre by about 1 m along ``n`` per unit; zeros where the
    finger cannot push along ``n``."""
    Jc = robot.fingertip_jacobians(q)[i][:, cols] - r * robot.normal_jacobians(q)[i][:, cols]
    n = robot.fingertip_normals(q)[i]
    d = (hi[cols] - lo[cols]) * (Jc.T @ n)
    rate = float(n @ (Jc @ d))
    dq = np.zeros(len(q))
    if rate > 1e-9:
        dq[cols] = d / rate
    return dq


def _gap(robot: ArmHand, q: FloatArray, i: int, r: float, obj: ObjectModel) -> float:
    c = robot.fingertip_positions(q)[i] - r * robot.fingertip_normals(q)[i]
    return float(nearest_surface(obj, c[None]).signed_distances[0] - r)


def close_fingers(
    robot: ArmHand, q: ArrayLike, obj: ObjectModel, radii: ArrayLike, travel: float = TRAVEL_M
) -> Closure:
    """Close each finger of ``robot`` at ``q`` onto ``obj``'s true surface (module docstring).

    Args:
        robot: the arm-hand system.
        q: the planned configuration.
        obj: the true object (a primitive, a mesh or a cloud) in the base frame.
        radii: the pad radius of each finger (m; 0: point contacts).
        travel: how far each finger opens first and may close beyond the plan (m).
    """
    q0 = robot.check_q(q, "q")
    radii = np.asarray(radii, dtype=float)
    lo, hi = robot.lower, robot.upper
    out = q0.copy()
    travels, touched, status = [], [], []
    for i, cols in enumerate(_own_joints(robot)):
        r = float(radii[i])
        g0 = _gap(robot, q0, i, r, obj)
        sign = 1.0 if g0 > 0.0 else -1.0  # close into a gap, open out of a penetration
        qa, moved, hit = q0, 0.0, None
        while moved < travel - 1e-12:
            dq = _direction(robot, qa, i, cols, r, lo, hi)
            qb = np.clip(qa + sign * STEP_M * dq, lo, hi)
            if not np.any(qb != qa):
                break  # at the joint limits, or no push along the axis
            moved += STEP_M
            if (_gap(robot, qb, i, r, obj) > 0.0) != (g0 > 0.0):
                hit = (qa, qb)
                break
            qa = qb
        if hit is None:
            travels.append(0.0)
            touched.append(False)
            status.append("missed")
            continue
        a, b = 0.0, 1.0  # bisect on the segment qa -> qb: the first point on the surface
        qa, qb = hit
        while np.abs(qb - qa).max() * (b - a) > 1e-5:
            m = (a + b) / 2
            inside = _gap(robot, qa + m * (qb - qa), i, r, obj) <= 0.0
            a, b = (a, m) if inside == (sign > 0) else (m, b)
        t = b if sign > 0 else a
        out[cols] = (qa + t * (qb - qa))[cols]
        travels.append(sign * moved)
        touched.append(True)
        status.append("touched")
    return Closure(out, tuple(travels), tuple(touched), tuple(status))
