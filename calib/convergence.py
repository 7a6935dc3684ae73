"""The thesis' stopping test on the last three iterations (Alg. 2.1 l. 5-13, Alg. 2.2 l. 3-10).

At iteration ``k`` the mean change of the rotation (as the quaternion angle ``acos(q_j . q_{j+1} /
(|q_j| |q_{j+1}|))``) and of the translation ``|p_j - p_{j+1}|`` over the last three steps ``j = k-3
.. k-1`` (over the ``k`` steps available while ``0 < k < 3``) are ``dR`` and ``dp``; the solver
stops when both are below the tolerance ``sigma``.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from armhand.core.frames import quat_angle, quat_from_matrix
from armhand.core.status import CONVERGED, MAX_ITERATIONS, MAX_TIME

__all__ = ["ThreeIterationTest", "SolverLoop"]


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


class SolverLoop:
    """The bookkeeping of an iterative point-set solver (HI-SO(3)R3, GD-SE(3), ICP, CPD).

    It holds the three-iteration test (:attr:`test`), the step count :attr:`k`, the stop
    :attr:`status` (``"max_iterations"`` until something else stops the loop) and the history
    :attr:`hist` (``"cost"``, ``"dR"``, ``"dp"`` then ``extra``; filled only when :attr:`record`).

    Args:
        tol: the three-iteration test's tolerance ``sigma``.
        max_iterations: the iteration cap.
        deadline: the ``time.perf_counter()`` value past which the loop stops (``"max_time"``).
        record: whether the history is kept.
        extra: the solver's own history keys, after ``"cost"``, ``"dR"``, ``"dp"``.
    """

    def __init__(
        self,
        tol: float,
        max_iterations: int,
        deadline: float,
        record: bool,
        extra: Sequence[str] = (),
    ) -> None:
        self.test = ThreeIterationTest(tol)
        self.max_iterations = max_iterations
        self.deadline = deadline
        self.record = record
        self.hist: dict[str, list[float]] = {key: [] for key in ("cost", "dR", "dp", *extra)}
        self.status = MAX_ITERATIONS
        self.k = 0

    def capped(self) -> bool:
        """Whether a cap stops the loop before the next step: ``k`` at the iteration cap (status
        stays ``"max_iterations"``) or the clock past the deadline (status ``"max_time"``)."""
        if self.k >= self.max_iterations:
            return True
        if time.perf_counter() > self.deadline:
            self.status = MAX_TIME
            return True
        return False

    def finished(self) -> bool:
        """Whether the loop ends here: the last step passed the stopping test, or :meth:`capped`."""
        return self.status == CONVERGED or self.capped()

    def stepped(self, done: bool) -> bool:
        """Count one step whose stopping test gave ``done``: record the test's ``dR`` and ``dp``
        and, when ``done``, set the status ``"converged"``. Returns ``done``."""
        self.k += 1
        if self.record:
            self.hist["dR"].append(self.test.dR)
            self.hist["dp"].append(self.test.dp)
        if done:
            self.status = CONVERGED
        return done

    def history(self) -> dict[str, list[float]] | None:
        """The history when it was recorded, else ``None`` (as
        :meth:`calib.result.Registration.of_iterations` takes it)."""
        return self.hist if self.record else None
