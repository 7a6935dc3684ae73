"""Success rates of the thesis' IK solvers on kuka_barrett forward-kinematics targets, beside
Table 4.2 (a measurement script, not a test: ``python tests/thesis_ik_rates.py --help``).

Protocols: ``random`` draws every joint uniformly within its limits; ``table42`` is Table 4.2's
shape: ``--hands`` hand configurations drawn within the limits, each with ``n / hands`` random
arm configurations (the thesis: 12 grasp hand configurations x 10,000 arms). Targets are the
forward kinematics; every solve starts at q_home (the thesis' fixed start), 5 mm / 3 degrees.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import armhand.ik.dls  # noqa: F401  (registers the methods)
import armhand.ik.edlm  # noqa: F401
import armhand.ik.hik_armhand  # noqa: F401
import armhand.ik.tfcc  # noqa: F401
import robots
from armhand.ik import GraspTarget
from armhand.ik.solve import solve_ik


def targets(robot, n: int, protocol: str, hands: int, seed: int) -> list[GraspTarget]:
    rng = np.random.default_rng(seed)
    out = []
    hand_qs = [robot.random_configuration(rng)[7:] for _ in range(hands)]
    for k in range(n):
        q = robot.random_configuration(rng)
        if protocol == "table42":
            q[7:] = hand_qs[k % hands]
        out.append(GraspTarget.from_configuration(robot, q))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--methods", default="tfcc,hik,dls,edlm")
    ap.add_argument("--n", type=int, default=30)
    ap.add_argument("--protocol", choices=("random", "table42"), default="table42")
    ap.add_argument("--hands", type=int, default=3)
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--max-iterations", type=int, default=10_000)
    ap.add_argument("--time-budget", type=float, default=2.0)
    ap.add_argument("--options", default="{}", help="a Python dict of method options")
    a = ap.parse_args()
    robot = robots.load("kuka_barrett")
    ts = targets(robot, a.n, a.protocol, a.hands, a.seed)
    for m in a.methods.split(","):
        t0 = time.perf_counter()
        rs = [
            solve_ik(robot, t, method=m, max_iterations=a.max_iterations,
                     time_budget_s=a.time_budget, options=eval(a.options) or None)
            for t in ts
        ]  # fmt: skip
        ok = [r for r in rs if r.success]
        statuses = {s: sum(r.status == s for r in rs) for s in sorted({r.status for r in rs})}
        inside = sum(r.within_limits for r in ok)
        print(
            f"{m:5s} {a.protocol} n={a.n}: success {len(ok)}/{a.n} = {len(ok) / a.n:.0%}; "
            f"successes: mean time {np.mean([r.time_s for r in ok]) if ok else float('nan'):.3f} s,"
            f" mean iterations {np.mean([r.iterations for r in ok]) if ok else float('nan'):.0f},"
            f" within limits {inside}/{len(ok)}; statuses {statuses}; "
            f"wall {time.perf_counter() - t0:.0f} s",
            flush=True,
        )


if __name__ == "__main__":
    main()
