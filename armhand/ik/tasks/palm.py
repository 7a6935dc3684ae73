r"""Palm orientation task, and the palm orientation estimated from the contacts (4.13)-(4.14).

**Task.** With ``R(q)`` the palm frame's rotation and ``R_d`` the desired one, the error is the
rotation vector of the palm's rotation relative to the desired one, in the palm frame (pink's
``log(T_target^-1 T)`` restricted to rotation):

    e(q) = log(R_d^T R(q)),        J = Jlog3(R_d^T R) R^T J_w,palm

(``J_w,palm`` the palm's world-aligned angular Jacobian; ``R^T J_w`` its body angular velocity;
``Jlog3`` the inverse right Jacobian of SO(3), so that ``log(E exp(d)) = log(E) + Jlog3(E) d``).
This is the angle-axis form that Section 4.4.2 recommends over the Euler-angle difference
(4.15) (thesis erratum 4: Euler angles have representation singularities). ``||e||`` is the
angle between the two orientations.

**Estimate (4.13)-(4.14).** The palm frame of Fig. 4.5(a) from the three finger base points,
with the desired contact points standing in for them (as the thesis does):

    X = p_2 - p_3,   Y = p_1 - (p_2 + p_3) / 2,   Z = X x Y,   X = Y x Z     (normalised)

For ``F > 3`` fingers (thumb first) the other fingers' first and last take the roles of 2 and 3
and their mean the role of the midpoint: ``X = p_2 - p_F``, ``Y = p_1 - mean(p_2..p_F)`` (the
same formula for F = 3). A robot's palm frame need not follow Fig. 4.5's axes, and contact
points are not base points, so :meth:`PalmOrientationTask.from_contacts` maps the estimate onto
the model's palm frame through the offset measured at a reference configuration ``q_ref``:

    R_d = R_est(targets) R_est(p(q_ref))^T R(q_ref),

i.e. the desired palm is turned from ``q_ref``'s palm by the rotation that turns ``q_ref``'s
fingertip triangle onto the target triangle.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.validation import as_points, as_rotation
from armhand.ik.tasks.task import Task

if TYPE_CHECKING:
    from robots.configuration import Configuration

__all__ = ["PalmOrientationTask", "estimate_palm_rotation"]


def estimate_palm_rotation(points: ArrayLike, field: str = "points") -> FloatArray:
    """The palm rotation ``[X Y Z]`` of (4.13)-(4.14) from contact points (thumb first).

    Raises:
        InputError: fewer than 3 points, or the points are (nearly) collinear (no plane).
    """
    P = as_points(field, points, min_count=3)
    X = P[1] - P[-1]
    Y = P[0] - P[1:].mean(axis=0)
    Z = _cross(X, Y)
    nx, ny, nz = (float(np.sqrt(v @ v)) for v in (X, Y, Z))
    if nz < 1e-9 * max(nx * ny, 1e-300) or nx < 1e-12:
        raise InputError(field, "the contact points are collinear: no palm plane (4.13)-(4.14)")
    X = _cross(Y, Z)
    R = np.empty((3, 3))
    R[:, 0] = X / np.sqrt(X @ X)
    R[:, 1] = Y / ny
    R[:, 2] = Z / nz
    return R


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a x b`` of two 3-vectors (``np.cross``'s general machinery costs ~10 us here)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


class PalmOrientationTask(Task):
    """The palm's orientation at ``target`` (3 rows, radians; module docstring).

    Args:
        target: desired 3x3 palm rotation (base frame).
        weight, gain, name: see :class:`armhand.ik.tasks.task.Task`.
    """

    dimension = 3

    def __init__(
        self, target: ArrayLike, weight: ArrayLike = 1.0, gain: float = 1.0, name: str = "palm"
    ) -> None:
        super().__init__(weight, gain, name)
        self.target: FloatArray = as_rotation("target", target).copy()

    @classmethod
    def from_contacts(
        cls,
        points: ArrayLike,
        reference: Configuration,
        weight: ArrayLike = 1.0,
        gain: float = 1.0,
        name: str = "palm",
    ) -> PalmOrientationTask:
        """The target estimated from the desired contact ``points`` (4.13)-(4.14), mapped onto
        the model's palm frame through ``reference`` (module docstring)."""
        R_targets = estimate_palm_rotation(points, "targets.points")
        return cls.from_estimate(R_targets, reference, weight, gain, name)

    @classmethod
    def from_estimate(
        cls,
        rotation: ArrayLike,
        reference: Configuration,
        weight: ArrayLike = 1.0,
        gain: float = 1.0,
        name: str = "palm",
    ) -> PalmOrientationTask:
        """:meth:`from_contacts` with the targets' estimate ``R_est(targets)`` already made
        (``rotation``, by :func:`estimate_palm_rotation`): the same target rotation."""
        R_ref = estimate_palm_rotation(reference.positions, "reference fingertips")
        R_palm = reference.palm_pose[:3, :3]
        return cls(np.asarray(rotation) @ R_ref.T @ R_palm, weight, gain, name)

    def _relative(self, configuration: Configuration) -> tuple[FloatArray, FloatArray]:
        R = configuration.palm_pose[:3, :3]
        return np.asarray(self.target.T @ R), R

    def error(self, configuration: Configuration) -> FloatArray:
        """``log(R_d^T R(q))`` (3,)."""
        import pinocchio as pin

        E, _ = self._relative(configuration)
        return np.asarray(pin.log3(E))

    def jacobian(self, configuration: Configuration) -> FloatArray:
        """``Jlog3(R_d^T R) R^T J_w,palm`` (3 x nv)."""
        return self._error_jacobian(configuration)[1]

    def _error_jacobian(self, configuration: Configuration) -> tuple[FloatArray, FloatArray]:
        import pinocchio as pin

        E, R = self._relative(configuration)
        Jw = configuration.palm_jacobian[3:]
        return np.asarray(pin.log3(E)), np.asarray((pin.Jlog3(E) @ R.T) @ Jw)

    def rows(self, configuration: Configuration) -> tuple[FloatArray, FloatArray]:
        """:meth:`Task.rows`, the relative rotation computed once."""
        e, J = self._error_jacobian(configuration)
        return self._rows(e, J)
