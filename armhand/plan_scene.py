"""The meshcat scene of a plan (:func:`plan_scene`): what ``armhand plan --html``, the demo and
notebook 04 draw."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from armhand.core.objects import ObjectModel
    from armhand.viewer import Scene
    from planning.result import PlanResult

__all__ = ["plan_scene", "MAX_FRAMES"]

#: The approach animation keeps at most this many states (evenly spaced, first and last kept).
MAX_FRAMES = 300


def plan_scene(
    robot: Any,
    result: PlanResult,
    obj: ObjectModel,
    q_start: np.ndarray | None = None,
    mu: float | None = None,
    table_height: float = 0.0,
    robot_opacity: float = 1.0,
) -> Scene:
    """A :class:`armhand.viewer.Scene` of a plan: the object (base frame), the table (a ground
    plane at ``table_height``), the grasp's contacts marked with friction cones of ``mu``
    (default: the planner's, Table 5.1), and the robot at ``result.q`` (at ``q_start``, default
    home, when no grasp was found), drawn at ``robot_opacity`` (below 1: the contacts show
    through the hand). With an approach path the robot replays it once at 30 fps, from the
    start through the pre-grasp into the grasp (at most :data:`MAX_FRAMES` states), and the
    palm's path is drawn. The page opens on the grasp
    (:meth:`armhand.viewer.Scene.set_grasp_camera`), or on everything when there is none."""
    from armhand.core.validation import as_opacity
    from armhand.viewer import Scene, subsample_frames
    from planning.qualification import MU

    robot_opacity = as_opacity("robot_opacity", robot_opacity)
    scene = Scene()
    start = robot.q_home if q_start is None else np.asarray(q_start, dtype=float)
    path = None
    appr = result.approach
    if appr is not None and getattr(appr, "success", False) and len(appr.path):
        path = subsample_frames(np.asarray(appr.path, dtype=float), MAX_FRAMES)
    q_shown = start if result.q is None else np.asarray(result.q, dtype=float)
    scene.add_robot("robot", robot.model, robot.visual_model,
                    q_shown if path is None else path[0], opacity=robot_opacity)  # fmt: skip
    if obj.faces is not None:
        scene.add_mesh("object", obj.points, obj.faces, color=0x3070D0)
    else:
        scene.add_points("object", obj.points, color=(0.2, 0.45, 0.85))
    if result.grasp is not None:
        scene.add_contacts(
            "grasp", result.grasp.points, result.grasp.normals, mu=MU if mu is None else mu
        )
    scene.add_ground(z=float(table_height))
    if path is not None:
        scene.add_path("approach_path", [robot.palm_pose(q)[:3, 3] for q in path])
        scene.animate_robot("robot", list(path), fps=30, loop=False)
    if result.grasp is not None and result.q is not None:
        palm = robot.palm_pose(np.asarray(result.q, dtype=float))[:3, 3]
        scene.set_grasp_camera(result.grasp.points, palm, obj.points)
    else:
        scene.set_camera()
    return scene
