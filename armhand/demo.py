"""``armhand demo``: the toolkit end to end on built-in examples (no data files needed).

1. ``robots``: both arm-hand systems; FK, Jacobians against finite differences, self-collision.
2. ``calib``: point-set registration and AX=XB on the packaged synthetic examples.
3. ``quality``: exact Q (certified bracket), Qhull-m (m by the cost estimate) and the thesis'
   method on packaged grasps.
4. ``ik``: the packaged KUKA-Barrett targets solved by the default ``qp`` method, the table as
   a constraint.
5. ``plan``: a fingertip grasp of the built-in can on the table, planned with its approach
   (:mod:`planning.demo`).
6. A meshcat scene of the plan (the robot replaying its approach into the grasp, the table, the
   can, the contacts with friction cones), written as a self-contained HTML page.

Each step is a package's ``demo_step() -> dict`` (listed in :data:`DEMO_STEPS`). The result has
one shape whatever the options: ``{"robots": {...}, "calib": {...}, "quality": {...},
"ik": {...}, "plan": {...}, "scene_html": path or None}``, each step's summary with its ``time_s``.
"""

from __future__ import annotations

import argparse
import importlib
import time
from pathlib import Path
from typing import Any

from armhand.core.output import dumps

__all__ = ["register", "run_demo", "DEMO_STEPS"]

#: Modules providing ``demo_step() -> dict`` (a summary printed by the demo), in order.
DEMO_STEPS: tuple[str, ...] = (
    "robots.demo",
    "calib.demo",
    "quality.demo",
    "armhand.ik.demo",
    "planning.demo",
)


def run_demo(html: str | None) -> dict[str, Any]:
    """Run every demo step; their summaries keyed by package, and ``scene_html`` (the page
    written, or ``None`` when ``html`` is empty)."""
    out: dict[str, Any] = {}
    for mod in DEMO_STEPS:
        t0 = time.perf_counter()
        summary = importlib.import_module(mod).demo_step()
        summary["time_s"] = round(time.perf_counter() - t0, 3)
        key = "plan" if mod == "planning.demo" else mod.split(".")[-2]
        out[key] = summary  # the package: robots, calib, quality, ik; plan
    plan = out.get("plan", {}).pop("_plan", None)
    obj = out.get("plan", {}).pop("_object", None)
    out["scene_html"] = None
    if html:
        from robots import load

        kb = load("kuka_barrett")
        if plan is not None and obj is not None:
            from armhand.plan_command import plan_scene

            plan_scene(kb, plan, obj).to_html(html)
        else:
            from armhand.viewer import build_scene

            build_scene(kb, kb.q_home, mu=0.5).to_html(html)  # friction cones, Table 5.1's mu
        out["scene_html"] = str(Path(html).resolve())
    return out


def _cmd_demo(args: argparse.Namespace) -> int:
    out = run_demo(args.html)
    if args.json:
        print(dumps(out))
    else:
        for key, summary in out.items():
            print(f"== {key}")
            if isinstance(summary, dict):
                for k, v in summary.items():
                    print(f"   {k}: {v}")
            else:
                print(f"   {summary if summary is not None else '(not written)'}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``armhand demo``."""
    p = sub.add_parser(
        "demo",
        help="run the toolkit end to end on built-in examples",
        description="Run the toolkit end to end on built-in examples (no data files needed): "
        "both arm-hand systems (FK, Jacobians against finite differences, self-collision at "
        "home), hand-eye calibration on the packaged synthetic data (closed form, HI-SO(3)R3, "
        "AX=XB), grasp quality of the packaged box_grasp (exact Q, Qhull-m, the thesis' "
        "method), arm-hand IK of the packaged kuka_barrett_targets above the table (qp), a "
        "fingertip grasp of the built-in can on the table planned with its approach motion, "
        "and a meshcat scene of that plan written as a self-contained HTML page.",
        epilog='--json prints {"robots": {"kuka_barrett": {...}, "panda_allegro": {...}, '
        '"time_s"}, "calib": {..., "time_s"}, "quality": {..., "time_s"}, "ik": {..., '
        '"time_s"}, "plan": {"success", "status", "reason", "q_unscaled", "collision_free", '
        '"min_distance_m", "approach", "planning_time_s", ..., "time_s"}, "scene_html"}; '
        "scene_html is the page's absolute path, or null with --html ''.",
    )
    p.add_argument(
        "--html",
        default="armhand_demo.html",
        help="scene page to write, '' for none (default: armhand_demo.html)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_cmd_demo)
