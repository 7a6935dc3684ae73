"""The IK's distance rows side by side on ``armhand bench anywhere``'s problems: each problem
planned with two variants, interleaved (A then B on even placements, B then A on odd ones, so a
shared CPU slows both alike), every grasp judged on the true mesh as the benchmark judges it
(:func:`planning.bench_anywhere.plan_problem`: held as planned or after closing). A measurement
script, not a test: ``python docs/experiments/contact_rows_runs.py --help``.

Variants (``--compare``):

* ``margin``: the fingertip links' contact rows with their margin
  (:data:`armhand.ik.limits.CONTACT_MARGIN`, the default) against none (the rows binding at
  ``contact_d_min`` itself, as before the margin);
* ``fingers``: the robot's self rows as it keeps them (``ArmHand.ik_self_rows``) against
  ``"fingers"`` (:func:`armhand.ik.limits.finger_pairs`).

docs/benchmark_notes.md, "The IK's contact rows and the fingers' rows", quotes
``--track panda --compare margin`` and ``--track panda --compare fingers`` (seed 0, 3 placements
per object, 2-core AMD EPYC).
"""

from __future__ import annotations

import argparse
import copy
from typing import Any

import numpy as np
from anywhere_problems import add_problem_options, track_problems

import robots
from armhand.ik.limits import DistanceLimits
from planning.bench_anywhere import plan_problem

_WITH_MARGIN = DistanceLimits.row_margin


def _no_contact_margin(self: DistanceLimits, d: Any) -> float:
    return 0.0 if d.contact_link else self.margin


def _variant(robot: Any, compare: str, arm: str) -> Any:
    """The robot (and the row margin) of one arm of the comparison."""
    DistanceLimits.row_margin = _WITH_MARGIN  # type: ignore[method-assign]
    if compare == "margin" and arm == "B":
        DistanceLimits.row_margin = _no_contact_margin  # type: ignore[method-assign,assignment]
    if compare == "fingers" and arm == "B":
        other = copy.copy(robot)  # the same models, another default for the self rows
        object.__setattr__(other, "ik_self_rows", "fingers")
        return other
    return robot


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--track", default="panda", choices=("mesh", "panda"))
    ap.add_argument("--compare", default="margin", choices=("margin", "fingers"))
    add_problem_options(ap)
    a = ap.parse_args()
    ps = track_problems(a, a.track)
    robot = robots.load("panda_allegro" if a.track == "panda" else "kuka_barrett")
    label = {"A": "default", "B": "no contact margin" if a.compare == "margin" else "fingers"}
    held: dict[str, list[bool]] = {"A": [], "B": []}
    times: dict[str, list[float]] = {"A": [], "B": []}
    for p in ps:
        row = []
        for arm in ("A", "B") if p.k % 2 == 0 else ("B", "A"):
            r = plan_problem(p, _variant(robot, a.compare, arm), a.shared)
            held[arm].append(bool(r["held"]))
            times[arm].append(float(r["grasp_time_s"]))
            row.append(f"{label[arm]}: {'held' if r['held'] else '-'} {r['grasp_time_s']:.1f} s")
        print(f"{p.object} {p.k}: " + "; ".join(sorted(row)), flush=True)
    DistanceLimits.row_margin = _WITH_MARGIN  # type: ignore[method-assign]
    for arm in ("A", "B"):
        print(f"{label[arm]}: held {sum(held[arm])} of {len(held[arm])}, median to the grasp "
              f"{np.median(times[arm]):.2f} s")  # fmt: skip


if __name__ == "__main__":
    main()
