"""The Panda-Allegro's pad axes side by side on ``armhand bench anywhere``'s problems: each
problem planned with every variant, interleaved (in the given order on even problems,
reversed on odd ones, so a shared CPU slows all alike), every grasp judged on the true mesh as
the benchmark judges it (:func:`planning.bench_anywhere.plan_problem`: held as planned or after
closing). A measurement script, not a test: ``python docs/experiments/pad_axis_runs.py --help``.

Variants (``--variants``, comma-separated):

* ``palmar``: the pad axes on the palmar side (``robots.panda_allegro.spec(pad_tilt=0,
  pad_cone=None)``), the planner's default cones (30 deg, the relaxed pass 45 deg): the
  Panda-Allegro before its pads were tilted;
* ``TILT:CONE`` (degrees): the axes tilted ``TILT`` toward the fingertip and ``CONE`` in every
  pass (:meth:`planning.planner.PlannerSettings.for_robot`); ``50:27`` is the default.

docs/benchmark_notes.md, "The Panda-Allegro's pad axes", quotes ``--variants palmar,50:27``
(seed 0, 3 placements per object, 2-core AMD EPYC).
"""

from __future__ import annotations

import argparse
import functools
from typing import Any

import numpy as np
from anywhere_problems import add_problem_options, track_problems

import planning.planner as planner
from planning.bench_anywhere import plan_problem
from planning.planner import PlannerSettings
from robots import panda_allegro
from robots.composed import compose


def _variant(name: str) -> tuple[Any, Any]:
    """The robot and the planner (``plan_ours`` with the variant's settings) of a variant."""
    if name == "palmar":
        robot = compose(panda_allegro.spec(pad_tilt=0.0, pad_cone=None))
    else:
        tilt, cone = (np.radians(float(v)) for v in name.split(":"))
        robot = compose(panda_allegro.spec(pad_tilt=tilt, pad_cone=cone))
    return robot, functools.partial(_ORIGINAL, settings=PlannerSettings.for_robot(robot))


_ORIGINAL = planner.plan_ours


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variants", default="palmar,50:27")
    add_problem_options(ap)
    a = ap.parse_args()
    ps = track_problems(a, "panda")
    names = a.variants.split(",")
    variants = {v: _variant(v) for v in names}
    held: dict[str, list[bool]] = {v: [] for v in names}
    times: dict[str, list[float]] = {v: [] for v in names}
    for i, p in enumerate(ps):
        row = []
        for v in names if i % 2 == 0 else names[::-1]:
            robot, plan = variants[v]
            planner.plan_ours = plan  # plan_problem's planner, with the variant's settings
            try:
                r = plan_problem(p, robot, a.shared)
            finally:
                planner.plan_ours = _ORIGINAL
            held[v].append(bool(r["held"]))
            times[v].append(float(r["grasp_time_s"]))
            row.append(f"{v}: {'held' if r['held'] else '-'} {r['grasp_time_s']:.1f} s")
        print(f"{p.object} {p.k}: " + "; ".join(sorted(row)), flush=True)
    for v in names:
        print(f"{v}: held {sum(held[v])} of {len(held[v])}, median to the grasp "
              f"{np.median(times[v]):.2f} s")  # fmt: skip


if __name__ == "__main__":
    main()
