r"""The IK phases of the thesis' planning pipeline (Chapter 5), KUKA-Barrett only, on the
thesis' IK of :mod:`armhand.ik` (its tasks, steps and loops reused, not copied).

**Phase 2, Thumb Reaching** (Alg. 5.3, :func:`thumb_reaching_phase`): three tasks, highest
priority first, ``t_p`` (thumb position), ``t_o`` (thumb normal) and ``hp_o`` (the palm along
the object's major axis ``m``), each with the errors (5.2) (the thesis' direction error
``phi (n_c x n_d) / ||n_c x n_d||``, positions in millimetres), each task's step by EDLM with
``W_N_bar = 1e-6 I``, ``W_E = I`` (Table 5.1; :func:`armhand.ik.dls_step.edlm_step`), combined
by successive null-space projection (line 14)

    dq = dq_tp + N_tp dq_to + N_tp N_to dq_hpo,      N_j = I - J_j^+ J_j,

(:func:`armhand.ik.thumb_reaching.thumb_reaching`, HIK-ArmHand's order) until the thumb is
within 5 mm / 5 deg (the palm task is "conducted to achieve the best possible results", not
tested) or ``k_max = 100`` steps. *Reading:* "the palm aligned with the major axis" is taken as
the palm frame's x-axis (the direction from finger 3's base to finger 2's, Fig. 4.5(a)'s X,
along which a Barrett's fingers 2 and 3 stand) along ``m``; ``m`` is an axis, so its sign is the
one nearer the palm's x-axis at the start (no half turn for nothing). Only the arm and the
thumb move.

**Phase 3, Initial Grasp Synthesis** (Alg. 5.4, :func:`initial_grasp_phase`): fingers 2 and 3
act as one **virtual finger** (Fig. 5.5): the spread ``ab`` is frozen, the VF's joint positions
are the means of fingers 2 and 3's (proximal ``(f22 + f32) / 2``, distal ``(f23 + f33) / 2``,
so that both fingers start identical) and every VF motion is applied equally to both. The VF's
contact is the midpoint of the two fingertips and its normal their normalised mean normal
(on the Barrett hand the two fingers are then mirror images through the palm's yz-plane, and
the VF contact lies in that plane). The loop is IK-TFCC's hand alignment (Alg. 4.4,
:func:`armhand.ik.tfcc.hand_alignment`) with the VF as the one "other finger":

* Step 1, the VF's IK with the palm fixed, (4.20)-(4.21) for the VF
  (:func:`virtual_finger_ik`): the flexion sum turns both normals about their own (parallel)
  flexion axes, the VF normal depends on it alone, and it is chosen to bring the VF normal
  closest to ``cn_v``; then the split between proximal and distal joints brings the VF
  contact nearest ``cp_v`` (each fingertip runs on a circle, product of exponentials about the
  current axes; a dense search over each 1-D interval, refined, within the joint limits);
* Step 2, the arm-thumb closed chain through the virtual joint, ``J_cc`` (4.22)-(4.24), the
  palm's desired motion (4.25)-(4.30) from the VF's errors
  (:func:`armhand.ik.tfcc.palm_motion_from`), each of its position and orientation steps by
  EDLM with ``W_N_bar = 2e5 I``, ``W_E = I`` and the joint weights ``diag(10, 1, 1, 1)`` (the
  virtual joint weighted 10, Table 5.1);
* Step 3, Alg. 4.1 without the palm task (thumb position > thumb normal) back to the thumb's
  contact, by Phase 2's EDLM steps;

until the thumb and the VF are within 10 mm / 10 deg, or ``k_max = 300`` (every step of the
three counts, as in IK-TFCC). The VF's contact (the opposite side of the object along the
thumb's normal, ``cn_v = -cn_TR``) is an input: the planner finds it.

**Phase 4's reachability test** (Alg. 5.5 line 11, :func:`reachability_phase`): the thumb
contact kept by the closed chain and fingers 2 and 3 (spread free again) to their targets,
IK-TFCC's hand alignment from ``q_IG`` (Step 1 the closed-form (4.20)-(4.21)), the weights of
Phase 3, ``k_max = 300``, 5 mm / 5 deg.

Each phase returns an :class:`armhand.ik.result.IKResult` (``method`` names the phase, joint
limits reported in ``within_limits`` but not required, as in the thesis). Phase 2's errors are
the thumb's alone, Phase 3's the thumb's and the VF's (its two entries), Phase 4's every
finger's. Every phase has an iteration and a time cap.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.status import CONVERGED, LOCAL_MINIMUM
from armhand.core.validation import as_positive, as_unit_vector, as_vector
from armhand.ik.dls_step import edlm_step
from armhand.ik.problem import IKProblem
from armhand.ik.result import IKResult
from armhand.ik.targets import GraspTarget
from armhand.ik.tasks import normal_angle
from armhand.ik.tfcc import TFCCSettings, axis_line, hand_alignment, palm_motion_from
from armhand.ik.thesis import (
    THESIS_LENGTH_SCALE,
    Budget,
    Tracer,
    finish,
    palm_direction_rows,
)
from armhand.ik.thumb_reaching import thumb_reaching

if TYPE_CHECKING:
    from robots.arm_hand import ArmHand
    from robots.configuration import Configuration

__all__ = [
    "PhaseSettings",
    "THUMB_REACHING",
    "INITIAL_GRASP",
    "REACHABILITY",
    "PALM_AXIS",
    "check_thesis_robot",
    "thumb_reaching_phase",
    "virtual_finger_joints",
    "virtual_finger_contact",
    "virtual_finger_ik",
    "initial_grasp_phase",
    "reachability_phase",
]


#: the palm-frame axis that Thumb Reaching turns along the object's major axis (module
#: docstring): x, from finger 3's base to finger 2's
PALM_AXIS = (1.0, 0.0, 0.0)
#: the Barrett joints of the virtual finger: (proximal, distal) of fingers 2 and 3, the spread
_VF_JOINTS = (("f22", "f23"), ("f32", "f33"))
_SPREAD = "ab"


@dataclass(frozen=True)
class PhaseSettings:
    """One IK phase's parameters (Table 5.1).

    Attributes:
        max_iterations: ``k_max``.
        tol_position: ``eps_p`` (m).
        tol_normal: ``eps_o`` (rad).
        bias: the diagonal of EDLM's ``W_N_bar`` on the phase's main IK (Thumb Reaching's tasks;
            the closed chain in Phases 3 and 4).
        serial_bias: EDLM's bias on the serial arm-thumb chain's steps that restore the thumb
            inside Phases 3 and 4 (Alg. 4.4's Step 3; Table 5.1 gives Phase 2's, ``1e-6``).
        virtual_weight: the joint weight of the virtual revolute joint (others 1).
    """

    max_iterations: int
    tol_position: float
    tol_normal: float
    bias: float
    serial_bias: float = 1e-6
    virtual_weight: float = 10.0


#: Table 5.1, Phase 2
THUMB_REACHING = PhaseSettings(100, 0.005, float(np.deg2rad(5.0)), 1e-6)
#: Table 5.1, Phase 3
INITIAL_GRASP = PhaseSettings(300, 0.010, float(np.deg2rad(10.0)), 2e5)
#: Table 5.1, Phase 4 (the reachability IK)
REACHABILITY = PhaseSettings(300, 0.005, float(np.deg2rad(5.0)), 2e5)


def check_thesis_robot(robot: ArmHand) -> None:
    """An :class:`InputError` unless ``robot`` is the thesis' KUKA-Barrett system."""
    names = set(robot.joint_names)
    needed = {_SPREAD, *(j for pair in _VF_JOINTS for j in pair)}
    if robot.name != "kuka_barrett" or robot.nq != 14 or not needed <= names:
        raise InputError(
            "robot",
            f"the thesis' planning phases (Chapter 5) are defined for kuka_barrett (a Barrett "
            f"hand whose fingers 2 and 3 form the virtual finger), got {robot.name}",
        )


