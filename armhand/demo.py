"""``armhand demo``: the toolkit end to end on built-in examples (no data files needed).

1. ``robots``: both arm-hand systems; FK, Jacobians against finite differences, self-collision.
2. ``calib``: point-set registration and AX=XB on the packaged synthetic examples.
3. ``quality``: exact Q (certified bracket), Qhull-8 and the thesis' method on packaged grasps.
4. A meshcat scene of the KUKA-Barrett at home, written as a self-contained HTML page.

Each step is a package's ``demo_step() -> dict`` (listed in :data:`DEMO_STEPS`).
"""

from __future__ import annotations

import argparse
import importlib
import json
import time
from pathlib import Path
from typing import Any

__all__ = ["register", "run_demo", "DEMO_STEPS"]

#: Modules providing ``demo_step() -> dict`` (a summary printed by the demo), in order.
DEMO_STEPS: tuple[str, ...] = ("robots.demo", "calib.demo", "quality.demo")


def run_demo(html: str | None) -> dict[str, Any]:
    """Run every demo step; returns their summaries keyed by module."""
    out: dict[str, Any] = {}
    for mod in DEMO_STEPS:
        t0 = time.perf_counter()
        summary = importlib.import_module(mod).demo_step()
        summary["time_s"] = round(time.perf_counter() - t0, 3)
        out[mod.split(".")[0]] = summary
    if html:
        from robots import load
        from robots.cli import build_scene

        kb = load("kuka_barrett")
        build_scene(kb, kb.q_home).to_html(html)
        out["scene_html"] = str(Path(html).resolve())
    return out


def _cmd_demo(args: argparse.Namespace) -> int:
    out = run_demo(args.html)
    if args.json:
        print(json.dumps(out))
    else:
        for key, summary in out.items():
            print(f"== {key}")
            if isinstance(summary, dict):
                for k, v in summary.items():
                    print(f"   {k}: {v}")
            else:
                print(f"   {summary}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``armhand demo``."""
    p = sub.add_parser("demo", help="run the toolkit end to end on built-in examples")
    p.add_argument("--html", default="armhand_demo.html", help="scene page to write ('' = none)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_cmd_demo)
