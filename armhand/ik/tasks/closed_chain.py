r"""The closed-chain contact task (Section 4.6.2): the full pose of the thumb contact held fixed.

On the **virtual model** (:attr:`robots.arm_hand.ArmHand.virtual_model`) the thumb ends in the
virtual revolute joint, about the thumb's contact normal, and beyond it the contact frame
(``robot.contact_frame``): ``T_c(q, v) = T_tip(q) Rot_n(v)``. Holding the *whole* pose of the
contact frame at ``T_d`` (6 rows) pins the contact point and the normal, and leaves the thumb
tip free to turn about the normal: that turn is the virtual joint's column, the thumb's
functional redundancy (Fig. 4.1). The arm and the thumb then form the closed chain of Fig. 4.2,
the object contact being its fixed "base" (4.22): every motion that keeps ``T_c`` fixed is a
motion of the closed chain, and the hierarchy below this level moves only along them (the
elimination of :mod:`armhand.ik.hierarchy` plays the role of (4.23)-(4.24)'s passive-joint
solve, for all joints at once instead of a chosen set of four active ones).

Error and Jacobian (pink's ``FrameTask``; Pinocchio's ``log6`` orders a twist linear first):

    e(q) = log6(T_d^-1 T_c(q)),        J = Jlog6(T_d^-1 T_c) J_c^body,

with ``J_c^body = diag(R_c^T, R_c^T) J_c^lwa`` the contact frame's body Jacobian and ``Jlog6``
the inverse right Jacobian of SE(3).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.validation import as_transform
from armhand.ik.tasks.task import Task

if TYPE_CHECKING:
    from robots.configuration import Configuration

__all__ = ["ClosedChainContactTask"]


class ClosedChainContactTask(Task):
    """The thumb contact frame's pose held at ``target`` (6 rows; module docstring).

    Args:
        target: the desired 4x4 pose of ``robot.contact_frame`` (base frame).
        weight: row weights (linear rows first: per metre, then per radian).
        gain, name: see :class:`armhand.ik.tasks.task.Task`.
    """

    dimension = 6

    def __init__(
        self,
        target: ArrayLike,
        weight: ArrayLike = 1.0,
        gain: float = 1.0,
        name: str = "closed_chain",
    ) -> None:
        super().__init__(weight, gain, name)
        self.target: FloatArray = as_transform("target", target).copy()

    @staticmethod
    def _check(configuration: Configuration) -> None:
        if not configuration.virtual:
            raise InputError(
                "configuration", "the closed-chain task needs the virtual model (virtual=True)"
            )

    def _relative(self, configuration: Configuration) -> tuple[object, FloatArray]:
        import pinocchio as pin

        self._check(configuration)
        T = configuration.frame_pose(configuration.robot.contact_frame)
        Td = self.target
        E = pin.SE3(Td[:3, :3].T @ T[:3, :3], Td[:3, :3].T @ (T[:3, 3] - Td[:3, 3]))
        return E, T

    def error(self, configuration: Configuration) -> FloatArray:
        """``log6(T_d^-1 T_c(q))`` (6,: linear, angular)."""
        import pinocchio as pin

        E, _ = self._relative(configuration)
        return np.asarray(pin.log6(E).vector)

    def jacobian(self, configuration: Configuration) -> FloatArray:
        """``Jlog6(T_d^-1 T_c) J_c^body`` (6 x nv)."""
        return self._error_jacobian(configuration)[1]

    def _error_jacobian(self, configuration: Configuration) -> tuple[FloatArray, FloatArray]:
        import pinocchio as pin

        E, T = self._relative(configuration)
        J = configuration.frame_jacobian(configuration.robot.contact_frame)
        Rt = T[:3, :3].T
        Jb = np.vstack([Rt @ J[:3], Rt @ J[3:]])
        return np.asarray(pin.log6(E).vector), np.asarray(pin.Jlog6(E) @ Jb)

    def rows(self, configuration: Configuration) -> tuple[FloatArray, FloatArray]:
        """:meth:`Task.rows`, the relative pose computed once."""
        e, J = self._error_jacobian(configuration)
        return self._rows(e, J)
