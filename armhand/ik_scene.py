"""The IK drawn in meshcat: :func:`ik_scene` replays each solve's phases (``armhand ik --html``,
the notebooks).

Streaming a solve live (``Scene(live=True)`` updated while the solver iterates) is not offered:
the solvers record their trace and the page replays it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from armhand.ik.result import IKResult
    from armhand.ik.targets import GraspTarget
    from armhand.viewer import Scene
    from robots.environment import Environment

__all__ = ["ik_scene"]

_FRAMES_PER_PHASE = 40
_HOLD_FRAMES = 10


def ik_scene(
    robot: Any,
    results: Sequence[IKResult],
    targets: Sequence[GraspTarget],
    environment: Environment | None = None,
    object_model: Any = None,
    object_pose: np.ndarray | None = None,
    mu: float | None = None,
    fps: float = 10.0,
) -> Scene:
    """A :class:`armhand.viewer.Scene` that replays each solve in turn.

    Per target: its contacts (points and push directions, friction cones with ``mu``), then the
    phases of the solve's last attempt (``results[i].trace``: Thumb-First, then the closed
    chain; at most 40 frames each), then the final ``q`` held for a second. Only the current
    target's contacts are shown. The object (at ``object_pose``) and the table (a ground plane
    at its height) are drawn when given. The page opens on the first target's contacts and the
    palm there (:meth:`armhand.viewer.Scene.set_grasp_camera`; an IK target need not lie on the
    object, which may be an obstacle).
    """
    from armhand.viewer import Scene, subsample_frames

    if len(results) != len(targets):
        raise ValueError("results and targets differ in length")
    scene = Scene()
    q_first = results[0].trace[0].configurations[0] if results[0].trace else robot.q_home
    scene.add_robot("robot", robot.model, robot.visual_model, q_first)
    frames: list[np.ndarray] = []
    owner: list[int] = []
    for i, (res, tgt) in enumerate(zip(results, targets)):
        scene.add_contacts(f"targets/t{i}", tgt.points, tgt.normals, mu=mu, length=0.04)
        last = max((p.attempt for p in res.trace), default=0)
        for phase in (p for p in res.trace if p.attempt == last):
            rows = subsample_frames(
                np.asarray(phase.configurations, dtype=float), _FRAMES_PER_PHASE
            )
            frames += list(rows)
            owner += [i] * len(rows)
        frames += [np.asarray(res.q, dtype=float)] * _HOLD_FRAMES
        owner += [i] * _HOLD_FRAMES
    if object_model is not None:
        T = np.eye(4) if object_pose is None else np.asarray(object_pose, dtype=float)
        pts = object_model.points @ T[:3, :3].T + T[:3, 3]
        if object_model.faces is not None:
            scene.add_mesh("object", pts, object_model.faces, color=0x3070D0)
        else:
            scene.add_points("object", pts, color=(0.2, 0.45, 0.85))
    table = None
    if environment is not None:
        table = next((o for o in environment.obstacles if o.is_table), None)
    if table is not None:
        import coal

        geo = table.geometry
        height = float(geo.d) if isinstance(geo, coal.Halfspace) else float(table.pose[2, 3])
        if not isinstance(geo, coal.Halfspace):
            height += float(np.asarray(geo.halfSide)[2])
        scene.add_ground(z=height)
    shown = {f"targets/t{i}": [o == i for o in owner] for i in range(len(targets))}
    scene.animate_robot("robot", frames, fps=fps, shown=shown)
    palm = robot.palm_pose(np.asarray(results[0].q, dtype=float))[:3, 3]
    scene.set_grasp_camera(targets[0].points, palm, np.vstack([targets[0].points, palm]))
    return scene