def _problem(
    robot: ArmHand, targets: GraspTarget, q0: FloatArray, s: PhaseSettings, time_budget_s: float
) -> IKProblem:
    return IKProblem(
        robot=robot,
        targets=targets,
        q0=q0,
        tol_position=s.tol_position,
        tol_normal=s.tol_normal,
        time_budget_s=as_positive("time_budget_s", time_budget_s),
        max_iterations=int(s.max_iterations),
        max_restarts=0,
        t0=time.perf_counter(),
    )


def _result(
    problem: IKProblem,
    method: str,
    c: Configuration,
    contacts: list[tuple[FloatArray, FloatArray]],
    status: str,
    budget: Budget,
    reason: str = "",
) -> IKResult:
    """The IKResult of a phase whose targets are not one per finger: ``contacts`` are the
    current ``(point, normal)`` of each targeted contact, in ``problem.targets``' order."""
    t = problem.targets
    pos = np.array([float(np.linalg.norm(p - pd)) for (p, _), pd in zip(contacts, t.points)])
    ang = np.array([normal_angle(n, nd) for (_, n), nd in zip(contacts, t.normals)])
    ok = bool(np.all(pos <= problem.tol_position) and np.all(ang <= problem.tol_normal))
    q = c.physical_q
    return IKResult(
        success=ok and status == CONVERGED,
        status=status if ok or status != CONVERGED else LOCAL_MINIMUM,
        q=q,
        virtual_angle=c.virtual_angle,
        position_errors_m=pos,
        normal_errors_rad=ang,
        iterations=budget.iterations,
        restarts=0,
        time_s=time.perf_counter() - problem.t0,
        method=method,
        reason=reason,
        within_limits=problem.robot.within_limits(q, 1e-9),
    )


