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

import importlib
import time
from pathlib import Path
from typing import Any

__all__ = ["run_demo", "summary_lines", "DEMO_STEPS"]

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
    written, or ``None`` when ``html`` is empty). The compiled kernels load (on a first run:
    compile, announced on stderr) before the first step (:func:`planning.kernels.
    prepare_kernels`)."""
    from planning.kernels import prepare_kernels

    prepare_kernels()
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
            from armhand.plan_scene import plan_scene

            plan_scene(kb, plan, obj).to_html(html)
        else:
            from armhand.viewer import build_scene

            build_scene(kb, kb.q_home, mu=0.5).to_html(html)  # friction cones, Table 5.1's mu
        out["scene_html"] = str(Path(html).resolve())
    return out


def _mm(x: float) -> str:
    return f"{1e3 * x:.1f} mm"


def _systems(r: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in r.items() if k != "time_s"}


def _robots_lines(r: dict[str, Any]) -> list[str]:
    names = {"kuka_barrett": "KUKA LWR 4+ with Barrett hand", "panda_allegro":
             "Franka Panda with Allegro hand"}  # fmt: skip
    systems = _systems(r)
    worst = max(v["jacobian_vs_finite_difference"] for v in systems.values())
    hits = sum(v["home_self_collisions"] for v in systems.values())
    return ["; ".join(f"{names.get(k, k)} ({v['dof']} DoF)" for k, v in systems.items()),
            f"fingertip Jacobians match finite differences to {worst:.1e}; "
            f"{hits} self-collisions at home"]  # fmt: skip


def _calib_lines(c: dict[str, Any]) -> list[str]:
    deg, mm = c["axxb_park_error_deg_mm"]
    return [
        f"point-set matching: closed form {c['points_kabsch_rms_mm']:.2f} mm RMS, HI-SO(3)R3 "
        f"from a random start {c['points_hi_rms_mm']:.2f} mm",
        f"AX=XB (Park) on noisy poses: X within {deg:.2f} deg and {mm:.1f} mm of the truth",
    ]


def _quality_lines(q: dict[str, Any]) -> list[str]:
    out = ["Ferrari-Canny Q of the packaged box_grasp, three ways", f"(units: {q['units']})"]
    for key, row in q.items():
        if not key.startswith("grasp_"):
            continue
        head = f"{key}, {row['contacts']} contacts:"
        if not row["force_closure"]:
            out.append(f"{head} no force closure, Q = 0 ({row['exact_status']})")
            continue
        lo, up = row["exact_lower_upper"]
        inner, outer = row["qhull_inner_outer"]
        out.append(f"{head} exact Q in [{lo:.6g}, {up:.6g}]; Qhull-{row['qhull_edges']} "
                   f"[{inner:.4g}, {outer:.4g}]")  # fmt: skip
        out.append(f"    the thesis' method {row['thesis_cbf_upper_bound']:.4g} (an upper bound)")
    return out


def _ik_lines(k: dict[str, Any]) -> list[str]:
    rows = k["results"]
    worst = max((r["max_position_error_m"] for r in rows), default=0.0)
    slowest = max((r["time_s"] for r in rows), default=0.0)
    return [f"{k['solved']} of {k['targets']} packaged fingertip targets solved ({k['method']}, "
            f"the table a constraint)",
            f"fingertips within {_mm(worst)} of their targets, each solve at most "
            f"{1e3 * slowest:.0f} ms"]  # fmt: skip


def _plan_lines(p: dict[str, Any]) -> list[str]:
    where = f"the built-in {p['object']} at ({p['position'][0]:.2f}, {p['position'][1]:.2f}) m"
    if not p["success"]:
        return [f"no grasp of {where}: {p['status']} ({p['reason']})"]
    appr = p["approach"]
    free = "collision free" if p["collision_free"] else "IN COLLISION"
    out = [f"a fingertip grasp of {where} ({p['robot']}) in {p['planning_time_s']:.1f} s",
           f"Q {p['q_unscaled']:.4g}, {free} (closest {_mm(p['min_distance_m'])})"]  # fmt: skip
    if appr is not None:
        out[-1] += (f", approach motion of {appr['states']} states" if appr["success"]
                    else ", no approach motion found")  # fmt: skip
    return out


#: the demo's steps in the report: key, title, the lines of its summary
_REPORT = (
    ("robots", "robots", _robots_lines),
    ("calib", "hand-eye calibration", _calib_lines),
    ("quality", "grasp quality", _quality_lines),
    ("ik", "arm-hand IK", _ik_lines),
    ("plan", "grasp planning", _plan_lines),
)


def summary_lines(out: dict[str, Any]) -> list[str]:
    """The demo's result (:func:`run_demo`) as a short readable report: what each step
    computed, its key numbers and time, and where the scene was written."""
    lines = ["armhand demo: the toolkit end to end on built-in examples (no data files)"]
    for key, title, lines_of in _REPORT:
        if key in out:
            lines.append(f"{title} ({out[key]['time_s']:.1f} s)")
            lines += [f"  {line}" for line in lines_of(out[key])]
    page = out.get("scene_html")
    lines.append(f"scene: {page}" if page else "scene: not written (--html '')")
    if page:
        lines.append("  open it in a browser: the robot replays its approach into the grasp")
    lines.append("next: `armhand examples` lists what to try; add --json for these numbers")
    return lines
