"""``armhand demo``: the toolkit end to end on built-in examples (:mod:`armhand.demo`)."""

from __future__ import annotations

import argparse

from armhand.core.output import dumps

__all__ = ["register"]


def _cmd_demo(args: argparse.Namespace) -> int:
    from armhand import demo  # the module, so that a caller may replace its run_demo

    out = demo.run_demo(args.html)
    print(dumps(out) if args.json else "\n".join(demo.summary_lines(out)))
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``armhand demo``."""
    p = sub.add_parser(
        "demo",
        synopsis="[--html PATH] [--json]",
        example="armhand demo --json",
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
        metavar="PATH",
        help="scene page to write, '' for none (default: armhand_demo.html)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_cmd_demo)
