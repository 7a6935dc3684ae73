r"""HIK-ArmHand (Sections 4.4-4.5): Alg. 4.1 (Thumb-Reaching, HIK priorities), then Alg. 4.3
(Hand-Alignment: mixed successive/augmented projection, with the thumb's null space enlarged
by Alg. 4.2).

**Phase 1**, :func:`armhand.ik.thumb_reaching.thumb_reaching` with Table 4.1's HIK-ArmHand
order: thumb position > thumb orientation > palm orientation, ``dq = dq_tp + N_tp dq_to +
N_tp N_to dq_hpo`` (Alg. 4.1 line 11), until the thumb is within tolerance.

**Alg. 4.2, the new reference frame.** At the Thumb-Reaching configuration ``q_t``, with the
thumb tip pose ``T_t`` and normal ``n_t``:

    w = (n_t x n_td) / ||n_t x n_td||,  zeta = angle(n_t, n_td),
    R = I + [w]x sin(zeta) + [w]x^2 (1 - cos(zeta)),   T_new = [R 0; 0 1] T_t,

so ``T_new``'s axis that is the tip's normal axis points along ``n_td`` (``zeta`` by (4.17)
rather than ``arccos``, which is inaccurate near 0: the same angle).

**Null-space enlargement (Section 4.5.3).** The thumb orientation Jacobian expressed in
``T_new`` has one row for the rotation about ``n_td``, the thumb's functional redundancy
(Fig. 4.1); deleting it leaves the two rows ``J_to^enl = B^T R_new^T J_w,t`` (``B`` a basis of
the plane perpendicular to the normal axis in ``T_new``'s coordinates), whose null space
contains the rotation about ``n_td``. *Deviation:* the thesis writes ``J_to`` as the analytical
Jacobian of XYZ Euler angles relative to ``T_new`` before deleting the row; at the thumb's goal
orientation (where the Hand-Alignment phase works: the thumb within 3 degrees) the Euler-rate
map is the identity and the two coincide, while the Euler form has a gimbal lock when the
thumb turns 90 degrees about its normal, which the functional redundancy allows (thesis
erratum 4: prefer the angle-axis form). The DLS step of the thumb orientation task itself uses
the full three rows; the enlarged rows enter the projectors only ("after excluding this row
from J_to when calculating its null space projector").

**Alg. 4.3**, each iteration: errors of every finger (return once all are within tolerance),
each task's DLS step (``lambda = 1``), then the mixed projection: successive within a part of
the hand, augmented across parts (4.18):

    N_tp = I - J_tp^+ J_tp,              N_t = I - J_t^+ J_t,  J_t = [J_tp; J_to^enl]
    N_t+hpo = I - J^+ J,  J = [J_tp; J_to^enl; J_hpo],    N_t+hpo+fip = N_t+hpo N_fip

    dq = dq_tp + N_tp dq_to                                    (thumb)
       + N_t dq_hpo                                            (palm)
       + sum_{i = 2, 3} (N_t+hpo dq_fip + N_t+hpo+fip dq_fio)  (fingers 2 and 3)

*Reading of Alg. 4.3 line 13:* the extracted line reads ``dq_tp + N_t dq_to + ...``, with the
palm's term missing and ``N_tp`` (computed in line 12) and ``dq_hpo`` (line 10) unused; the
form above is the one consistent with line 12, Fig. 4.6's priorities and Section 4.5.2
("successive within the same part, augmented across parts").

Joint limits are ignored, as in the thesis; no restarts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.frames import orthonormal_frame, rotation_about
from armhand.ik.dls_step import damped_step, null_space_projector
from armhand.ik.problem import IKProblem, register_method
from armhand.ik.result import IKResult
from armhand.ik.tasks import PalmOrientationTask, normal_angle
from armhand.ik.thesis import (
    THESIS_LENGTH_SCALE,
    THESIS_TIME_BUDGET_S,
    Budget,
    Tracer,
    finish,
    iterate,
    normal_rows,
    palm_rows,
    palm_task,
    parse_settings,
    position_rows,
)
from armhand.ik.thumb_reaching import thumb_reaching_phase

if TYPE_CHECKING:
    from robots.configuration import Configuration

__all__ = [
    "HIKSettings",
    "new_reference_frame",
    "enlarged_thumb_jacobian",
    "hand_alignment_step",
    "solve_hik",
]


@dataclass(frozen=True)
class HIKSettings:
    """Section 4.7's parameters of HIK-ArmHand.

    Attributes:
        damping: the DLS ``lambda`` of every task (1).
        max_iterations: cap on both phases' iterations together (10,000; the problem's cap
            applies too).
        length_scale: errors in millimetres (:data:`armhand.ik.thesis.THESIS_LENGTH_SCALE`).
        palm_estimate: how the desired palm is estimated from the contacts
            (:func:`armhand.ik.thesis.palm_task`; the thesis: ``"base_points"``).
        enlarge: apply the null-space enlargement (Alg. 4.2, Section 4.5.3); off: ``J_t`` uses
            the thumb's full three orientation rows.
    """

    damping: float = 1.0
    max_iterations: int = 10_000
    length_scale: float = THESIS_LENGTH_SCALE
    enlarge: bool = True
    palm_estimate: str = "base_points"


def new_reference_frame(c: Configuration, n_desired: FloatArray) -> FloatArray:
    """Alg. 4.2: the rotation ``R_new = R R_t`` of ``T_new`` (module docstring)."""
    n_t = c.normals[0]
    axis = np.cross(n_t, n_desired)
    zeta = normal_angle(n_t, n_desired)
    R = rotation_about(axis, zeta) if np.linalg.norm(axis) > 1e-12 else np.eye(3)
    return np.asarray(R @ c.rotations[0])


def enlarged_thumb_jacobian(
    J_w: FloatArray, R_new: FloatArray, normal_axis: FloatArray
) -> FloatArray:
    """``B^T R_new^T J_w`` (2 x n): the thumb's angular Jacobian in ``T_new`` without the row
    about the normal (``normal_axis``: the normal in the tip frame; module docstring)."""
    B = orthonormal_frame(np.asarray(normal_axis, dtype=float))[:, :2]
    return np.asarray(B.T @ R_new.T @ J_w)


def hand_alignment_step(
    problem: IKProblem,
    c: Configuration,
    R_new: FloatArray | None,
    palm: PalmOrientationTask | None,
    damping: float = 1.0,
    scale: float = THESIS_LENGTH_SCALE,
) -> FloatArray:
    """One step ``dq`` of Alg. 4.3 (lines 9-13; module docstring). ``R_new=None``: no
    enlargement."""
    t = problem.targets
    e_tp, J_tp = position_rows(c, 0, t.points[0], scale)
    e_to, J_to = normal_rows(c, 0, t.normals[0])
    J_enl = (
        J_to
        if R_new is None
        else enlarged_thumb_jacobian(J_to, R_new, np.asarray(c.robot.thumb.normal_axis))
    )
    J_t = np.vstack([J_tp, J_enl])
    dq = damped_step(J_tp, e_tp, damping) + null_space_projector(J_tp) @ damped_step(
        J_to, e_to, damping
    )
    J_thp = J_t
    if palm is not None:
        e_hp, J_hp = palm_rows(c, palm)
        dq = dq + null_space_projector(J_t) @ damped_step(J_hp, e_hp, damping)
        J_thp = np.vstack([J_t, J_hp])
    N_thp = null_space_projector(J_thp)
    for i in range(1, t.n_fingers):
        e_p, J_p = position_rows(c, i, t.points[i], scale)
        e_o, J_o = normal_rows(c, i, t.normals[i])
        dq = dq + N_thp @ damped_step(J_p, e_p, damping)
        dq = dq + N_thp @ null_space_projector(J_p) @ damped_step(J_o, e_o, damping)
    return np.asarray(dq)


@register_method("hik", max_iterations=10_000, time_budget_s=THESIS_TIME_BUDGET_S)
def solve_hik(problem: IKProblem) -> IKResult:
    """HIK-ArmHand from ``problem.q0`` (module docstring)."""
    from robots.configuration import Configuration

    s = parse_settings(problem, HIKSettings, "hik")
    c = Configuration(problem.robot, problem.q0)
    budget, tracer = Budget(problem, s.max_iterations), Tracer(problem)
    palm = palm_task(problem, c, s.palm_estimate)
    failed = thumb_reaching_phase(problem, c, budget, tracer, "hik", palm, s.damping,
                                  s.length_scale)  # fmt: skip
    if failed is not None:
        return failed
    R_new = new_reference_frame(c, problem.targets.normals[0]) if s.enlarge else None
    tracer.start("hand_alignment", c)
    status = iterate(
        problem, c, range(problem.targets.n_fingers), budget,
        lambda c: hand_alignment_step(problem, c, R_new, palm, s.damping, s.length_scale),
        tracer,
    )  # fmt: skip
    return finish(problem, "hik", c.q, 0.0, status, budget, tracer)
