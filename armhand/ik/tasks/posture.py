r"""Posture task: keep the joints near a reference posture (the lowest level, a regulariser).

    e(q) = S (q - q_ref),        J = S

with ``S`` the selection of the chosen columns (default: every physical joint; on the virtual
model the virtual joint's column is left out, its angle being the free functional redundancy).
All joints of the supported systems are revolute with ``nq = nv``, so ``q - q_ref`` is the
configuration-space difference.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.validation import as_array
from armhand.ik.tasks.task import Task

if TYPE_CHECKING:
    from robots.configuration import Configuration

__all__ = ["PostureTask"]


class PostureTask(Task):
    """The physical joints near ``target`` (module docstring).

    Args:
        target: the reference posture of the **physical** model (``robot.nq`` values).
        columns: physical joint indices to regulate (default: all).
        weight: a scalar (one per selected joint is also accepted via an array).
        gain, name: see :class:`armhand.ik.tasks.task.Task`.
    """

    def __init__(
        self,
        target: ArrayLike,
        columns: Sequence[int] | None = None,
        weight: ArrayLike = 1.0,
        gain: float = 1.0,
        name: str = "posture",
    ) -> None:
        self.target: FloatArray = as_array("target", target, (None,)).copy()
        n = self.target.shape[0]
        cols = tuple(range(n)) if columns is None else tuple(int(c) for c in columns)
        if any(c < 0 or c >= n for c in cols):
            raise InputError("columns", f"expected indices in [0, {n}), got {cols}")
        self.columns = cols
        self.dimension = len(cols)
        super().__init__(weight, gain, name)
        self._cache: tuple[bool, FloatArray, FloatArray] | None = None

    def _maps(self, configuration: Configuration) -> tuple[FloatArray, FloatArray]:
        """(q_ref in the configuration's model, selection matrix S)."""
        if self._cache is None or self._cache[0] != configuration.virtual:
            robot = configuration.robot
            if self.target.shape[0] != robot.nq:
                raise InputError("target", f"expected {robot.nq} joint values")
            S = np.zeros((self.dimension, configuration.nv))
            if configuration.virtual:
                k = configuration.virtual_column
                model_cols = [c if k is None or c < k else c + 1 for c in self.columns]
                ref = robot.to_virtual(self.target, 0.0)
            else:
                model_cols = list(self.columns)
                ref = self.target
            S[np.arange(self.dimension), model_cols] = 1.0
            self._cache = (configuration.virtual, np.asarray(ref), S)
        return self._cache[1], self._cache[2]

    def error(self, configuration: Configuration) -> FloatArray:
        """``S (q - q_ref)``."""
        ref, S = self._maps(configuration)
        return np.asarray(S @ (configuration.q - ref))

    def jacobian(self, configuration: Configuration) -> FloatArray:
        """``S``."""
        return self._maps(configuration)[1].copy()
