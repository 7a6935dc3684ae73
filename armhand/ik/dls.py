r"""The Original DLS baseline (Section 4.7): the classic damped least squares [34] on every
finger's task at once, no hierarchy.

Each iteration stacks every finger's position and normal errors (4.16)-(4.17) and Jacobians
(:func:`armhand.ik.thesis.stacked_rows`, ``6F`` rows: ``e = [e_1p; e_1o; ...]``, positions in
millimetres) and steps

    dq = J^T (J J^T + lambda^2 I)^-1 e,      lambda = 1,

(:func:`armhand.ik.dls_step.damped_step`) until every finger is within 5 mm / 0.0524 rad or a
cap (10,000 iterations) is reached. Joint limits are ignored, as in the thesis
(:attr:`IKResult.within_limits` reports them).
"""

from __future__ import annotations

from dataclasses import dataclass

from armhand.ik.dls_step import FloatArray, damped_step
from armhand.ik.problem import IKProblem, register_method
from armhand.ik.result import IKResult
from armhand.ik.thesis import (
    THESIS_LENGTH_SCALE,
    THESIS_TIME_BUDGET_S,
    Budget,
    Tracer,
    finish,
    iterate,
    parse_settings,
    stacked_rows,
)

__all__ = ["DLSSettings", "solve_dls"]


@dataclass(frozen=True)
class DLSSettings:
    """Section 4.7's parameters of the Original DLS.

    Attributes:
        damping: ``lambda`` (1).
        max_iterations: iteration cap (10,000; the problem's cap applies too).
        length_scale: errors in millimetres (:data:`armhand.ik.thesis.THESIS_LENGTH_SCALE`).
    """

    damping: float = 1.0
    max_iterations: int = 10_000
    length_scale: float = THESIS_LENGTH_SCALE


@register_method("dls", max_iterations=10_000, time_budget_s=THESIS_TIME_BUDGET_S)
def solve_dls(problem: IKProblem) -> IKResult:
    """The Original DLS from ``problem.q0`` (module docstring)."""
    from robots.configuration import Configuration

    s = parse_settings(problem, DLSSettings, "dls")
    c = Configuration(problem.robot, problem.q0)
    budget, tracer = Budget(problem, s.max_iterations), Tracer(problem)
    tracer.start("dls", c)

    def step(c: Configuration) -> FloatArray:
        e, J = stacked_rows(problem, c, s.length_scale)
        return damped_step(J, e, s.damping)

    status = iterate(problem, c, range(problem.targets.n_fingers), budget, step, tracer)
    return finish(problem, "dls", c.q, 0.0, status, budget, tracer)