def _edlm(bias: float) -> Callable[[FloatArray, FloatArray], FloatArray]:
    return lambda J, e: edlm_step(J, e, bias)


# ---------------------------------------------------------------- Phase 2: Thumb Reaching
def thumb_reaching_phase(
    robot: ArmHand,
    q0: ArrayLike,
    point: ArrayLike,
    normal: ArrayLike,
    major_axis: ArrayLike,
    settings: PhaseSettings = THUMB_REACHING,
    time_budget_s: float = 5.0,
    palm_axis: ArrayLike = PALM_AXIS,
) -> IKResult:
    """Alg. 5.3 for one contact point: the thumb onto ``point`` with its push direction
    ``normal`` (the inward object normal), the palm along ``major_axis`` (module docstring).

    Returns:
        The :class:`IKResult` (``method="thesis_thumb_reaching"``): the thumb's errors only;
        ``reason`` gives the palm's final angle to the major axis.

    Raises:
        InputError: not KUKA-Barrett; a bad ``q0``, point, normal or axis (naming it).
    """
    from robots.configuration import Configuration

    check_thesis_robot(robot)
    q = robot.check_q(q0, "q0")
    p = as_vector("point", point, 3)
    n = as_unit_vector("normal", normal)
    m = as_unit_vector("major_axis", major_axis, normalize=True)
    axis = as_unit_vector("palm_axis", palm_axis)
    problem = _problem(robot, GraspTarget(p[None], n[None]), q, settings, time_budget_s)
    c = Configuration(robot, q)
    if float((c.palm_pose[:3, :3] @ axis) @ m) < 0:  # an axis: the nearer sign
        m = -m
    budget = Budget(problem, settings.max_iterations)
    status = thumb_reaching(
        problem, c, budget, "hik",
        lambda c: palm_direction_rows(c, axis, m), 1.0, THESIS_LENGTH_SCALE, None,
        _edlm(settings.bias),
    )  # fmt: skip
    palm_deg = np.degrees(normal_angle(c.palm_pose[:3, :3] @ axis, m))
    return _result(
        problem, "thesis_thumb_reaching", c, [(c.positions[0], c.normals[0])], status, budget,
        f"palm axis {palm_deg:.1f} deg from the major axis",
    )  # fmt: skip


# ------------------------------------------------------------------- the virtual finger
def _q_index(c: Configuration, name: str) -> tuple[int, int]:
    """``(idx_q, idx_v)`` of joint ``name`` in ``c``'s model."""
    j = c.model.joints[int(c.model.getJointId(name))]
    return int(j.idx_q), int(j.idx_v)


def virtual_finger_joints(robot: ArmHand, q: ArrayLike) -> FloatArray:
    """``q`` with fingers 2 and 3 set to the virtual finger's joint positions (Fig. 5.5): each
    of ``f22, f32`` to their mean, each of ``f23, f33`` to theirs; the spread unchanged."""
    check_thesis_robot(robot)
    out = robot.check_q(q).copy()
    col = {n: i for i, n in enumerate(robot.joint_names)}
    for k in range(2):
        a, b = col[_VF_JOINTS[0][k]], col[_VF_JOINTS[1][k]]
        out[a] = out[b] = 0.5 * (out[a] + out[b])
    return out


def virtual_finger_contact(c: Configuration) -> tuple[FloatArray, FloatArray]:
    """The VF's contact point and unit normal: the midpoint of fingertips 2 and 3 and the
    normalised sum of their normals."""
    p = 0.5 * (c.positions[1] + c.positions[2])
    n = c.normals[1] + c.normals[2]
    nn = float(np.linalg.norm(n))
    if nn < 1e-9:
        raise InputError("configuration", "fingers 2 and 3 push in opposite directions: no VF")
    return p, n / nn


