"""Inverse kinematics of arm-hand systems for fingertip grasps (Chapter 4; issue 11, in progress).

* :mod:`armhand.ik.tasks`: the tasks (fingertip position, contact normal (4.16)-(4.17), palm
  orientation (4.13)-(4.14), closed-chain contact (Section 4.6.2), posture), pink's shape.
* :mod:`armhand.ik.targets`: :class:`GraspTarget`, the validated per-finger points and normals.
* :mod:`armhand.ik.result`: :class:`IKResult`, the one result type, and the status vocabulary.
* :mod:`armhand.ik.hierarchy`: a strict lexicographic stack of least-squares levels under box and
  inequality limits, solved as persistent ProxSuite QPs (:class:`Hierarchy`, :class:`Level`).
"""

from armhand.ik.hierarchy import Hierarchy, HierarchyStep, Level
from armhand.ik.result import STATUSES, IKResult, PhaseTrace
from armhand.ik.targets import GraspTarget
from armhand.ik.tasks import (
    ClosedChainContactTask,
    ContactNormalTask,
    FingertipPositionTask,
    PalmOrientationTask,
    PostureTask,
    Task,
)

__all__ = [
    "Hierarchy",
    "HierarchyStep",
    "Level",
    "IKResult",
    "PhaseTrace",
    "STATUSES",
    "GraspTarget",
    "Task",
    "FingertipPositionTask",
    "ContactNormalTask",
    "PalmOrientationTask",
    "ClosedChainContactTask",
    "PostureTask",
]
