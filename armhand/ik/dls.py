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

from armhand.ik.dls_step import damped_step
from armhand.ik.problem import IKProblem, register_method
from armhand.ik.result import IKResult
from armhand.ik.thesis import THESIS_LENGTH_SCALE, THESIS_TIME_BUDGET_S, parse_settings, stacked_run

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
    s = parse_settings(problem, DLSSettings, "dls")
    return stacked_run(
        problem, "dls", s.max_iterations, s.length_scale, lambda J, e: damped_step(J, e, s.damping)
    )
