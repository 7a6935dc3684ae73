"""The planning step of ``armhand demo``: a fingertip grasp of the built-in ``can`` on the table,
planned by our planner with its approach motion (issue 12, item 7)."""

from __future__ import annotations

from typing import Any

__all__ = ["demo_step", "DEMO_OBJECT", "DEMO_POSITION"]

#: The demo's object and where it stands on the table (m, base frame).
DEMO_OBJECT = "can"
DEMO_POSITION = (0.6, 0.0)


def demo_step() -> dict[str, Any]:
    """Plan a grasp of :data:`DEMO_OBJECT` at :data:`DEMO_POSITION` with KUKA-Barrett.

    Returns ``{"robot", "object", "position", "success", "status", "reason", "q_unscaled",
    "collision_free", "min_distance_m", "approach", "planning_time_s"}``, and keeps the plan in
    ``"_plan"`` and the placed object in ``"_object"`` (for the demo's scene; not printed).
    """
    import robots
    from armhand.core.objects.catalogue import builtin_object
    from planning.planner import plan_grasp

    robot = robots.load("kuka_barrett")
    obj = builtin_object(DEMO_OBJECT).placed(*DEMO_POSITION)
    plan = plan_grasp(robot, obj, method="ours", seed=0, time_budget_s=30.0)
    appr = plan.approach
    return {
        "robot": robot.name,
        "object": DEMO_OBJECT,
        "position": list(DEMO_POSITION),
        "success": bool(plan.success),
        "status": plan.status,
        "reason": plan.reason,
        "q_unscaled": None if plan.q_unscaled is None else float(f"{plan.q_unscaled:.4g}"),
        "collision_free": bool(plan.collision_free),
        "min_distance_m": float(f"{plan.min_distance_m:.3g}"),
        "approach": None
        if appr is None
        else {"success": bool(appr.success), "states": int(len(appr.path))},
        "planning_time_s": round(float(plan.time_s), 3),
        "_plan": plan,
        "_object": obj,
    }
