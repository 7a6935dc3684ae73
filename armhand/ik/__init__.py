"""Inverse kinematics of arm-hand systems for fingertip grasps (Chapter 4; issue 11, in progress).

* :mod:`armhand.ik.tasks`: the tasks (fingertip position, contact normal (4.16)-(4.17), palm
  orientation (4.13)-(4.14), closed-chain contact (Section 4.6.2), posture), pink's shape.
* :mod:`armhand.ik.targets`: :class:`GraspTarget`, the validated per-finger points and normals.
* :mod:`armhand.ik.result`: :class:`IKResult`, the one result type, and the status vocabulary.
* :mod:`armhand.ik.limits`: joint boxes as step bounds, distance rows from an Environment.
* :mod:`armhand.ik.solve`: :func:`solve_ik`, the one entry (methods by name, :mod:`.problem`'s
  registry); ``qp`` is :mod:`armhand.ik.thumb_first` (Alg. 4.1 priorities, then the closed chain).
* :mod:`armhand.ik.batch`: :func:`solve_ik_batch`, many targets at once on a process pool.
* :mod:`armhand.ik.hierarchy`: a strict lexicographic stack of least-squares levels under box and
  inequality limits, each level's QP solved by the compiled dual active set
  (:mod:`armhand.ik._qp_kernel`; ProxSuite its fallback and a one-option switch;
  :class:`Hierarchy`, :class:`Level`).
* :func:`build_problem` (:mod:`armhand.ik.thumb_first`): every hierarchy level's QP of one IK
  step for a robot, target and configuration, as ``qpsolvers.Problem`` objects
  (:class:`LevelQP`), to hand to another solver (like mink's ``build_ik``).
"""

from armhand.ik.hierarchy import Hierarchy, HierarchyStep, Level, LevelQP
from armhand.ik.problem import METHODS, IKProblem, register_method
from armhand.ik.result import STATUSES, IKResult, PhaseTrace
from armhand.ik.settings import IKSettings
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
    "solve_ik",
    "solve_ik_batch",
    "IKSettings",
    "available_methods",
    "IKProblem",
    "METHODS",
    "register_method",
    "Hierarchy",
    "HierarchyStep",
    "Level",
    "LevelQP",
    "build_problem",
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

from armhand.ik.batch import solve_ik_batch  # noqa: E402
from armhand.ik.solve import available_methods, solve_ik  # noqa: E402  (after the names it needs)
from armhand.ik.thumb_first import build_problem  # noqa: E402
