"""The IK step of ``armhand demo``: the packaged ``kuka_barrett_targets`` with the table."""

from __future__ import annotations

from typing import Any

__all__ = ["demo_step"]


def demo_step() -> dict[str, Any]:
    """Solve each packaged KUKA-Barrett target with the default ``qp`` method, the table at
    ``z = 0`` as a distance constraint; a first run compiles the IK's kernels (outside each
    solve's time budget), so later commands only load them.

    Returns ``{"method", "targets", "solved", "results": [{"success", "status",
    "max_position_error_m", "max_normal_error_rad", "iterations", "time_s"}, ...]}`` (one shape
    for every target).
    """
    import robots
    from armhand.core.examples import example_path
    from armhand.ik.files import environment, load_targets
    from armhand.ik.solve import solve_ik

    robot = robots.load("kuka_barrett")
    env = environment(table_height=0.0)
    rows = []
    for target in load_targets(example_path("kuka_barrett_targets")):
        r = solve_ik(robot, target, environment=env)
        rows.append(
            {
                "success": r.success,
                "status": r.status,
                "max_position_error_m": float(f"{max(r.position_errors_m):.3g}"),
                "max_normal_error_rad": float(f"{max(r.normal_errors_rad):.3g}"),
                "iterations": int(r.iterations),
                "time_s": round(float(r.time_s), 4),
            }
        )
    return {
        "method": "qp",
        "targets": len(rows),
        "solved": sum(r["success"] for r in rows),
        "results": rows,
    }
