"""The thesis' planner (Alg. 5.1-5.5) or its brute force (Alg. 5.6) on built-in objects at table
placements, one line per run with the per-phase times, the rejection tallies, the fingertip
errors and what coal says about the final configuration (a measurement script, not a test:
``python docs/experiments/thesis_planning_runs.py --help``).

``thesis-success`` is the thesis' own acceptance (``Q_scaled >= t_Q``, Table 5.3's count);
``within-5mm/5deg`` whether every fingertip is within Phase 4's tolerance (what
:class:`planning.result.PlanResult`'s default ``success`` also requires).
"""

from __future__ import annotations

import argparse

import numpy as np

import robots
from armhand.core.objects import resolve_object
from planning.brute_force import plan_brute_force
from planning.thesis import ThesisSettings, plan_thesis


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", choices=("thesis", "brute"), default="thesis")
    ap.add_argument("--objects", default="box,sphere", help="comma-separated object names")
    ap.add_argument("--positions", default="0.6,0;0.5,0.2;0.7,-0.2", help="x,y;x,y;...")
    ap.add_argument("--time-budget", type=float, default=60.0, help="cap per run (s)")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    robot = robots.load("kuka_barrett")
    settings = ThesisSettings(require_tolerance=False)
    plan = plan_thesis if a.method == "thesis" else plan_brute_force
    for name in a.objects.split(","):
        for xy in a.positions.split(";"):
            x, y = (float(v) for v in xy.split(","))
            obj = resolve_object(name).placed(x, y)
            res = plan(robot, obj, seed=a.seed, time_budget_s=a.time_budget, settings=settings)
            pe = ne = None
            precise = False
            if res.position_errors_m is not None and res.normal_errors_rad is not None:
                pe = np.round(1e3 * res.position_errors_m, 1).tolist()
                ne = np.round(np.degrees(res.normal_errors_rad), 1).tolist()
                precise = max(pe) <= 5.0 and max(ne) <= 5.0
            coal_mm = {k: round(1e3 * v, 1) for k, v in res.min_distances.items()}
            qu = None if res.q_unscaled is None else round(res.q_unscaled, 4)
            qs = None if res.q_scaled is None else round(res.q_scaled, 4)
            print(f"{name} ({x}, {y}) {a.method}: thesis-success={res.success} "
                  f"within-5mm/5deg={precise} status={res.status} Q={qu} Q_scaled={qs} "
                  f"errors_mm={pe} errors_deg={ne} coal_mm={coal_mm} "
                  f"collision_free={res.collision_free} time={res.time_s:.2f}s")  # fmt: skip
            print("   phases_s", {k: round(v, 3) for k, v in res.phases.items()})
            print("   rejections", res.rejections, "candidates", res.candidates)


if __name__ == "__main__":
    main()
