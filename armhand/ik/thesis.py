r"""What the thesis' solvers share (Chapter 4): task rows in the thesis' conventions, the
settings parser, the iteration/time budget and the result.

**Task rows** (error ``e`` in the thesis' sign, desired minus current, so a step solves
``J dq ~ e``; errors and Jacobians come from :mod:`armhand.ik.tasks` and
:class:`robots.configuration.Configuration`, one home each):

* fingertip position (4.16): ``e_ip = s (p_id - p_ic)``, ``J = s J_p,i`` with ``s`` the length
  scale (:data:`THESIS_LENGTH_SCALE`: the thesis' kinematic model and errors are in
  millimetres, Appendix B and Section 4.7, and its damping factors 1 and 150 and EDLM's weights
  are sized for millimetres; a null-space projector does not depend on it);
* contact normal (4.16)-(4.17): ``e_io = phi (n_ic x n_id) / ||n_ic x n_id||``
  (:func:`armhand.ik.tasks.thesis_normal_error`), the rotation vector that turns ``n_ic`` onto
  ``n_id``, with ``J = J_w,i`` the fingertip's angular-velocity Jacobian (``J_w dq = e_io``
  turns the normal by ``e_io``: ``dn = e_io x n_ic``, of length ``phi`` towards ``n_id``);
* palm orientation: the angle-axis error that Section 4.4.2 offers as the alternative to the
  Euler differences (4.15) (thesis erratum 4: no representation singularity),
  :class:`armhand.ik.tasks.PalmOrientationTask`'s ``e = -log(R_d^T R)`` with its Jacobian
  ``Jlog3(R_d^T R) R^T J_w,palm``, the desired palm estimated from the contact points
  (4.13)-(4.14) (:meth:`PalmOrientationTask.from_contacts`, mapped onto the model's palm frame
  at the start ``q0``).

**Success** is the thesis' test (Alg. 4.1 line 5, 4.3 line 6, 4.4 line 6): every finger's
``||p_id - p_i|| <= eps_p`` and ``phi_i <= eps_o``. The thesis ignores joint limits and so do
these solvers; :attr:`armhand.ik.result.IKResult.within_limits` says whether the final ``q``
happens to be inside them. No restarts: every run starts at ``q0`` (the thesis' fixed start).

**Caps.** ``max_iterations`` counts every linearisation (every DLS step of every phase, inner
Thumb-Reaching runs included), capped by the smaller of the method's setting (10,000 in the
thesis, Section 4.7) and :attr:`IKProblem.max_iterations`; the time cap is the problem's
``time_budget_s``. A run ends ``converged``, ``max_iterations`` or ``max_time``, never hangs.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import fields
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.status import CONVERGED, MAX_ITERATIONS, MAX_TIME
from armhand.ik.problem import IKProblem
from armhand.ik.result import IKResult, PhaseTrace
from armhand.ik.targets import GraspTarget
from armhand.ik.tasks import PalmOrientationTask, estimate_palm_rotation, thesis_normal_error

#: The thesis' solvers' own wall-time cap (s): 10,000 iterations at about 1 ms each (IK-TFCC,
#: measured here) fit; the thesis reports no cap (its runs took 0.21-0.61 s, Table 4.2).
THESIS_TIME_BUDGET_S = 30.0

if TYPE_CHECKING:
    from robots.arm_hand import ArmHand
    from robots.configuration import Configuration

__all__ = [
    "THESIS_LENGTH_SCALE",
    "position_rows",
    "normal_rows",
    "palm_rows",
    "palm_direction_rows",
    "stacked_rows",
    "palm_task",
    "finger_base_points",
    "PALM_ESTIMATES",
    "within_tolerance",
    "iterate",
    "Budget",
    "parse_settings",
    "Tracer",
    "finish",
    "stacked_run",
    "thesis_hand_configurations",
    "thesis_protocol_configurations",
    "thesis_protocol_targets",
]

S = TypeVar("S")

#: the thesis' length unit: millimetres per metre (module docstring)
THESIS_LENGTH_SCALE = 1000.0


def position_rows(
    c: Configuration, finger: int, target: FloatArray, scale: float = THESIS_LENGTH_SCALE
) -> tuple[FloatArray, FloatArray]:
    """``(e_ip, J_ip) = (s (p_id - p_i), s J_p,i)`` (4.16)."""
    e = scale * (np.asarray(target) - c.positions[finger])
    return np.asarray(e), np.asarray(scale * c.position_jacobians[finger])


def normal_rows(c: Configuration, finger: int, target: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``(e_io, J_w,i)`` (4.16)-(4.17), three rows."""
    e = thesis_normal_error(c.normals[finger], target)
    return e, np.asarray(c.angular_jacobians[finger])


