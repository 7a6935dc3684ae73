"""Our planner judged in one process and on a pool (``plan_ours(workers=n)``) on benchmark
problems: every object of ``armhand bench plan`` (the thesis' four and the YCB scans, built-in
stand-ins without them) at one placement, without the approach, each problem planned both ways
one after the other in this process (a measurement script, not a test:
``python docs/experiments/planner_workers_runs.py --help``).

It prints each problem's two times, whether the two plans are the same (success, q, contacts,
tallies) and the median and extreme ratios of the one-process time to the pool's. The pool is
started (and warmed on one plan) before the first timed problem: its start is paid once per
process and is not a plan's cost.

Measured (2-core AMD EPYC, 2 workers, placement (0.6, 0), the planner with the hull-depth
screen and the relaxed pass): the same plan on 20 of 20; 67.8 s in all in one process, 60.0 s
on the pool (1.13x); per problem a median of 1.00x, 0.51x to 1.34x (1.15-1.28x on the four
problems over 8 s; a second run: median 0.92x, 0.59x to 1.38x). Before those changes (2-core
Xeon), when more thumbs were judged per plan: 49.9 s against 39.2 s (1.27x), median 1.10x. An
earlier version that waited for every job of a batch (no early stop after a success): median
1.13x, 0.38x to 1.86x.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import robots
from armhand.core.objects import resolve_object
from planning.bench import POSITIONS, problems
from planning.planner import plan_ours


def _same(a, b) -> bool:  # type: ignore[no-untyped-def]
    keys = ("success", "reason", "rejections", "candidates", "iterations")
    if any(getattr(a, k) != getattr(b, k) for k in keys):
        return False
    if not a.success:
        return True
    return np.array_equal(a.q, b.q) and np.array_equal(a.grasp.points, b.grasp.points)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2, help="the pool's processes")
    ap.add_argument("--placement", type=int, default=1, help="index into planning.bench.POSITIONS")
    ap.add_argument("--time-budget", type=float, default=20.0, help="per problem (s)")
    a = ap.parse_args()
    robot = robots.load("kuka_barrett")
    x, y = POSITIONS[a.placement]
    names = list(dict.fromkeys(p.object for p in problems()[0]))
    warm = resolve_object("can").placed(x, y, 0.0)
    plan_ours(robot, warm, approach=False, workers=a.workers)  # start the pool
    plan_ours(robot, warm, approach=False)
    ratios, same = [], 0
    for name in names:
        obj = resolve_object(name).placed(x, y, 0.0)
        t = time.perf_counter()
        one = plan_ours(robot, obj, seed=0, time_budget_s=a.time_budget, approach=False)
        t1 = time.perf_counter() - t
        t = time.perf_counter()
        pool = plan_ours(robot, obj, seed=0, time_budget_s=a.time_budget, approach=False,
                         workers=a.workers)  # fmt: skip
        t2 = time.perf_counter() - t
        ok = _same(one, pool)
        same += ok
        ratios.append(t1 / t2)
        print(f"{name:24s} success {one.success!s:5s} one {t1:6.2f} s  pool {t2:6.2f} s  "
              f"x{t1 / t2:4.2f}  {'same' if ok else 'DIFFERENT'}", flush=True)  # fmt: skip
    r = np.array(ratios)
    print(f"{len(r)} problems at {(x, y)}, {a.workers} workers: same plan {same}/{len(r)}; "
          f"one-process / pool time: median {np.median(r):.2f}x, min {r.min():.2f}x, "
          f"max {r.max():.2f}x")  # fmt: skip


if __name__ == "__main__":
    main()
