"""Fingertip position task: put finger ``i``'s contact point on its desired point.

    e(q) = p_i(q) - p_id,        J = dp_i/dq = J_p,i

(3 rows, metres; the thesis' ``e_ip = p_id - p_ic`` of (4.16) with the sign turned, see
:mod:`armhand.ik.tasks.task`). ``p_i`` and ``J_p,i`` come from
:class:`robots.configuration.Configuration` (the contact point on the pad, base frame), on the
physical or the virtual model alike.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.validation import as_array
from armhand.ik.tasks.task import FingerTask

if TYPE_CHECKING:
    from robots.configuration import Configuration

__all__ = ["FingertipPositionTask"]


class FingertipPositionTask(FingerTask):
    """Finger ``finger``'s contact point at ``target`` (module docstring).

    Args:
        finger: finger index, thumb = 0.
        target: desired contact point (3,), metres, base frame.
        weight, gain, name: see :class:`armhand.ik.tasks.task.Task`.
    """

    dimension = 3
    label = "position"

    def _set_target(self, target: ArrayLike) -> None:
        self.target = as_array("target", target, (3,)).copy()

    def error(self, configuration: Configuration) -> FloatArray:
        """``p_i(q) - p_id``."""
        return np.asarray(configuration.positions[self.finger] - self.target)

    def jacobian(self, configuration: Configuration) -> FloatArray:
        """``J_p,i``."""
        return np.asarray(configuration.position_jacobians[self.finger])
