"""One result type for every planner (ours, the thesis' pipeline, the brute force):
:class:`PlanResult`, with the grasp it found (:class:`PlannedGrasp`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.status import check_status

__all__ = ["PlannedGrasp", "PlanResult"]


@dataclass(frozen=True)
class PlannedGrasp:
    """A fingertip grasp: one contact per finger, thumb first.

    Attributes:
        points: ``(F, 3)`` contact points (m, base frame).
        normals: ``(F, 3)`` inward unit contact normals (the fingertips' push directions).
        fingers: the finger names, in the same order (thumb first).
    """

    points: FloatArray
    normals: FloatArray
    fingers: tuple[str, ...]

    def to_json(self) -> dict[str, Any]:
        """``{"points", "normals", "fingers"}`` as plain lists."""
        return {
            "points": np.asarray(self.points, float).tolist(),
            "normals": np.asarray(self.normals, float).tolist(),
            "fingers": list(self.fingers),
        }


@dataclass(frozen=True)
class PlanResult:
    """The outcome of one planning problem (an object placed on the table before a robot).

    Attributes:
        success: a grasp was found whose configuration reaches it within the IK tolerances,
            with ``Q_scaled >= t_Q``, and (for planners that check collisions) collision free.
        status: :data:`armhand.core.status.STATUSES` (``converged``, ``max_time``,
            ``infeasible``, ...).
        reason: why it failed (empty on success).
        method: ``"ours"``, ``"thesis"`` or ``"brute"``.
        robot: the robot's registry name.
        object_name: the object's name.
        object_pose: 4x4 pose of the object's model frame in the base frame.
        grasp: the grasp found (the best attempted one on failure, or ``None``).
        q: the physical joint vector (KUKA-Barrett in the thesis' order), or ``None``.
        q_unscaled: the grasp's exact Q (newtons per unit normal force, torques about the
            object's centroid in metres, erratum 7; ``None`` when none was evaluated).
        q_scaled: (5.3) ``Q_scaled`` from the IK's errors.
        position_errors_m: per finger, the IK's position errors.
        normal_errors_rad: per finger, the IK's normal errors.
        min_distances: ``"object"`` (robot geometry other than the fingertip pads), ``"pads"``
            (the pads' signed distance to the object: negative is penetration), ``"table"``,
            ``"self"`` (m), from an independent coal check of ``q``.
        collision_free: no pad penetrates the object beyond 1 mm, no other geometry touches it,
            nothing below the table top, no self-collision (the same check).
        approach: the approach motion's result (:mod:`planning.approach`) or ``None``.
        stages: stage name -> the configuration it ended in (physical q), for the viewer:
            ours records ``"initial_grasp"`` (the Virtual-Finger grasp of the thumb contact that
            led to the grasp) and ``"grasp"``.
        phases: phase name -> wall time (s).
        rejections: test name -> how many candidates it rejected.
        candidates: how many candidate grasps were generated / reached an IK solve.
        iterations: IK solves run.
        time_s: total wall time (s).
        seed: the seed used.
        pad_cone_rad: the contact model ``q`` reaches the grasp with: ``None``, the thesis'
            point contacts (each tip point on its contact, its normal along the contact
            normal); an angle ``alpha``: rolling pad contacts (:class:`armhand.ik.contact.
            PadContact`): each fingertip pad sphere (radius ``pad_radii_m``, centre
            ``p_tip - r n_tip``) touches its contact with the contact normal as its own, the
            tip normal within ``alpha`` of it.
        pad_radii_m: the pads' radii (thumb first) with pad contacts, else ``None``.
        verdict: the true-surface verdict of ``q`` (:class:`planning.verdict.Verdict`: per
            finger its touch point, true normal, gap and angle; the exact Q there), for the
            planners that run it (ours), else ``None``.
    """

    success: bool
    status: str
    reason: str
    method: str
    robot: str
    object_name: str
    object_pose: FloatArray
    grasp: PlannedGrasp | None = None
    q: FloatArray | None = None
    q_unscaled: float | None = None
    q_scaled: float | None = None
    position_errors_m: FloatArray | None = None
    normal_errors_rad: FloatArray | None = None
    min_distances: dict[str, float] = field(default_factory=dict)
    collision_free: bool = False
    approach: Any = None
    stages: dict[str, FloatArray] = field(default_factory=dict)
    phases: dict[str, float] = field(default_factory=dict)
    rejections: dict[str, int] = field(default_factory=dict)
    candidates: dict[str, int] = field(default_factory=dict)
    iterations: int = 0
    time_s: float = 0.0
    seed: int = 0
    pad_cone_rad: float | None = None
    pad_radii_m: FloatArray | None = None
    verdict: Any = None

    def __post_init__(self) -> None:
        check_status(self.status, "PlanResult.status")

    @property
    def min_distance_m(self) -> float:
        """The smallest checked clearance other than the pads' (m; ``inf`` when unchecked)."""
        vals = [v for k, v in self.min_distances.items() if k != "pads"]
        return min(vals, default=float("inf"))

    def to_json(self) -> dict[str, Any]:
        """The ``armhand plan --json`` record (issue 12, item 7)."""

        def arr(x: Any) -> Any:
            return None if x is None else np.asarray(x, dtype=float).tolist()

        approach = None
        if self.approach is not None:
            approach = (
                self.approach.to_json() if hasattr(self.approach, "to_json") else self.approach
            )
        return {
            "success": bool(self.success),
            "status": self.status,
            "reason": self.reason,
            "method": self.method,
            "robot": self.robot,
            "object": self.object_name,
            "q": arr(self.q),
            "grasp": None if self.grasp is None else self.grasp.to_json(),
            "q_unscaled": self.q_unscaled,
            "q_scaled": self.q_scaled,
            "position_errors_m": arr(self.position_errors_m),
            "normal_errors_rad": arr(self.normal_errors_rad),
            "object_pose": arr(self.object_pose),
            "collision_free": bool(self.collision_free),
            "min_distance_m": self.min_distance_m,
            "min_distances": {k: float(v) for k, v in self.min_distances.items()},
            "approach": approach,
            "time_s": float(self.time_s),
            "phases": {k: float(v) for k, v in self.phases.items()},
            "stages": {k: arr(v) for k, v in self.stages.items()},
            "rejections": dict(self.rejections),
            "candidates": dict(self.candidates),
            "iterations": int(self.iterations),
            "seed": int(self.seed),
            "verdict": None if self.verdict is None else self.verdict.to_json(),
            "contact_model": (
                {"model": "point"}
                if self.pad_cone_rad is None
                else {
                    "model": "pad",
                    "pad_cone_rad": float(self.pad_cone_rad),
                    "pad_radii_m": arr(self.pad_radii_m),
                }
            ),
        }
