"""Every setting of an IK solve in one object: :class:`IKSettings` (the one home of
:func:`armhand.ik.solve.solve_ik`'s defaults)."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

__all__ = ["IKSettings"]


@dataclass(frozen=True)
class IKSettings:
    """How :func:`armhand.ik.solve.solve_ik` solves, apart from the problem itself (the robot,
    the targets, the start and the surroundings): one object to keep, pass around and vary with
    :func:`dataclasses.replace`, as :class:`planning.planner.PlannerSettings` is for a plan.
    ``solve_ik(robot, target, settings=IKSettings(tol_position=0.002))`` is
    ``solve_ik(robot, target, tol_position=0.002)``; each field is documented there.
    """

    method: str = "qp"
    tol_position: float = 0.005
    tol_normal: float = float(np.deg2rad(3.0))
    seed: int = 0
    time_budget_s: float | None = None
    max_iterations: int | None = None
    max_restarts: int = 50
    d_min: float = 0.005
    self_d_min: float = 0.001
    trace: bool = False
    options: dict[str, Any] | None = None
    pad_cone: float | None = None

    def keywords(self) -> dict[str, Any]:
        """The settings as :func:`armhand.ik.solve.solve_ik`'s keyword arguments."""
        return {f.name: getattr(self, f.name) for f in fields(self)}
