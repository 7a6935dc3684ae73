"""Integrated grasp planning and IK (Chapter 5): from an object on a table to a force-closure
fingertip grasp, the arm-hand configuration that reaches it, and an approach motion.

* :mod:`.candidates`: the Contact Point Analysis (Alg. 5.2), the Virtual Finger's contact
  (Alg. 5.4) and the neighbouring grasps ranked by (5.4);
* :mod:`.qualification`: the qualification tests QT.1-QT.4 and the scaled quality (5.3);
* :mod:`.planner`: our planner and the one entry point :func:`plan_grasp` (``ours``,
  ``thesis``, ``brute``);
* :mod:`.thesis_phases` and :mod:`.thesis`: the thesis' IK phases (Alg. 5.3-5.5) and pipeline
  (Alg. 5.1); :mod:`.brute_force`: its baseline (Alg. 5.6);
* :mod:`.final_check`: the independent coal check of a planned configuration;
* :mod:`.approach`: the pre-grasp and the OMPL approach path;
* :mod:`.result`: :class:`PlanResult`, shared by every planner.
"""

from planning.planner import PLAN_METHODS, PlannerSettings, plan_grasp, plan_ours
from planning.result import PlannedGrasp, PlanResult

__all__ = [
    "plan_grasp",
    "plan_ours",
    "PlannerSettings",
    "PLAN_METHODS",
    "PlanResult",
    "PlannedGrasp",
]
