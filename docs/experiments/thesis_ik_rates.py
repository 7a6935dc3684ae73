"""Success rates of the thesis' IK solvers on kuka_barrett forward-kinematics targets, beside
Table 4.2 (a measurement script, not a test: ``python docs/experiments/thesis_ik_rates.py --help``).

Protocols:

* ``table42`` (default), Section 4.7's steps 1-4:
  :func:`armhand.ik.thesis.thesis_protocol_targets`: ``--hands`` grasp hand configurations
  (seeded; see :func:`armhand.ik.thesis.thesis_hand_configurations` for how they stand in for
  Fig. 4.8's), each with ``--arms`` arm configurations uniform within the arm's limits;
* ``random``: every joint, hand included, uniform within its limits (the earlier protocol; the
  palm estimate (4.13)-(4.14) is then far off and IK-TFCC fails on most targets).

Every solve starts at ``q_home`` (the stand-in for Fig. 4.4(a)'s fixed start, which the thesis
shows only as a picture), 5 mm / 0.0524 rad, the method's own caps (10,000 iterations, 30 s)
unless ``--max-iterations`` / ``--time-budget`` say otherwise. ``--start-hand`` replaces the
start's 7 hand joints (the start's hand posture decides on which thumb branch Thumb-Reaching
lands; see the report in the commit log). Rates come with 95 % Wilson intervals.
"""

from __future__ import annotations

import argparse
import ast
import math
import time

import numpy as np

import armhand.ik.dls  # noqa: F401  (registers the methods)
import armhand.ik.edlm  # noqa: F401
import armhand.ik.hik_armhand  # noqa: F401
import armhand.ik.tfcc  # noqa: F401
import robots
from armhand.ik import GraspTarget
from armhand.ik.solve import solve_ik
from armhand.ik.thesis import thesis_protocol_targets

#: Table 4.2's range over the 12 objects (success rate, %)
THESIS = {"tfcc": "94.5-97.1", "hik": "70.8-81.1", "dls": "9.6-13.7", "edlm": "11.4-50.7"}


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The 95 % Wilson score interval of ``k`` successes in ``n``."""
    p = k / n
    c = (p + z * z / (2 * n)) / (1 + z * z / n)
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, c - h), min(1.0, c + h)


def targets(robot, protocol: str, hands: int, arms: int, seed: int) -> list[GraspTarget]:
    if protocol == "table42":
        return thesis_protocol_targets(robot, hands, arms, seed)
    rng = np.random.default_rng(seed)
    return [
        GraspTarget.from_configuration(robot, robot.random_configuration(rng))
        for _ in range(hands * arms)
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--methods", default="tfcc,hik,dls,edlm")
    ap.add_argument("--protocol", choices=("table42", "random"), default="table42")
    ap.add_argument("--hands", type=int, default=12)
    ap.add_argument("--arms", type=int, default=3, help="arm configurations per hand")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-iterations", type=int, default=None)
    ap.add_argument("--time-budget", type=float, default=None)
    ap.add_argument("--options", default="{}", help="a Python dict literal of method options")
    ap.add_argument("--start-hand", default="", help="7 comma-separated hand joints of the start")
    a = ap.parse_args()
    robot = robots.load("kuka_barrett")
    q0 = robot.q_home.copy()
    if a.start_hand:
        q0[7:] = [float(x) for x in a.start_hand.split(",")]
    ts = targets(robot, a.protocol, a.hands, a.arms, a.seed)
    n = len(ts)
    for m in a.methods.split(","):
        t0 = time.perf_counter()
        rs = [
            solve_ik(robot, t, method=m, q0=q0, max_iterations=a.max_iterations,
                     time_budget_s=a.time_budget, options=ast.literal_eval(a.options) or None)
            for t in ts
        ]  # fmt: skip
        ok = [r for r in rs if r.success]
        lo, hi = wilson(len(ok), n)
        statuses = {s: sum(r.status == s for r in rs) for s in sorted({r.status for r in rs})}
        inside = sum(r.within_limits for r in ok)
        mean_t = np.mean([r.time_s for r in ok]) if ok else float("nan")
        mean_it = np.mean([r.iterations for r in ok]) if ok else float("nan")
        print(
            f"{m:5s} {a.protocol} n={n} seed={a.seed}: success {len(ok)}/{n} = {len(ok) / n:.0%} "
            f"[95% CI {lo:.0%}-{hi:.0%}] (thesis {THESIS.get(m, '-')} %); successes: mean time "
            f"{mean_t:.3f} s, mean iterations {mean_it:.0f}, within limits {inside}/{len(ok)}; "
            f"statuses {statuses}; wall {time.perf_counter() - t0:.0f} s",
            flush=True,
        )


if __name__ == "__main__":
    main()
