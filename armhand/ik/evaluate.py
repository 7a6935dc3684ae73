"""Success rate and time of an IK method on random reachable targets (the Table 4.2 protocol's
kind): :func:`evaluate`.

Targets: ``n`` configurations drawn uniformly within the joint limits by
``numpy.random.default_rng(seed)`` (:meth:`robots.arm_hand.ArmHand.random_configuration`), each
turned into a :class:`GraspTarget` by forward kinematics (so every target is reachable, within
the limits). Each target is solved from ``q0`` (default ``robot.q_home``, the fixed start) with
:func:`armhand.ik.solve.solve_ik`; a failure is charged its time (the whole budget when it ran
out). Times are wall-clock per solve, measured around the call, one process.

The statistics (:class:`EvaluationStats`) are what the issue's benchmark reports: success rate,
mean / median / p95 time, iterations, restarts and the status counts. ``armhand bench ik``
wraps this function.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.ik.targets import GraspTarget

if TYPE_CHECKING:
    from armhand.ik.result import IKResult
    from robots.arm_hand import ArmHand

__all__ = ["EvaluationStats", "evaluate", "fk_targets", "statistics"]


@dataclass(frozen=True)
class EvaluationStats:
    """Per-solve figures over the targets of one :func:`evaluate` call.

    Attributes:
        robot, method, n, seed: what was evaluated.
        success_rate: fraction of targets solved.
        time_mean_s, time_median_s, time_p95_s, time_max_s: wall time per solve (failures
            charged their time).
        iterations_mean, iterations_median: iterations per solve (all attempts).
        restarts_mean: random restarts per solve.
        statuses: status -> count.
        times_s, successes, iterations: per target, in target order.
        results: the :class:`IKResult` per target (when ``keep_results``).
        settings: the keyword arguments passed to ``solve_ik``.
    """

    robot: str
    method: str
    n: int
    seed: int
    success_rate: float
    time_mean_s: float
    time_median_s: float
    time_p95_s: float
    time_max_s: float
    iterations_mean: float
    iterations_median: float
    restarts_mean: float
    statuses: dict[str, int]
    times_s: FloatArray
    successes: NDArray[np.bool_]
    iterations: NDArray[np.int64]
    results: tuple[IKResult, ...] = ()
    settings: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> str:
        """One line: rate, median / mean / p95 time, iterations, statuses."""
        st = ", ".join(f"{k} {v}" for k, v in sorted(self.statuses.items()))
        return (
            f"{self.robot} {self.method} N={self.n} seed={self.seed}: "
            f"{100 * self.success_rate:.1f} % success, median {1e3 * self.time_median_s:.1f} ms, "
            f"mean {1e3 * self.time_mean_s:.1f} ms, p95 {1e3 * self.time_p95_s:.1f} ms, "
            f"max {1e3 * self.time_max_s:.1f} ms, iterations mean {self.iterations_mean:.1f}, "
            f"restarts mean {self.restarts_mean:.2f} ({st})"
        )

    def to_json(self) -> dict[str, Any]:
        """The figures as JSON (no per-target results)."""
        return {
            "robot": self.robot,
            "method": self.method,
            "n": self.n,
            "seed": self.seed,
            "success_rate": self.success_rate,
            "time_mean_s": self.time_mean_s,
            "time_median_s": self.time_median_s,
            "time_p95_s": self.time_p95_s,
            "time_max_s": self.time_max_s,
            "iterations_mean": self.iterations_mean,
            "iterations_median": self.iterations_median,
            "restarts_mean": self.restarts_mean,
            "statuses": dict(self.statuses),
            "settings": {k: v for k, v in self.settings.items() if _jsonable(v)},
        }


def statistics(
    times_s: ArrayLike,
    successes: ArrayLike,
    iterations: ArrayLike,
    restarts: ArrayLike,
    statuses: list[str],
) -> dict[str, Any]:
    """The figures of a set of solves, one entry per solve in each argument.

    All solves count in ``time_*`` and ``iterations_*`` (a failure is charged its time, the
    whole budget when it ran out); ``solved_time_mean_s`` and ``solved_iterations_mean`` are
    over the solved cases only, as Table 4.2 averages them (``nan`` when none was solved).
    p95 is numpy's linear-interpolation percentile.
    """
    T = np.asarray(times_s, dtype=float)
    ok = np.asarray(successes, dtype=bool)
    its = np.asarray(iterations, dtype=float)
    if T.size == 0:
        raise InputError("times_s", "expected at least one solve")
    nan = float("nan")
    return {
        "n": int(T.size),
        "success_rate": float(ok.mean()),
        "time_mean_s": float(T.mean()),
        "time_median_s": float(np.median(T)),
        "time_p95_s": float(np.percentile(T, 95)),
        "time_max_s": float(T.max()),
        "iterations_mean": float(its.mean()),
        "iterations_median": float(np.median(its)),
        "restarts_mean": float(np.mean(np.asarray(restarts, dtype=float))),
        "solved_time_mean_s": float(T[ok].mean()) if ok.any() else nan,
        "solved_iterations_mean": float(its[ok].mean()) if ok.any() else nan,
        "statuses": dict(sorted(Counter(statuses).items())),
    }


def _jsonable(v: Any) -> bool:
    return v is None or isinstance(v, (bool, int, float, str, dict))


def fk_targets(robot: ArmHand, n: int, seed: int) -> list[GraspTarget]:
    """``n`` reachable targets: forward kinematics of uniform random configurations."""
    rng = np.random.default_rng(seed)
    return [
        GraspTarget.from_configuration(robot, robot.random_configuration(rng)) for _ in range(n)
    ]


def evaluate(
    robot: ArmHand | str,
    n: int = 200,
    seed: int = 12345,
    method: str = "qp",
    max_restarts: int | None = None,
    q0: ArrayLike | None = None,
    keep_results: bool = False,
    progress: Any = None,
    **solve_kwargs: Any,
) -> EvaluationStats:
    """Solve ``n`` forward-kinematics targets (module docstring) and return the statistics.

    Args:
        robot: an :class:`ArmHand` or a registered robot name (``"kuka_barrett"``).
        n: number of targets.
        seed: seed of the target generator (the solver's own ``seed`` is a keyword below).
        method: a registered IK method.
        max_restarts: passed to ``solve_ik`` (``None``: its default; 0: the fixed start alone).
        q0: the start (default ``robot.q_home``).
        keep_results: keep every :class:`IKResult` in the stats.
        progress: optional callable ``progress(k, result)`` after each solve.
        **solve_kwargs: further ``solve_ik`` arguments (``time_budget_s``, ``seed``, ...).
    """
    import robots
    from armhand.ik.solve import solve_ik

    arm = robots.load(robot) if isinstance(robot, str) else robot
    if int(n) < 1:
        raise InputError("n", f"expected at least one target, got {n}")
    kwargs = dict(solve_kwargs)
    if max_restarts is not None:
        kwargs["max_restarts"] = int(max_restarts)
    targets = fk_targets(arm, int(n), int(seed))
    times, ok, its, restarts = [], [], [], []
    statuses: Counter[str] = Counter()
    results = []
    for k, t in enumerate(targets):
        t0 = time.perf_counter()
        res = solve_ik(arm, t, method=method, q0=q0, **kwargs)
        times.append(time.perf_counter() - t0)
        ok.append(res.success)
        its.append(res.iterations)
        restarts.append(res.restarts)
        statuses[res.status] += 1
        if keep_results:
            results.append(res)
        if progress is not None:
            progress(k, res)
    T = np.array(times)
    figures = statistics(T, ok, its, restarts, list(statuses.elements()))
    return EvaluationStats(
        robot=arm.name,
        method=method,
        n=int(n),
        seed=int(seed),
        success_rate=figures["success_rate"],
        time_mean_s=figures["time_mean_s"],
        time_median_s=figures["time_median_s"],
        time_p95_s=figures["time_p95_s"],
        time_max_s=figures["time_max_s"],
        iterations_mean=figures["iterations_mean"],
        iterations_median=figures["iterations_median"],
        restarts_mean=figures["restarts_mean"],
        statuses=figures["statuses"],
        times_s=T,
        successes=np.array(ok, dtype=bool),
        iterations=np.array(its, dtype=np.int64),
        results=tuple(results),
        settings=dict(kwargs, q0=None if q0 is None else np.asarray(q0).tolist()),
    )