def stacked_rows(
    problem: IKProblem, c: Configuration, scale: float = THESIS_LENGTH_SCALE
) -> tuple[FloatArray, FloatArray]:
    """Every finger's position and normal rows stacked, finger by finger (``6F`` rows):
    ``[e_1p; e_1o; e_2p; e_2o; ...]`` and the matching Jacobian (Original DLS and EDLM)."""
    t = problem.targets
    es, Js = [], []
    for i in range(t.n_fingers):
        for e, J in (position_rows(c, i, t.points[i], scale), normal_rows(c, i, t.normals[i])):
            es.append(e)
            Js.append(J)
    return np.concatenate(es), np.vstack(Js)


def palm_rows(c: Configuration, task: PalmOrientationTask) -> tuple[FloatArray, FloatArray]:
    """``(-log(R_d^T R), Jlog3(R_d^T R) R^T J_w,palm)`` (angle-axis form of (4.15))."""
    return -task.error(c), task.jacobian(c)


def palm_direction_rows(
    c: Configuration, axis: FloatArray, desired: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """A palm direction task in the thesis' form (5.2): the palm-frame unit ``axis``, turned into
    the base frame, onto the unit direction ``desired``.

    ``e = phi (n_c x n_d) / ||n_c x n_d||`` with ``n_c = R_palm axis`` and ``n_d = desired``
    (:func:`armhand.ik.tasks.thesis_normal_error`), ``J = J_w,palm`` (the palm's angular rows):
    ``J dq = e`` turns ``n_c`` by ``e`` towards ``n_d``, as :func:`normal_rows` does for a
    fingertip normal. Chapter 5's ``hp_o`` (Alg. 5.3): the palm along the object's major axis.
    """
    n_c = c.palm_pose[:3, :3] @ np.asarray(axis, dtype=float)
    return thesis_normal_error(n_c, desired), np.asarray(c.palm_jacobian[3:])


#: how the desired palm orientation is estimated (:func:`palm_task`)
PALM_ESTIMATES = ("base_points", "fingertips", "none")


def finger_base_points(c: Configuration) -> FloatArray:
    """``(F, 3)`` each finger's base point (Fig. 4.5(a)): the origin of the first joint on the
    kinematic path from the palm to its tip.

    The path is walked in the model (tip frame's joint, then its parents, up to the joint that
    carries the palm frame), not read from :attr:`Finger.joints`: on the Barrett hand fingers 2
    and 3 share the spread ``ab`` as their first *actuated* joint, while finger 3's own knuckle
    (the mimic joint ``ab_f3``, Table B.4) sits on the other side of the palm. Using ``ab`` for
    both made the base points collinear and (4.13)-(4.14) undefined, which silently removed the
    palm orientation task from HIK-ArmHand and IK-TFCC.
    """
    m = c.model
    palm_joint = int(m.frames[int(m.getFrameId(c.robot.palm_frame))].parentJoint)
    out = []
    for f in c.robot.fingers:
        j = int(m.frames[int(m.getFrameId(f.tip_frame))].parentJoint)
        while int(m.parents[j]) != palm_joint:
            if j == 0:
                raise InputError("robot", f"{f.name}'s tip does not hang below the palm frame")
            j = int(m.parents[j])
        out.append(np.asarray(c.data.oMi[j].translation, dtype=float))
    return np.array(out)


def palm_task(
    problem: IKProblem, c0: Configuration, estimate: str = "base_points"
) -> PalmOrientationTask | None:
    """The palm orientation task, its target estimated by (4.13)-(4.14) from the desired
    contact points "as the reflection of the fingers' base points" (Section 4.4.1).

    ``R_est(points)`` is the frame of Fig. 4.5(a) built from three points. The model's palm
    frame need not have Fig. 4.5's axes; the fixed offset between them is measured at ``c0``:

    * ``"base_points"`` (the thesis' reading): ``R_d = R_est(p_d) R_est(b(q0))^T R_palm(q0)``
      with ``b`` the finger base points, so that ``R_est(p_d)`` stands for the desired palm
      frame of Fig. 4.5 exactly as the thesis assumes (the contact triangle parallel to the
      base triangle);
    * ``"fingertips"``: :meth:`PalmOrientationTask.from_contacts` (``R_est(p(q0))`` in place of
      ``R_est(b(q0))``: exact when the target's hand posture is ``q0``'s);
    * ``"none"``: no palm task.

    Returns ``None`` for ``"none"`` or when the points are collinear (no palm plane).
    """
    if estimate not in PALM_ESTIMATES:
        raise InputError(
            "options.palm_estimate", f"expected one of {PALM_ESTIMATES}, got {estimate!r}"
        )
    if estimate == "none":
        return None
    try:
        if estimate == "fingertips":
            return PalmOrientationTask.from_contacts(problem.targets.points, c0)
        R_t = estimate_palm_rotation(problem.targets.points, "targets.points")
        R_b = estimate_palm_rotation(finger_base_points(c0), "finger base points")
        return PalmOrientationTask(R_t @ R_b.T @ c0.palm_pose[:3, :3])
    except InputError:
        return None


def within_tolerance(problem: IKProblem, c: Configuration, fingers: range | list[int]) -> bool:
    """The thesis' termination test over ``fingers`` (module docstring)."""
    P, N = c.positions, c.normals
    t = problem.targets
    for i in fingers:
        if float(np.linalg.norm(t.points[i] - P[i])) > problem.tol_position:
            return False
        if float(np.linalg.norm(thesis_normal_error(N[i], t.normals[i]))) > problem.tol_normal:
            return False
    return True


class Budget:
    """The iteration and time caps of one run (module docstring)."""

    def __init__(self, problem: IKProblem, max_iterations: int) -> None:
        self.problem = problem
        self.cap = int(min(max_iterations, problem.max_iterations))
        self.iterations = 0

    def exhausted(self) -> str:
        """``"max_iterations"``/``"max_time"`` once a cap is reached, else ``""``."""
        if self.iterations >= self.cap:
            return MAX_ITERATIONS
        if time.perf_counter() >= self.problem.deadline:
            return MAX_TIME
        return ""

    def tick(self) -> None:
        """Count one linearisation."""
        self.iterations += 1


def parse_settings(problem: IKProblem, cls: type[S], method: str) -> S:
    """``cls(**problem.options)``, naming unknown options."""
    opts = dict(problem.options or {})
    known = {f.name for f in fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(opts) - known)
    if unknown:
        raise InputError(
            "options", f"unknown {method} option(s) {unknown}; expected {sorted(known)}"
        )
    return cls(**opts)


class Tracer:
    """Records each phase's configurations when ``problem.trace`` is set."""

    def __init__(self, problem: IKProblem) -> None:
        self.on = bool(problem.trace)
        self.phases: list[PhaseTrace] = []
        self._name = ""
        self._q: list[FloatArray] = []
        self._v: list[float] = []

    def start(self, name: str, c: Configuration) -> None:
        """Close the current phase and open ``name`` at ``c``."""
        self.close()
        self._name = name
        self.add(c)

    def add(self, c: Configuration) -> None:
        """Record ``c`` in the open phase."""
        if self.on and self._name:
            self._q.append(c.physical_q)
            self._v.append(c.virtual_angle)

    def close(self) -> None:
        """Close the open phase."""
        if self.on and self._name and self._q:
            self.phases.append(PhaseTrace(self._name, np.array(self._q), np.array(self._v)))
        self._name, self._q, self._v = "", [], []


def iterate(
    problem: IKProblem,
    c: Configuration,
    fingers: range | list[int],
    budget: Budget,
    step: Callable[[Configuration], FloatArray],
    tracer: Tracer | None = None,
) -> str:
    """The thesis' iteration, in place on ``c``: until every finger of ``fingers`` is within
    tolerance (:func:`within_tolerance`: ``"converged"``) or a cap of ``budget`` is reached
    (its status), move ``c`` by ``step(c)`` (a joint step), count it, and record it."""
    while True:
        if within_tolerance(problem, c, fingers):
            return CONVERGED
        spent = budget.exhausted()
        if spent:
            return spent
        c.update(c.integrate(step(c)))
        budget.tick()
        if tracer is not None:
            tracer.add(c)


def finish(
    problem: IKProblem,
    method: str,
    q: FloatArray,
    virtual_angle: float,
    status: str,
    budget: Budget,
    tracer: Tracer,
    reason: str = "",
) -> IKResult:
    """The :class:`IKResult` at physical ``q`` (limits reported, not required)."""
    tracer.close()
    return problem.result(
        method, q, virtual_angle, status, budget.iterations, 0, tuple(tracer.phases), reason,
        require_limits=False,
    )  # fmt: skip


def stacked_run(
    problem: IKProblem,
    method: str,
    max_iterations: int,
    length_scale: float,
    solve: Callable[[FloatArray, FloatArray], FloatArray],
) -> IKResult:
    """A one-phase run on every finger's task at once (Original DLS, EDLM), from
    ``problem.q0``: each step is ``solve(J, e)`` on :func:`stacked_rows` (positions scaled by
    ``length_scale``), until every finger is within tolerance or a cap of the run's
    :class:`Budget` (``max_iterations``, the problem's caps) is reached; the phase is traced
    as ``method`` and the result is :func:`finish`'s."""
    from robots.configuration import Configuration

    c = Configuration(problem.robot, problem.q0)
    budget, tracer = Budget(problem, max_iterations), Tracer(problem)
    tracer.start(method, c)

    def step(c: Configuration) -> FloatArray:
        e, J = stacked_rows(problem, c, length_scale)
        return solve(J, e)

    status = iterate(problem, c, range(problem.targets.n_fingers), budget, step, tracer)
    return finish(problem, method, c.q, 0.0, status, budget, tracer)


# ------------------------------------------------------------------ Table 4.2's protocol
#: Barrett joint names of each finger's (proximal, distal) flexion and the shared spread
_BARRETT_FLEXION = (("f11", "f12"), ("f22", "f23"), ("f32", "f33"))
_BARRETT_SPREAD = "ab"
#: the BH8-282's distal/proximal coupling ratio used to close a finger (erratum 6)
BARRETT_DISTAL_RATIO = 1.0 / 3.0
#: Coulomb friction of the acceptance test (Table 5.1's mu)
PROTOCOL_MU = 0.5


def thesis_hand_configurations(robot: ArmHand, n_hands: int = 12, seed: int = 0) -> FloatArray:
    """``(n_hands, 7)`` Barrett hand configurations standing in for Fig. 4.8's grasps
    (Section 4.7 step 2: "the hand configurations for grasping 12 different objects").

    The thesis shows its 12 grasps only as pictures, so they are drawn (seeded) as grasps the
    real hand makes: the Barrett closes every finger with one motor command, the distal joint
    following the proximal one at the fixed ratio :data:`BARRETT_DISTAL_RATIO`, so each grasp
    is a spread ``ab ~ U(0, pi/2)`` (from the fingers parallel, opposing the thumb, to the
    T-shape) and one proximal angle ``theta ~ U(0, 2.44)`` shared by the three fingers, kept
    only when it grasps: every fingertip lies in front of the palm (positive palm ``z``) and
    the three contacts with their push directions are force closure with hard fingers and
    ``mu =`` :data:`PROTOCOL_MU` (:func:`quality.force_closure.is_force_closure`, the planner's
    QT.2). Accepted grasps have ``theta`` within about 0.75-1.55 rad.

    This matters: with equal flexions the contact triangle is parallel to the palm's base
    triangle, so the desired palm orientation (4.13)-(4.14) estimated from the contacts is the
    palm's true orientation, the premise of the Thumb-Reaching phase (Section 4.4.1). Hand
    configurations drawn uniformly within the limits instead give a median estimate error of
    47 degrees (measured, 600 draws), and IK-TFCC fails on most of them. The rates are this
    sensitive even to small asymmetries: each finger's proximal angle moved by U(-0.15, 0.15)
    rad (estimate errors 0.3-11 degrees) took IK-TFCC from 51/60 to 26/60 and HIK-ArmHand from
    54/60 to 24/60 (12 hands x 5 arms, seed 1, 2000 iterations): the closed chain's palm
    rotation (4.25)-(4.28) comes from the other fingers' normal errors, which Step 1 (4.20)
    has already zeroed, so a misestimated palm orientation is hardly corrected.

    Raises:
        InputError: ``robot`` is not the thesis' KUKA-Barrett system, or ``n_hands < 1``.
    """
    from quality.force_closure import is_force_closure
    from quality.grasp import Grasp

    names = list(robot.joint_names)
    needed = {_BARRETT_SPREAD, *(j for pair in _BARRETT_FLEXION for j in pair)}
    if robot.nq != 14 or not needed <= set(names):
        raise InputError(
            "robot", f"Table 4.2's protocol is defined for kuka_barrett, got {robot.name}"
        )
    if int(n_hands) < 1:
        raise InputError("n_hands", f"expected a positive count, got {n_hands}")
    col = {n: i for i, n in enumerate(names)}
    lo, hi = robot.lower, robot.upper
    rng = np.random.default_rng(seed)
    q = np.asarray(robot.q_home, dtype=float).copy()
    hands: list[FloatArray] = []
    while len(hands) < int(n_hands):
        spread = rng.uniform(0.0, np.pi / 2)
        theta = rng.uniform(lo[col["f11"]], hi[col["f11"]])
        q[col[_BARRETT_SPREAD]] = spread
        for prox, dist in _BARRETT_FLEXION:
            q[col[prox]] = theta
            q[col[dist]] = min(BARRETT_DISTAL_RATIO * theta, hi[col[dist]])
        fk = robot.forward_kinematics(q)
        local = (fk.positions - fk.palm[:3, 3]) @ fk.palm[:3, :3]
        if np.all(local[:, 2] > 0) and is_force_closure(
            Grasp(fk.positions, fk.normals, mu=PROTOCOL_MU, contact="hard")
        ):
            hands.append(q[7:].copy())
    return np.array(hands)


def thesis_protocol_configurations(
    robot: ArmHand, n_hands: int = 12, n_arms: int = 100, seed: int = 0
) -> FloatArray:
    """``(n_hands * n_arms, 14)`` configurations of Table 4.2's protocol (Section 4.7 steps
    2-3), hand by hand: :func:`thesis_hand_configurations`, then for each hand ``n_arms`` arm
    configurations drawn uniformly within the arm's joint limits (one seeded generator, the
    hands' seed ``seed``, the arms' ``seed + 1``)."""
    if int(n_arms) < 1:
        raise InputError("n_arms", f"expected a positive count, got {n_arms}")
    hands = thesis_hand_configurations(robot, n_hands, seed)
    rng = np.random.default_rng(seed + 1)
    lo, hi = robot.lower[:7], robot.upper[:7]
    out = np.empty((len(hands) * int(n_arms), robot.nq))
    for k, h in enumerate(hands):
        for j in range(int(n_arms)):
            out[k * int(n_arms) + j] = np.concatenate([rng.uniform(lo, hi), h])
    return out


def thesis_protocol_targets(
    robot: ArmHand, n_hands: int = 12, n_arms: int = 100, seed: int = 0
) -> list[GraspTarget]:
    """Table 4.2's targets (Section 4.7 step 4): the forward kinematics of
    :func:`thesis_protocol_configurations` (contact points and push directions), hand by hand.
    Solve each from ``robot.q_home`` (step 1's fixed start) with 5 mm / 0.0524 rad."""
    qs = thesis_protocol_configurations(robot, n_hands, n_arms, seed)
    return [GraspTarget.from_configuration(robot, q) for q in qs]
