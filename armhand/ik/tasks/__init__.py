"""IK tasks, one a module (pink's shape: an error and its Jacobian from a Configuration).

* :class:`Task` (:mod:`.task`): the interface, ``error``, ``jacobian``, ``level``.
* :class:`FingertipPositionTask` (:mod:`.position`): a contact point, (4.16) first half.
* :class:`ContactNormalTask` (:mod:`.normal`): a contact normal, two rows (the sphere's log map,
  the thesis' (4.16)-(4.17) turned by 90 degrees); :func:`thesis_normal_error`,
  :func:`normal_angle` are the thesis' own definitions.
* :class:`PalmOrientationTask` (:mod:`.palm`): the palm orientation, given or estimated from the
  contacts (4.13)-(4.14) (:func:`estimate_palm_rotation`).
* :class:`ClosedChainContactTask` (:mod:`.closed_chain`): the thumb contact's full pose beyond the
  virtual joint (Section 4.6.2), virtual model only.
* :class:`PostureTask` (:mod:`.posture`): a reference posture.
* :class:`PadCentreTask`, :class:`PadConeTask` (:mod:`.pad`): a rolling contact on a fingertip
  pad (:class:`armhand.ik.contact.PadContact`): the pad's centre, and its axis within a cone.
"""

from armhand.ik.tasks.closed_chain import ClosedChainContactTask
from armhand.ik.tasks.normal import (
    ContactNormalTask,
    normal_angle,
    normal_angles,
    sphere_log,
    thesis_normal_error,
)
from armhand.ik.tasks.pad import PadCentreTask, PadConeTask
from armhand.ik.tasks.palm import PalmOrientationTask, estimate_palm_rotation
from armhand.ik.tasks.position import FingertipPositionTask
from armhand.ik.tasks.posture import PostureTask
from armhand.ik.tasks.task import Task

__all__ = [
    "Task",
    "FingertipPositionTask",
    "ContactNormalTask",
    "PalmOrientationTask",
    "ClosedChainContactTask",
    "PostureTask",
    "PadCentreTask",
    "PadConeTask",
    "estimate_palm_rotation",
    "normal_angle",
    "normal_angles",
    "sphere_log",
    "thesis_normal_error",
]
