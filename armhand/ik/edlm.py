r"""EDLM, the error-damped Levenberg-Marquardt method of Sugihara [3] (Section 4.7's baseline).

Each iteration stacks every finger's position and normal errors (4.16)-(4.17) and Jacobians
(:func:`armhand.ik.thesis.stacked_rows`, positions in millimetres) and steps

    dq = (J^T W_E J + W_N)^-1 J^T W_E e,     W_N = E I + W_N_bar,     E = e^T W_E e / 2,

(:func:`armhand.ik.dls_step.damped_step`) with Section 4.7's weights: ``W_N_bar = 10 I`` and
``W_E`` diagonal, ``6e-4, 4e-4, 2e-4`` on the position rows of fingers 1, 2, 3 and ``5, 3, 1``
on their normal rows; until every finger is within 5 mm / 0.0524 rad or a cap (10,000
iterations). Joint limits are ignored, as in the thesis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armhand.core.errors import InputError
from armhand.ik.dls_step import edlm_step
from armhand.ik.problem import IKProblem, register_method
from armhand.ik.result import IKResult
from armhand.ik.thesis import THESIS_LENGTH_SCALE, THESIS_TIME_BUDGET_S, parse_settings, stacked_run

__all__ = ["EDLMSettings", "solve_edlm"]


@dataclass(frozen=True)
class EDLMSettings:
    """Section 4.7's parameters of EDLM.

    Attributes:
        bias: the diagonal of ``W_N_bar`` (10).
        position_weights: ``W_E`` on each finger's three position rows (per mm^2), thumb first.
        normal_weights: ``W_E`` on each finger's three normal rows (per rad^2), thumb first.
        max_iterations: iteration cap (10,000; the problem's cap applies too).
        length_scale: errors in millimetres (:data:`armhand.ik.thesis.THESIS_LENGTH_SCALE`).
    """

    bias: float = 10.0
    position_weights: tuple[float, ...] = (6e-4, 4e-4, 2e-4)
    normal_weights: tuple[float, ...] = (5.0, 3.0, 1.0)
    max_iterations: int = 10_000
    length_scale: float = THESIS_LENGTH_SCALE

    def error_weights(self, n_fingers: int) -> np.ndarray:
        """The diagonal of ``W_E`` in :func:`stacked_rows`' row order."""
        for name in ("position_weights", "normal_weights"):
            if len(getattr(self, name)) != n_fingers:
                raise InputError(f"options.{name}", f"expected {n_fingers} values (one per finger)")
        return np.concatenate(
            [[p] * 3 + [o] * 3 for p, o in zip(self.position_weights, self.normal_weights)]
        ).astype(float)


@register_method("edlm", max_iterations=10_000, time_budget_s=THESIS_TIME_BUDGET_S)
def solve_edlm(problem: IKProblem) -> IKResult:
    """EDLM from ``problem.q0`` (module docstring)."""
    s = parse_settings(problem, EDLMSettings, "edlm")
    w_e = s.error_weights(problem.targets.n_fingers)
    return stacked_run(
        problem, "edlm", s.max_iterations, s.length_scale,
        lambda J, e: edlm_step(J, e, s.bias, error_weights=w_e),
    )  # fmt: skip
