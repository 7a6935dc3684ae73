"""Inverse kinematics of arm-hand systems for fingertip grasps (Chapter 4; issue 11, in progress).

* :mod:`armhand.ik.hierarchy`: a strict lexicographic stack of least-squares levels under box and
  inequality limits, solved as persistent ProxSuite QPs (:class:`Hierarchy`, :class:`Level`).
"""

from armhand.ik.hierarchy import Hierarchy, HierarchyStep, Level

__all__ = ["Hierarchy", "HierarchyStep", "Level"]
