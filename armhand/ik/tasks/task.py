"""The task interface shared by every IK task (the shape of pink's ``Task``).

A task is a differentiable error ``e(q)`` (``m`` rows) with its Jacobian ``J(q) = de/dq``
(``m x nv``, taken on the model of the :class:`robots.configuration.Configuration` it is given).
The IK drives ``e`` to zero through the first-order model ``e(q + dq) ~ e(q) + J dq``: one step
asks for ``J dq = -gain e``. With a row weight ``w`` (a scalar or one value per row: units per
unit of error, e.g. 1 per metre and 0.05 m per radian), the task becomes the least-squares level

    minimise || w (J dq + gain e) ||^2,   i.e.   A = diag(w) J,   b = -gain diag(w) e,

which :meth:`Task.level` returns as an :class:`armhand.ik.hierarchy.Level`. Within a strict
hierarchy the weight of a level changes nothing but the scaling of its own rows against each
other (a level's optimum set does not depend on a global scale); it matters where several
tasks share one level.

Signs: every error here is *current minus desired* (pink's convention, ``J = de/dq``); the
thesis writes the opposite, ``e_tp = p_td - p_tc`` (4.16), so its step is ``J dq = +e``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.validation import as_array, as_nonnegative
from armhand.ik.hierarchy import Level

if TYPE_CHECKING:
    from robots.configuration import Configuration

__all__ = ["Task", "FingerTask"]


class Task(ABC):
    """An IK task: :meth:`error`, :meth:`jacobian` and the least-squares :meth:`level`.

    Attributes:
        weight: row weight ``w`` (a scalar, or one value per error row), >= 0.
        gain: fraction of the error removed per step (1: a full Gauss-Newton step), in [0, 1].
        name: label for traces and the hierarchy's levels.
    """

    #: number of error rows
    dimension: int = 0

    def __init__(self, weight: ArrayLike = 1.0, gain: float = 1.0, name: str = "") -> None:
        self.weight: FloatArray
        self.gain: float
        self.name: str = name or type(self).__name__
        if (
            type(weight) is float
            and type(gain) is float
            and 0.0 <= weight < np.inf
            and 0.0 <= gain <= 1.0
        ):  # the common case, already valid: skip the array checks (same values)
            self.weight = np.full(self.dimension, weight)
            self.gain = gain
            return
        w = as_array("weight", weight)
        if w.ndim > 1 or (w.ndim == 1 and w.shape[0] != self.dimension):
            raise InputError("weight", f"expected a scalar or {self.dimension} values")
        if np.any(w < 0):
            raise InputError("weight", "must be >= 0")
        self.weight = np.broadcast_to(w, (self.dimension,)).astype(float)
        g = as_nonnegative("gain", gain)
        if g > 1.0:
            raise InputError("gain", f"must lie in [0, 1], got {g}")
        self.gain = g

    @abstractmethod
    def error(self, configuration: Configuration) -> FloatArray:
        """The task error ``e(q)`` (``dimension`` rows; zero when the task is achieved)."""

    @abstractmethod
    def jacobian(self, configuration: Configuration) -> FloatArray:
        """``J(q) = de/dq`` (``dimension x nv``)."""

    def level(self, configuration: Configuration) -> Level:
        """The least-squares level ``A = diag(w) J``, ``b = -gain diag(w) e`` (module docstring)."""
        A, b = self.rows(configuration)
        return Level(A, b, self.name)

    def rows(self, configuration: Configuration) -> tuple[FloatArray, FloatArray]:
        """:meth:`level`'s ``(A, b)`` without the :class:`Level` (the IK's inner loop)."""
        return self._rows(self.error(configuration), self.jacobian(configuration))

    def _rows(self, error: FloatArray, jacobian: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(A, b)`` of an error and its Jacobian (for tasks that compute both at once)."""
        w = self.weight
        return w[:, None] * jacobian, (-self.gain * w) * error

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, gain={self.gain})"


class FingerTask(Task):
    """A task on one finger's contact toward a desired ``target``.

    Args:
        finger: finger index, thumb = 0.
        target: the desired value (the subclass's :meth:`_set_target` validates and keeps it).
        weight, gain: see :class:`Task`.
        name: see :class:`Task` (default: ``label[finger]``, :attr:`label` the subclass's).
    """

    #: the prefix of the default name
    label: str = "finger"
    target: FloatArray

    def __init__(
        self,
        finger: int,
        target: ArrayLike,
        weight: ArrayLike = 1.0,
        gain: float = 1.0,
        name: str = "",
    ) -> None:
        super().__init__(weight, gain, name or f"{self.label}[{finger}]")
        self.finger = int(finger)
        self._set_target(target)

    @abstractmethod
    def _set_target(self, target: ArrayLike) -> None:
        """Validate ``target`` and keep it as :attr:`target` (with what derives from it)."""
