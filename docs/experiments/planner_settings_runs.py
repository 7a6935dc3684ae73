"""Our planner with changed :class:`planning.planner.PlannerSettings` on benchmark problems: the
successes and the median time over the objects at the five placements of ``armhand bench plan``
(:data:`planning.bench.POSITIONS`), without the approach (a measurement script, not a test:
``python docs/experiments/planner_settings_runs.py --help``).

``PlannerSettings.restarts`` was measured with it: run the two sets of objects with
``--settings '{}'`` and ``--settings '{"restarts": 4}'`` (and ``1``). So were the thin
objects' settings, each object alone (``--objects ycb:banana``, then ``ycb:large_marker``;
2-core AMD EPYC): the defaults 5/5 and 4/5; ``{"vf_slack": 0.0}`` 0/5 and 4/5;
``{"thumb_reach_tol": 0.01}`` 0/5 (each 20 s spent) and 4/5; ``{"relaxed_pad_cone": null}``
0/5 and 0/5.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace

import numpy as np

import robots
from armhand.core.objects import resolve_object
from planning.bench import POSITIONS
from planning.planner import PlannerSettings, plan_ours


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--settings", default="{}", help="JSON of PlannerSettings fields to change")
    ap.add_argument(
        "--objects",
        default="apple,speaker,bottle,cup,ycb:mug,ycb:bowl",
        help="comma-separated object names (the second set measured: ycb:power_drill,"
        "ycb:blue_cup,ycb:master_chef_can,ycb:mustard_bottle,ycb:bleach_cleanser,"
        "ycb:shampoo_bottle)",
    )
    ap.add_argument("--time-budget", type=float, default=20.0, help="per problem (s)")
    a = ap.parse_args()
    changes = json.loads(a.settings)
    settings = replace(PlannerSettings(), **changes)
    robot = robots.load("kuka_barrett")
    ok, times = [], []
    for name in a.objects.split(","):
        for x, y in POSITIONS:
            obj = resolve_object(name).placed(x, y, 0.0)
            t = time.perf_counter()
            res = plan_ours(robot, obj, seed=0, time_budget_s=a.time_budget, approach=False,
                            settings=settings)  # fmt: skip
            times.append(time.perf_counter() - t)
            ok.append(res.success)
    solved = [t for t, s in zip(times, ok) if s]
    print(
        f"{changes}: success {sum(ok)} / {len(ok)}, median {np.median(times):.2f} s, "
        f"solved median {np.median(solved) if solved else float('nan'):.2f} s"
    )


if __name__ == "__main__":
    main()
