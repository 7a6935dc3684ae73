"""Arm-hand robot models for fingertip grasping.

* :func:`load` (``"kuka_barrett"``, ``"panda_allegro"``) returns an :class:`ArmHand` with the
  Pinocchio model, collision and visual geometry, the fingers (thumb first), the palm frame, the
  home configuration, joint limits, fingertip positions/normals and their Jacobians, and the model
  with the virtual revolute joint at the thumb tip.
* :func:`robots.kuka_barrett.kuka_barrett_urdf` generates the KUKA-Barrett URDF from the thesis'
  DH tables B.1-B.4.
"""

from robots.arm_hand import ArmHand, Finger, ForwardKinematics, ObjectDistance, object_distances
from robots.configuration import Configuration
from robots.environment import Distance, Environment, Obstacle, Table
from robots.registry import available, describe, load

__all__ = [
    "ArmHand",
    "Finger",
    "ForwardKinematics",
    "ObjectDistance",
    "object_distances",
    "available",
    "describe",
    "load",
    "Configuration",
    "Environment",
    "Obstacle",
    "Table",
    "Distance",
]