def _rotate(w: FloatArray, angles: FloatArray, v: FloatArray) -> FloatArray:
    """``R_w(a) v`` for each angle ``a`` (Rodrigues; ``(k, 3)``)."""
    a = np.asarray(angles, dtype=float)[:, None]
    wxv = np.cross(w, v)
    return v * np.cos(a) + wxv * np.sin(a) + w * float(w @ v) * (1.0 - np.cos(a))


def _minimise(cost: Callable[[FloatArray], FloatArray], lo: float, hi: float) -> float:
    """The minimiser of a 1-D ``cost`` over ``[lo, hi]``: a 721-point grid, then three nested
    201-point grids over the two cells around the best point (clipped to the interval)."""
    if hi < lo:
        return 0.5 * (lo + hi)
    grid = np.linspace(lo, hi, 721)
    x = float(grid[int(np.argmin(cost(grid)))])
    h = float(grid[1] - grid[0]) if hi > lo else 0.0
    for _ in range(3):
        if h == 0.0:
            break
        grid = np.linspace(max(lo, x - h), min(hi, x + h), 201)
        x = float(grid[int(np.argmin(cost(grid)))])
        h = float(grid[1] - grid[0])
    return x


def virtual_finger_ik(
    c: Configuration, point: FloatArray, normal: FloatArray, limits: bool = True
) -> FloatArray:
    """Step 1 for the virtual finger, the palm fixed (module docstring): the new joint vector
    of ``c``'s model with fingers 2 and 3 moved equally (their joints must be equal in ``c``).

    Per finger ``i`` the flexion axes ``w_i`` through ``o_1i`` (proximal) and ``o_2i``
    (distal) are read from the current Jacobian (:func:`armhand.ik.tfcc.axis_line`). A flexion
    change ``(x, dphi - x)`` moves tip ``i`` to
    ``o_1i + R_wi(dphi)(p_i - o_2i) + R_wi(x)(o_2i - o_1i)`` and its normal to
    ``R_wi(dphi) n_i``: ``dphi`` minimises the angle of the VF normal to ``normal``, then ``x``
    the distance of the VF contact to ``point``; with ``limits`` both within the joints' ranges.
    """
    q = c.q.copy()
    lo = np.asarray(c.model.lowerPositionLimit)
    hi = np.asarray(c.model.upperPositionLimit)
    idx = [[_q_index(c, j) for j in pair] for pair in _VF_JOINTS]
    (q1, v1), (q2, v2) = idx[0]
    th2, th3 = float(q[q1]), float(q[q2])
    for k in range(2):
        if abs(float(q[idx[1][k][0]]) - float(q[idx[0][k][0]])) > 1e-9:
            raise InputError("configuration", "fingers 2 and 3 differ: not a virtual finger")
    lines = []
    for i, pair in ((1, idx[0]), (2, idx[1])):
        w, o1 = axis_line(c, i, pair[0][1])
        w2, o2 = axis_line(c, i, pair[1][1])
        if float(np.linalg.norm(np.cross(w, w2))) > 1e-9:
            raise InputError("robot", f"finger {i + 1}'s flexion axes are not parallel")
        lines.append((w, o1, o2, c.positions[i], c.normals[i]))
    nd = np.asarray(normal, dtype=float)
    pd = np.asarray(point, dtype=float)
    phi = th2 + th3
    if limits:
        span = (lo[q1] + lo[q2] - phi, hi[q1] + hi[q2] - phi)
    else:
        span = (-np.pi, np.pi)

    def normal_cost(d: FloatArray) -> FloatArray:
        n = sum(_rotate(w, d, n_i) for w, _, _, _, n_i in lines)
        n = n / np.linalg.norm(n, axis=1, keepdims=True)
        return np.asarray(np.arctan2(np.linalg.norm(np.cross(n, nd), axis=1), n @ nd))

    dphi = _minimise(normal_cost, float(span[0]), float(span[1]))
    phi_d = phi + dphi
    if limits:
        L = max(lo[q1] - th2, phi_d - th2 - hi[q2])
        U = min(hi[q1] - th2, phi_d - th2 - lo[q2])
    else:
        L, U = -np.pi, np.pi
    fixed = [o1 + _rotate(w, np.array([dphi]), p - o2)[0] for w, o1, o2, p, _ in lines]

    def point_cost(x: FloatArray) -> FloatArray:
        tips = [f + _rotate(w, x, o2 - o1) for f, (w, o1, o2, _, _) in zip(fixed, lines)]
        return np.asarray(np.linalg.norm(0.5 * (tips[0] + tips[1]) - pd, axis=1))

    x = _minimise(point_cost, float(L), float(U))
    q[idx[0][0][0]] = q[idx[1][0][0]] = th2 + x
    q[idx[0][1][0]] = q[idx[1][1][0]] = phi_d - th2 - x
    return q


