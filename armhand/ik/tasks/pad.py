r"""The two tasks of a rolling pad contact (:class:`armhand.ik.contact.PadContact`).

:class:`PadCentreTask`: the pad sphere's centre on ``c_id = p_id - r n_id`` (3 rows, metres):

    e(q) = p_i(q) - r n_i(q) - c_id,        J = J_p,i - r J_n,i

(``J_n,i = dn_i/dq = -[n_i]x J_w,i``, :attr:`robots.configuration.Configuration.
normal_jacobians`).

:class:`PadConeTask`: the contact direction ``n_id`` within the pad cone ``alpha`` of the pad's
axis ``n_i(q)``, one row (radians), active only outside the cone:

    e(q) = phi - alpha  (phi > alpha),     J = (v / phi)^T (dv/dq),   v = B^T Log_{n_id}(n_i)

with ``phi = ||v||`` the angle of :class:`armhand.ik.tasks.normal.ContactNormalTask`'s error
``v`` (the same log map, so ``dphi/dq = (v / phi)^T dv/dq``). Inside the cone the row is zero
(``0 dq = 0``): it leaves the step free, and the line search's merit counts only the angle
beyond the cone (:mod:`armhand.ik.thumb_first`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.frames import orthonormal_frame
from armhand.core.validation import as_array, as_unit_vector
from armhand.ik.tasks.normal import _log_map, _log_map_jacobian
from armhand.ik.tasks.task import FingerTask, Task

if TYPE_CHECKING:
    from robots.configuration import Configuration

__all__ = ["PadCentreTask", "PadConeTask"]


class PadCentreTask(Task):
    """Finger ``finger``'s pad centre at ``centre`` (module docstring).

    Args:
        finger: finger index, thumb = 0.
        centre: the desired pad centre ``c_id`` (3,), m, base frame.
        radius: the pad radius ``r`` (m).
        weight, gain, name: see :class:`armhand.ik.tasks.task.Task`.
    """

    dimension = 3

    def __init__(
        self,
        finger: int,
        centre: ArrayLike,
        radius: float,
        weight: ArrayLike = 1.0,
        gain: float = 1.0,
        name: str = "",
    ) -> None:
        super().__init__(weight, gain, name or f"pad_centre[{finger}]")
        self.finger = int(finger)
        self.centre: FloatArray = as_array("centre", centre, (3,)).copy()
        self.radius = float(radius)

    def error(self, configuration: Configuration) -> FloatArray:
        """``p_i - r n_i - c_id``."""
        i = self.finger
        return np.asarray(
            configuration.positions[i] - self.radius * configuration.normals[i] - self.centre
        )

    def jacobian(self, configuration: Configuration) -> FloatArray:
        """``J_p,i - r J_n,i``."""
        i = self.finger
        return np.asarray(
            configuration.position_jacobians[i] - self.radius * configuration.normal_jacobians[i]
        )


class PadConeTask(FingerTask):
    """Finger ``finger``'s pad axis within ``cone`` of ``target`` (1 row; module docstring).

    Args:
        finger: finger index, thumb = 0.
        target: the contact's push direction ``n_id`` (unit).
        cone: the pad cone ``alpha`` (rad).
        weight, gain, name: see :class:`armhand.ik.tasks.task.Task` (the error is in radians).
    """

    dimension = 1
    label = "pad_cone"

    def __init__(
        self,
        finger: int,
        target: ArrayLike,
        cone: float,
        weight: ArrayLike = 1.0,
        gain: float = 1.0,
        name: str = "",
    ) -> None:
        super().__init__(finger, target, weight, gain, name)
        self.cone = float(cone)

    def _set_target(self, target: ArrayLike) -> None:
        self.target = as_unit_vector("target", target).copy()
        self.basis: FloatArray = np.ascontiguousarray(orthonormal_frame(self.target)[:, :2])

    def _error_jacobian(self, configuration: Configuration) -> tuple[FloatArray, FloatArray]:
        """The row's error (1,) and Jacobian (1 x nv) from one evaluation of the log map."""
        v = _log_map(configuration.normals[self.finger], self.basis, self.target)
        phi = float(np.hypot(v[0], v[1]))
        if phi <= self.cone or phi < 1e-12:
            return np.zeros(1), np.zeros((1, configuration.nv))
        n = configuration.normals[self.finger]
        Jn = configuration.normal_jacobians[self.finger]
        Jv = _log_map_jacobian(n, Jn, self.basis, self.target)
        return np.array([phi - self.cone]), np.asarray(((v / phi) @ Jv)[None, :])

    def error(self, configuration: Configuration) -> FloatArray:
        """``[max(phi - alpha, 0)]``."""
        v = _log_map(configuration.normals[self.finger], self.basis, self.target)
        return np.array([max(float(np.hypot(v[0], v[1])) - self.cone, 0.0)])

    def jacobian(self, configuration: Configuration) -> FloatArray:
        """``(v / phi)^T dv/dq`` outside the cone, zero inside (1 x nv)."""
        return self._error_jacobian(configuration)[1]

    def rows(self, configuration: Configuration) -> tuple[FloatArray, FloatArray]:
        """:meth:`Task.rows` from one evaluation of the log map."""
        return self._rows(*self._error_jacobian(configuration))
