"""The planners' one clock: a wall-time budget and the time spent in each stage.

Every planner (ours, the thesis' pipeline, the brute force) starts one :class:`Clock` when
its budget starts and passes it down: a stage asks ``clock.remaining()`` or
``clock.expired()`` and times itself with ``with clock.stage(name):``, so a budget is checked
in one place and never through a closure over a start time. The clock is
``time.perf_counter`` (monotonic, the same in every process on Linux).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["Clock"]


class Clock:
    """A budget of ``budget_s`` seconds from now and the wall time of each named stage.

    Attributes:
        t0: the start (``time.perf_counter()``).
        deadline: ``t0 + budget_s``.
        phases: stage name -> seconds spent in it (summed over its runs).
    """

    def __init__(self, budget_s: float) -> None:
        self.budget_s = float(budget_s)
        self.t0 = time.perf_counter()
        self.deadline = self.t0 + self.budget_s
        self.phases: dict[str, float] = {}

    @classmethod
    def until(cls, deadline: float) -> Clock:
        """A clock from now to the absolute ``deadline`` (``time.perf_counter()`` seconds: a
        worker process holds its caller's deadline, start-up time included)."""
        clock = cls(0.0)
        clock.deadline = float(deadline)
        clock.budget_s = clock.deadline - clock.t0
        return clock

    def remaining(self) -> float:
        """Seconds left before the deadline (negative once past it)."""
        return self.deadline - time.perf_counter()

    def expired(self) -> bool:
        """Whether the deadline has passed."""
        return time.perf_counter() >= self.deadline

    def elapsed(self) -> float:
        """Seconds since the start."""
        return time.perf_counter() - self.t0

    def cap(self, limit_s: float, floor_s: float = 1e-3) -> float:
        """A solve's time cap: ``limit_s`` or the time left, whichever is smaller, at least
        ``floor_s`` (a solver refuses a zero cap)."""
        return max(floor_s, min(limit_s, self.remaining()))

    def add(self, name: str, since: float) -> float:
        """Charge the time from ``since`` to now to stage ``name``; returns now."""
        now = time.perf_counter()
        self.phases[name] = self.phases.get(name, 0.0) + now - since
        return now

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        """Time the block as stage ``name``."""
        since = time.perf_counter()
        try:
            yield
        finally:
            self.add(name, since)