# ------------------------------------------------------- Phase 3: Initial Grasp Synthesis
def _settings(s: PhaseSettings) -> TFCCSettings:
    return TFCCSettings(
        virtual_weight=s.virtual_weight,
        max_iterations=int(s.max_iterations),
        closed_chain_bias=float(s.bias),
        serial_bias=float(s.serial_bias),
    )


def _vector(name: str, v: ArrayLike) -> FloatArray:
    return as_vector(name, v, 3)


def initial_grasp_phase(
    robot: ArmHand,
    q_tr: ArrayLike,
    thumb_point: ArrayLike,
    thumb_normal: ArrayLike,
    vf_point: ArrayLike,
    vf_normal: ArrayLike,
    settings: PhaseSettings = INITIAL_GRASP,
    time_budget_s: float = 10.0,
) -> IKResult:
    """Alg. 5.4 from ``q_tr`` (module docstring): the thumb kept on its contact, the virtual
    finger onto ``vf_point`` with push direction ``vf_normal``.

    Returns:
        The :class:`IKResult` (``method="thesis_initial_grasp"``); errors ``[thumb, VF]``;
        ``q`` has fingers 2 and 3 identical.
    """
    from robots.configuration import Configuration

    check_thesis_robot(robot)
    q = virtual_finger_joints(robot, robot.check_q(q_tr, "q_tr"))
    targets = GraspTarget(
        np.array([_vector("thumb_point", thumb_point), _vector("vf_point", vf_point)]),
        np.array(
            [as_unit_vector("thumb_normal", thumb_normal), as_unit_vector("vf_normal", vf_normal)]
        ),
    )
    problem = _problem(robot, targets, q, settings, time_budget_s)
    s = _settings(settings)
    cv = Configuration(robot, robot.to_virtual(q, 0.0), virtual=True)
    budget = Budget(problem, settings.max_iterations)
    p_v, n_v = targets.points[1], targets.normals[1]

    def contacts(c: Configuration) -> list[tuple[FloatArray, FloatArray]]:
        return [(c.positions[0], c.normals[0]), virtual_finger_contact(c)]

    def done(c: Configuration) -> bool:
        for (p, n), pd, nd in zip(contacts(c), targets.points, targets.normals):
            if float(np.linalg.norm(p - pd)) > problem.tol_position:
                return False
            if normal_angle(n, nd) > problem.tol_normal:
                return False
        return True

    def motion(c: Configuration) -> tuple[FloatArray, FloatArray]:
        p, n = virtual_finger_contact(c)
        return palm_motion_from(c, [(np.eye(3), n, p, n_v, p_v)], s.length_scale)

    status = CONVERGED if done(cv) else hand_alignment(
        problem, cv, budget, s, None, lambda c: virtual_finger_ik(c, p_v, n_v), motion, done
    )  # fmt: skip
    return _result(problem, "thesis_initial_grasp", cv, contacts(cv), status, budget)


# ---------------------------------------------------------- Phase 4: the reachability IK
def reachability_phase(
    robot: ArmHand,
    q_ig: ArrayLike,
    targets: GraspTarget,
    settings: PhaseSettings = REACHABILITY,
    time_budget_s: float = 10.0,
) -> IKResult:
    """Alg. 5.5 line 11 from ``q_ig`` (module docstring): the thumb kept on
    ``targets``' first contact, fingers 2 and 3 to theirs.

    Returns:
        The :class:`IKResult` (``method="thesis_reachability"``), every finger's errors.
    """
    from robots.configuration import Configuration

    check_thesis_robot(robot)
    if not isinstance(targets, GraspTarget):
        raise InputError("targets", f"expected a GraspTarget, got {type(targets).__name__}")
    targets.check_robot(robot)
    q = robot.check_q(q_ig, "q_ig")
    problem = _problem(robot, targets, q, settings, time_budget_s)
    cv = Configuration(robot, robot.to_virtual(q, 0.0), virtual=True)
    budget, tracer = Budget(problem, settings.max_iterations), Tracer(problem)
    status = hand_alignment(problem, cv, budget, _settings(settings))
    return finish(
        problem, "thesis_reachability", cv.physical_q, cv.virtual_angle, status, budget, tracer
    )
