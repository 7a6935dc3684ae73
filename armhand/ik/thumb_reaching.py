r"""Alg. 4.1, the Thumb-Reaching phase of HIK-ArmHand and IK-TFCC (Section 4.4).

Each iteration (Alg. 4.1 lines 3-13) at ``q``:

1. the errors of the three tasks (:mod:`armhand.ik.thesis`): thumb position
   ``e_tp = p_td - p_t`` (4.16), thumb normal ``e_to`` (4.16)-(4.17) and palm orientation
   ``e_hpo`` (the angle-axis form of (4.15)); return once ``||e_tp|| <= eps_p`` and
   ``||e_to|| <= eps_o`` (line 5);
2. each task's joint motion by the classic DLS [34], ``dq_m = J_m^T (J_m J_m^T + lambda^2 I)^-1
   e_m`` with ``lambda = 1`` (Section 4.7; :func:`armhand.ik.dls_step.damped_step`), or any
   other task step given as ``step(J, e)`` (Chapter 5's Thumb Reaching, Alg. 5.3, uses EDLM:
   :func:`armhand.ik.dls_step.edlm_step`);
3. the projectors ``N_m = I - J_m^+ J_m`` (line 10);
4. the total motion by successive null-space projection (4.1), in the order of Table 4.1:

       HIK-ArmHand (line 11):  dq = dq_tp + N_tp dq_to + N_tp N_to dq_hpo
       IK-TFCC     (line 12):  dq = dq_hpo + N_hpo dq_tp + N_hpo N_tp dq_to
       thumb only  (Alg. 4.4 line 18, "without the palm orientation IK task"):
                               dq = dq_tp + N_tp dq_to

5. ``q <- q + dq`` (line 13).

The palm task is :class:`armhand.ik.tasks.PalmOrientationTask` (Chapter 4) or any callable
``palm(c) -> (e, J)`` of thesis-sign rows (Chapter 5's palm direction along the object's major
axis, :func:`armhand.ik.thesis.palm_direction_rows`).

Only the arm-thumb serial chain moves: the other fingers' columns of every Jacobian here are
zero, so their joints keep their values.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.status import CONVERGED
from armhand.ik.dls_step import damped_step, null_space_projector
from armhand.ik.problem import IKProblem
from armhand.ik.result import IKResult
from armhand.ik.tasks import PalmOrientationTask
from armhand.ik.thesis import (
    THESIS_LENGTH_SCALE,
    Budget,
    Tracer,
    finish,
    iterate,
    normal_rows,
    palm_rows,
    position_rows,
)

if TYPE_CHECKING:
    from robots.configuration import Configuration

__all__ = [
    "ORDERS",
    "PalmRows",
    "TaskStep",
    "thumb_reaching_step",
    "thumb_reaching",
    "thumb_reaching_phase",
]


#: a task's joint step ``dq = step(J, e)`` ("Inverse Kinematics(e_j, J_j)", Alg. 4.1 / 5.3)
TaskStep = Callable[[FloatArray, FloatArray], FloatArray]
#: a palm task given as its rows ``(e, J)`` at a configuration
PalmRows = Callable[["Configuration"], tuple[FloatArray, FloatArray]]
PalmTask = PalmOrientationTask | PalmRows | None

#: the priority orders of Table 4.1 (and IK-TFCC's Step 3 without the palm)
ORDERS = ("hik", "tfcc", "thumb")


def thumb_reaching_step(
    problem: IKProblem,
    c: Configuration,
    order: str,
    palm: PalmTask,
    damping: float = 1.0,
    scale: float = THESIS_LENGTH_SCALE,
    step: TaskStep | None = None,
) -> FloatArray:
    """One step ``dq`` of Alg. 4.1 (lines 8-12) at ``c`` (module docstring).

    ``palm=None`` (or ``order="thumb"``) drops the palm orientation task. ``step`` replaces each
    task's DLS step (``damping`` is then unused).
    """
    if order not in ORDERS:
        raise ValueError(f"order must be one of {ORDERS}, got {order!r}")
    if step is None:

        def step(J: FloatArray, e: FloatArray) -> FloatArray:
            return damped_step(J, e, damping)

    t = problem.targets
    e_tp, J_tp = position_rows(c, 0, t.points[0], scale)
    e_to, J_to = normal_rows(c, 0, t.normals[0])
    dq_tp = step(J_tp, e_tp)
    dq_to = step(J_to, e_to)
    N_tp = null_space_projector(J_tp)
    if order == "thumb" or palm is None:
        return np.asarray(dq_tp + N_tp @ dq_to)
    e_hp, J_hp = palm_rows(c, palm) if isinstance(palm, PalmOrientationTask) else palm(c)
    dq_hp = step(J_hp, e_hp)
    if order == "hik":
        N_to = null_space_projector(J_to)
        return np.asarray(dq_tp + N_tp @ dq_to + N_tp @ N_to @ dq_hp)
    N_hp = null_space_projector(J_hp)
    return np.asarray(dq_hp + N_hp @ dq_tp + N_hp @ N_tp @ dq_to)


def thumb_reaching(
    problem: IKProblem,
    c: Configuration,
    budget: Budget,
    order: str,
    palm: PalmTask,
    damping: float = 1.0,
    scale: float = THESIS_LENGTH_SCALE,
    tracer: Tracer | None = None,
    step: TaskStep | None = None,
) -> str:
    """Alg. 4.1 in place on ``c`` until the thumb is within tolerance (``"converged"``) or a
    cap of ``budget`` is reached (its status); ``step``: see :func:`thumb_reaching_step`."""
    return iterate(
        problem, c, [0], budget,
        lambda c: thumb_reaching_step(problem, c, order, palm, damping, scale, step),
        tracer,
    )  # fmt: skip


def thumb_reaching_phase(
    problem: IKProblem,
    c: Configuration,
    budget: Budget,
    tracer: Tracer,
    method: str,
    palm: PalmTask,
    damping: float,
    scale: float,
    step: TaskStep | None = None,
) -> IKResult | None:
    """Phase 1 of ``method`` (``"hik"`` or ``"tfcc"``, also the priority order):
    :func:`thumb_reaching` in place on ``c``, traced as ``"thumb_reaching"``. ``None`` once the
    thumb is within tolerance, else the run's result (:func:`armhand.ik.thesis.finish` at
    ``c``, the cap's status, the reason that Thumb-Reaching did not reach the thumb)."""
    tracer.start("thumb_reaching", c)
    status = thumb_reaching(problem, c, budget, method, palm, damping, scale, tracer, step)
    if status == CONVERGED:
        return None
    return finish(problem, method, c.q, 0.0, status, budget, tracer,
                  "Thumb-Reaching (Alg. 4.1) did not reach the thumb's target")  # fmt: skip
