"""The thesis' stopping test on the last three iterations (Alg. 2.1 l. 5-13, Alg. 2.2 l. 3-10).

At iteration ``k`` the mean change of the rotation (as the quaternion angle ``acos(q_j . q_{j+1} /
(|q_j| |q_{j+1}|))``) and of the translation ``|p_j - p_{j+1}|`` over the last three steps ``j = k-3
.. k-1`` (over the ``k`` steps available while ``0 < k < 3``) are ``dR`` and ``dp``; the solver
stops when both are below the tolerance ``sigma``.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from numpy.typing import NDArray

from armhand.core.frames import quat_angle, quat_from_matrix

__all__ = ["ThreeIterationTest"]


class ThreeIterationTest:
    """Stateful dR/dp test: call :meth:`update` with each iterate; it returns ``True`` to stop.

    Args:
        tol: the tolerance ``sigma`` (radians for dR, metres for dp).
    """

    def __init__(self, tol: float) -> None:
        self.tol = float(tol)
        self._q: NDArray[np.float64] | None = None
        self._p: NDArray[np.float64] | None = None
        self._dr: deque[float] = deque(maxlen=3)
        self._dp: deque[float] = deque(maxlen=3)
        self.dR = float("inf")
        self.dp = float("inf")

    def update(self, R: NDArray[np.float64], p: NDArray[np.float64]) -> bool:
        """Record iterate ``(R_k, p_k)``; return whether ``dR < sigma`` and ``dp < sigma``."""
        q = quat_from_matrix(R)
        if self._q is not None and self._p is not None:
            self._dr.append(quat_angle(self._q, q))
            self._dp.append(float(np.linalg.norm(p - self._p)))
            self._refresh()
        self._q, self._p = q, np.array(p, dtype=float)
        return self.dR < self.tol and self.dp < self.tol

    def push(self, step_angle: float, step_dist: float) -> bool:
        """Record one step directly: its quaternion angle (half its rotation angle) and length.

        Solvers that know their step ``R_{k+1} = exp([w]x) R_k`` pass ``|w| / 2``, which equals
        ``acos(q_k . q_{k+1})`` exactly, without converting matrices to quaternions.
        """
        self._dr.append(float(step_angle))
        self._dp.append(float(step_dist))
        self._refresh()
        return self.dR < self.tol and self.dp < self.tol

    def _refresh(self) -> None:
        self.dR = sum(self._dr) / len(self._dr)
        self.dp = sum(self._dp) / len(self._dp)
