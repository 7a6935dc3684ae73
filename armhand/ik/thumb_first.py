r"""The ``qp`` method: the Thumb-First strategy and the arm-thumb closed chain as strict
lexicographic hierarchies of QPs (:class:`armhand.ik.hierarchy.Hierarchy`), one per iteration.

Each iteration linearises the tasks at ``q`` (:mod:`armhand.ik.tasks`), solves the stack for
the step ``dq`` under the limits (joint boxes intersected with a per-joint trust radius, and
the distance rows ``d + J_d dq >= d_min + margin`` of :mod:`armhand.ik.limits`) and moves to
``q + dq``: a Gauss-Newton step on the lexicographic problem, where level ``k`` minimises its
own linearised error while every higher level stays at its optimum. Box-only steps are exact
active sets (:meth:`Hierarchy.solve_box`, compiled, no QP solver, bit-reproducible); ProxSuite
runs only when a distance row binds. The trust radius adapts (doubling after full steps,
shrinking to the accepted length after a backtracking line search on the phase's errors).

**Phase 1, Thumb-First** (Alg. 4.1 with HIK-ArmHand's priorities, Table 4.1), physical model:

    1. thumb position (4.16)      2. thumb normal (4.16)-(4.17), two rows
    3. palm orientation, estimated from the contacts (4.13)-(4.14)
    4. posture (stay near the phase's start)

until the thumb is within ``phase1_fraction`` of the tolerances (or a cap).

**Phase 2, closed chain** (Section 4.6; Fig. 4.2), virtual model (the revolute joint about the
thumb's contact normal unlocked, starting at 0):

    1. the thumb contact's full pose held (:class:`ClosedChainContactTask`; the virtual joint
       free, so the thumb tip may turn about the normal: its functional redundancy)
    2. the other fingers' positions and normals, one level (normal rows weighted by
       ``tol_position / tol_normal``, so each error counts in units of its tolerance)
    3. posture

The held pose is the one reached in phase 1, its point moved onto the thumb's target and its
normal turned onto the target normal by the smallest rotation (so that a thumb within
tolerance is also driven to its exact target). Everything below level 1 moves the arm-thumb
closed chain and the other fingers only along motions that keep the thumb contact where it is:
IK-TFCC's "palm as the end effector of the closed chain" with the palm's motion (4.25)-(4.30)
left implicit, since the other fingers' own tasks act on the chain directly.

An attempt ends ``converged`` (every finger within tolerance, every joint within its limits,
every robot-obstacle distance and, with an environment, every active self-collision pair's
distance >= ``d_min`` by coal; the self pairs are also distance rows with the ``self_collision``
option), ``local_minimum`` (the worst normalised error
``max_i max(e_p,i / tol_p, e_n,i / tol_n)`` has not dropped by 1 % in ``stall_iterations``
iterations), ``max_iterations`` or ``max_time``; the solve restarts from random
configurations within the limits (a generator seeded by ``seed``) while attempts and time are
left.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.frames import rotation_about
from armhand.core.status import CONVERGED, INFEASIBLE, LOCAL_MINIMUM, MAX_ITERATIONS, MAX_TIME
from armhand.core.validation import as_choice
from armhand.ik.hierarchy import BACKENDS, Hierarchy, Level, LevelQP
from armhand.ik.limits import DistanceLimits
from armhand.ik.problem import IKProblem, register_method
from armhand.ik.result import IKResult, PhaseTrace
from armhand.ik.targets import GraspTarget, as_target
from armhand.ik.tasks import (
    ClosedChainContactTask,
    ContactNormalTask,
    FingertipPositionTask,
    PadCentreTask,
    PadConeTask,
    PalmOrientationTask,
    PostureTask,
    Task,
    estimate_palm_rotation,
    normal_angle,
    normal_angles,
)

if TYPE_CHECKING:
    from robots.arm_hand import ArmHand
    from robots.configuration import Configuration
    from robots.environment import Environment

__all__ = ["QPSettings", "solve_qp", "Attempt", "build_problem"]


@dataclass(frozen=True)
class QPSettings:
    """Settings of the ``qp`` method (``IKProblem.options`` entries override them by name).

    Attributes:
        max_step: the initial trust radius: cap on each joint's step per iteration (rad).
        max_step_limit: the largest trust radius the line search may grow it to (rad).
        min_step: the smallest trust radius it may shrink it to (rad).
        line_search_steps: trials of the backtracking line search per iteration.
        phase1_fraction: phase 1 ends once the thumb is within this fraction of the tolerances.
        phase1_max_iterations: cap on phase 1's iterations (of ``max_iterations``).
        stall_iterations: an attempt stalls after this many iterations without 1 % progress.
        hold_fraction: in phase 2 the thumb is kept within this fraction of its tolerances:
            a step that moves it farther is followed by closed-chain-only corrections.
        hold_corrections: cap on those corrections per step.
        posture_weight: row weight of the posture level (it only uses what is left).
        margin: added to ``d_min`` in the linearised distance rows (m).
        activation_distance: pairs farther apart do not constrain a step (m).
        damping: the hierarchy's Tikhonov weight on the step (each level's damped least
            squares: singular values well below ``sqrt(damping)`` are damped).
        qp_backend: who solves the step's QPs where a row binds: ``"active_set"``, the
            compiled dual active set (exact; ProxSuite where it fails), or ``"proxsuite"``
            (ProxSuite polished onto its face, Clarabel where it stops short; the solver
            before issue 23, 5-8x slower in the planner's IK: ``armhand bench profile``).
        qp_eps: ProxSuite's absolute tolerance where a step needs the QPs.
        qp_inner_iterations: ProxSuite's cap on its inner iterations per iteration
            (:class:`armhand.ik.hierarchy.Hierarchy`'s ``max_qp_inner_iterations``; its own
            1500 let single infeasible levels run for seconds, past the time budget).
        self_collision: with an environment, the robot's active self-collision pairs are
            distance rows too (:class:`armhand.ik.limits.DistanceLimits`). Off by default: on
            60 FK targets whose own configurations are collision-free (table and self), with
            a table, rows off solved 100 % (median 16 ms, p95 95 ms), rows on 92 % (median
            46 ms, p95 1.06 s; the rows' extra QP levels turn infeasible in the higher levels'
            null space and the attempts run out of time). Off, an attempt still converges
            only with every self pair >= ``self_d_min`` (else it stalls and the solve
            restarts), and the result's success check requires them either way. ``"arm"``:
            only the pairs of two arm-carried bodies (:func:`armhand.ik.limits.arm_pairs`)
            are rows, the fingers' pairs a check; ``"wrist"``: only those with one body on
            the palm's joint (the KUKA's link 5 against the palm); ``"fingers"``: only those
            of two fingers but the thumb (:func:`armhand.ik.limits.finger_pairs`).
    """

    max_step: float = 0.3
    max_step_limit: float = 1.0
    min_step: float = 0.02
    line_search_steps: int = 4
    phase1_fraction: float = 0.5
    phase1_max_iterations: int = 40
    stall_iterations: int = 5
    hold_fraction: float = 0.5
    hold_corrections: int = 4
    posture_weight: float = 0.1
    margin: float = 0.002
    activation_distance: float = 0.05
    damping: float = 1e-4
    qp_eps: float = 1e-7
    qp_inner_iterations: int = 100
    qp_backend: str = "active_set"
    self_collision: bool | str = False


@dataclass
class Attempt:
    """What one attempt reached."""

    q: FloatArray
    virtual_angle: float
    status: str
    iterations: int
    score: float
    trace: list[PhaseTrace]


def _errors(problem: IKProblem, c: Configuration, fingers: slice) -> tuple[float, float]:
    """The phase's score ``max_i max(e_p,i / tol_p, e_n,i / tol_n)`` over ``fingers`` (<= 1:
    within tolerance) and merit ``sum_i (e_p,i / tol_p)^2 + (e_n,i / tol_n)^2`` (the angle by
    (4.17), :func:`armhand.ik.tasks.normal_angles`; with pad contacts, the pad centres'
    errors and the angles beyond the cone, :class:`armhand.ik.contact.PadContact`)."""
    t = problem.targets
    pad = problem.pad
    P, N = c.positions[fingers], c.normals[fingers]
    Pt, Nt = t.points[fingers], t.normals[fingers]
    cone = 0.0
    if pad is not None:
        r = pad.radii[fingers][:, None]
        P, Pt, cone = P - r * N, Pt - r * Nt, pad.cone
    score, merit = _score_merit(P, N, Pt, Nt, problem.tol_position, problem.tol_normal, cone)
    return float(score), float(merit)


@njit(cache=True)
def _score_merit(P, N, Pt, Nt, tol_p, tol_n, cone):  # type: ignore[no-untyped-def]
    ang = normal_angles(N, Nt)
    score = 0.0
    merit = 0.0
    for i in range(P.shape[0]):
        d = 0.0
        for j in range(3):
            d += (P[i, j] - Pt[i, j]) ** 2
        ep = np.sqrt(d) / tol_p
        en = max(ang[i] - cone, 0.0) / tol_n
        score = max(score, ep, en)
        merit += ep * ep + en * en
    return score, merit


def _score(problem: IKProblem, c: Configuration, fingers: slice) -> float:
    """The score of :func:`_errors`."""
    return _errors(problem, c, fingers)[0]


#: the thumb alone, every finger (the fingers a phase's errors cover)
THUMB, ALL = slice(0, 1), slice(None)


class _Stepper:
    """Runs one phase: the hierarchy of ``tasks`` under the limits, iterated."""

    def __init__(
        self,
        problem: IKProblem,
        settings: QPSettings,
        model: Any,
        distances: DistanceLimits | None,
    ) -> None:
        self.problem = problem
        self.settings = settings
        n = int(model.nv)
        self.hierarchy = Hierarchy(
            n,
            damping=settings.damping,
            eps_abs=settings.qp_eps,
            max_qp_iterations=200,
            max_qp_inner_iterations=settings.qp_inner_iterations,
            backend=settings.qp_backend,
        )
        self.q_lo: FloatArray = np.asarray(model.lowerPositionLimit, dtype=np.float64)
        self.q_hi: FloatArray = np.asarray(model.upperPositionLimit, dtype=np.float64)
        self.qp_steps = 0
        self.distances = distances

    def direction(
        self, c: Configuration, tasks: list[list[Task]], radius: float
    ) -> tuple[FloatArray, bool]:
        """The lexicographic step of ``tasks`` at ``c`` under the limits and the trust radius,
        and whether the line search may shorten it.

        The box is the joint limits intersected with ``[-radius, radius]`` per joint (the
        trust region). Without active distance rows the stack is the box-only active set
        (:meth:`Hierarchy.solve_box`, compiled, no QP); ``0`` is feasible and the box convex,
        so every ``t x``, ``0 <= t <= 1``, stays within the limits. With active distance rows
        (a pair within ``activation_distance``, by the environment's broad phase) the stack
        with the rows (:meth:`Hierarchy.solve`: the box alone first, ProxSuite only when a
        row binds); that step is taken whole (a row's bound need not hold at ``0`` once
        inside ``margin``, so a shortened step could break it).
        """
        A, b, starts, lower, upper = self.stack(c, tasks, radius)
        rows = self.active_rows(c)
        if rows is None:
            return self.hierarchy.box_stack_arrays(A, b, starts, lower, upper), True
        self.qp_steps += 1
        step = self.hierarchy.solve(_levels(A, b, starts), lower, upper, *rows)
        return step.x, False

    def active_rows(self, c: Configuration) -> tuple[FloatArray, FloatArray, FloatArray] | None:
        """The active distance rows ``l <= C x <= u`` at ``c`` as ``(C, l, u)`` (``None``: no
        environment, or no pair within ``activation_distance``)."""
        rows = None if self.distances is None else self.distances.rows(c)
        if rows is None or not np.any(rows.active):
            return None
        act = rows.active
        return rows.C[act], rows.lower[act], rows.upper[act]

    def stack(
        self, c: Configuration, tasks: list[list[Task]], radius: float
    ) -> tuple[FloatArray, FloatArray, NDArray[np.int64], FloatArray, FloatArray]:
        """The step's stacked task rows ``A``, ``b`` at ``c``, each group's first row (and the
        total), and the box: the joint limits intersected with ``[-radius, radius]``."""
        parts = [t.rows(c) for group in tasks for t in group]
        A = np.concatenate([p[0] for p in parts])
        b = np.concatenate([p[1] for p in parts])
        starts = self._starts(tasks, parts)
        q = c.q
        lower = np.maximum(np.minimum(self.q_lo - q, 0.0), -radius)
        upper = np.minimum(np.maximum(self.q_hi - q, 0.0), radius)
        return A, b, starts, lower, upper

    @staticmethod
    def _starts(
        tasks: list[list[Task]], parts: list[tuple[FloatArray, FloatArray]]
    ) -> NDArray[np.int64]:
        """First row of each group (and the total) in the stacked ``A``."""
        starts = np.zeros(len(tasks) + 1, dtype=np.int64)
        k = 0
        for g, group in enumerate(tasks):
            starts[g + 1] = starts[g] + sum(p[0].shape[0] for p in parts[k : k + len(group)])
            k += len(group)
        return starts

    def move(self, c: Configuration, x: FloatArray, q: FloatArray | None = None) -> None:
        """``c <- q + x`` (``q`` default ``c.q``), landing exactly inside the limits (QPs meet
        bounds to ~1e-7)."""
        q = c.q if q is None else q
        c.update(np.clip(q + x, np.minimum(q, self.q_lo), np.maximum(q, self.q_hi)))

    def distances_ok(self, c: Configuration) -> bool:
        """Every checked pair (the environment's, and the robot's own self-collision pairs
        whether or not they are rows) at least ``d_min`` apart, by coal."""
        d = self.distances
        return d is None or (d.satisfied(c) and (d.self_collision or d.self_satisfied(c)))


def _levels(A: FloatArray, b: FloatArray, starts: NDArray[np.int64]) -> list[Level]:
    """The hierarchy's levels: rows ``starts[k]:starts[k+1]`` of the stacked ``A``, ``b``."""
    return [Level(A[i:j], b[i:j]) for i, j in zip(starts[:-1], starts[1:])]


def _run_phase(
    problem: IKProblem,
    stepper: _Stepper,
    c: Configuration,
    tasks: list[list[Task]],
    fingers: slice,
    target: float,
    cap: int,
    name: str,
    attempt: int,
    hold: list[Task] | None = None,
) -> tuple[str, int, PhaseTrace | None]:
    """Iterate one phase until ``_score(fingers) <= target`` and the distances hold.

    Each iteration: the lexicographic step ``x`` within the trust radius ``r``
    (:meth:`_Stepper.direction`: every joint's step in ``[-r, r]``), then a backtracking line
    search on the phase's merit ``sum_i (e_p,i / tol_p)^2 + (e_n,i / tol_n)^2`` (the errors
    in units of their tolerances): the step is halved until the merit drops (at most
    ``line_search_steps`` times; the last trial is taken anyway). A whole step that used the
    radius doubles ``r`` (up to ``max_step_limit``); a shortened one sets ``r`` to the
    accepted length (at least ``min_step``): the adaptive step length of a trust-region
    Gauss-Newton method on the max-norm (Levenberg-Marquardt's idea, with the hierarchy's
    fixed small damping).
    With ``hold``, each step is followed by steps of ``hold`` alone until the thumb is back
    within ``hold_fraction`` of its tolerances (at most ``hold_corrections``).

    Stall: ``local_minimum`` once the score has not dropped by 1 % in ``stall_iterations``
    iterations, or a step has shrunk below ``1e-9`` rad.
    """
    s = stepper.settings
    trace_q = [c.physical_q] if problem.trace else []
    trace_v = [c.virtual_angle] if problem.trace else []
    best, best_at = np.inf, 0
    status = MAX_ITERATIONS
    radius = s.max_step
    k = 0
    score, merit = _errors(problem, c, fingers)
    watch = problem.callback
    if watch is not None:
        watch(c, name)
    while True:
        if score <= target and stepper.distances_ok(c):
            status = CONVERGED
            break
        if score < 0.99 * best:
            best, best_at = score, k
        elif k - best_at >= s.stall_iterations:
            status = LOCAL_MINIMUM
            break
        if k >= cap:
            status = MAX_ITERATIONS
            break
        if problem.out_of_time():
            status = MAX_TIME
            break
        x, scalable = stepper.direction(c, tasks, radius)
        biggest = float(np.max(np.abs(x), initial=0.0))
        if biggest <= 1e-9:
            status = LOCAL_MINIMUM
            break
        if scalable:
            score, merit, radius = _line_search(
                problem, stepper, c, x, biggest, fingers, merit, radius
            )
        else:
            stepper.move(c, x)
            score, merit = _errors(problem, c, fingers)
        k += 1
        if hold is not None:  # project back onto the held contact (Newton on level 1 alone)
            corrections = _hold_thumb(problem, stepper, c, hold)
            k += corrections
            if corrections:
                score, merit = _errors(problem, c, fingers)
        if problem.trace:
            trace_q.append(c.physical_q)
            trace_v.append(c.virtual_angle)
        if watch is not None:
            watch(c, name)
    tr = PhaseTrace(name, np.array(trace_q), np.array(trace_v), attempt) if problem.trace else None
    return status, k, tr


def _line_search(
    problem: IKProblem, stepper: _Stepper, c: Configuration, x: FloatArray, biggest: float,
    fingers: slice, merit: float, radius: float,
) -> tuple[float, float, float]:  # fmt: skip
    """The backtracking line search of :func:`_run_phase` along ``x`` from ``c`` (moved to the
    accepted point): the step halved until the merit drops, at most ``line_search_steps``
    times; returns the new score, merit and trust radius."""
    s = stepper.settings
    q = c.q
    t = 1.0
    for trial in range(s.line_search_steps + 1):
        stepper.move(c, t * x, q)
        score_t, merit_t = _errors(problem, c, fingers)
        if merit_t < merit or trial == s.line_search_steps:
            break
        t *= 0.5
    radius = (
        min(2.0 * radius, s.max_step_limit)
        if t == 1.0 and biggest >= 0.99 * radius
        else max(t * biggest, s.min_step)
        if t < 1.0
        else radius
    )
    return score_t, merit_t, radius


def _hold_thumb(problem: IKProblem, stepper: _Stepper, c: Configuration, hold: list[Task]) -> int:
    """Steps of ``hold`` alone until the thumb is back within ``hold_fraction`` of its
    tolerances (at most ``hold_corrections``); the number taken."""
    s = stepper.settings
    n = 0
    for _ in range(s.hold_corrections):
        if _score(problem, c, THUMB) <= s.hold_fraction:
            break
        xh, _ = stepper.direction(c, [hold], s.max_step)
        if float(np.max(np.abs(xh), initial=0.0)) <= 1e-12:
            break
        stepper.move(c, xh)
        n += 1
    return n


def _contact_target(
    c: Configuration, point: FloatArray, normal: FloatArray, problem: IKProblem
) -> FloatArray:
    """The contact frame's pose for the phase-2 hold. Point contacts: its point moved onto
    ``point`` and its normal turned onto ``normal`` by the smallest rotation. Pad contacts: its
    normal turned by the smallest rotation into the pad cone about ``normal`` (not at all when
    already inside), its point placed so that the pad's centre is on ``point - r normal``."""
    T = c.frame_pose(c.robot.contact_frame)
    n = c.normals[0]
    axis = np.cross(n, normal)
    angle = normal_angle(n, normal)
    pad = problem.pad
    turn = angle if pad is None else max(angle - pad.cone, 0.0)
    R = rotation_about(axis, turn) if np.linalg.norm(axis) > 1e-12 and turn > 0 else np.eye(3)
    out = T.copy()
    out[:3, :3] = R @ T[:3, :3]
    if pad is None:
        out[:3, 3] = point
    else:
        r = float(pad.radii[0])
        out[:3, 3] = point - r * normal + r * (R @ n)
    return out


@dataclass
class _Solve:
    """What every attempt of one solve shares: the target tasks (built once: they depend on
    the targets alone), the estimated palm plane of the targets, one configuration per model
    (updated in place from each attempt's start) and one stepper per model."""

    positions: list[Task]
    normals: list[Task]
    palm_rotation: FloatArray | None
    physical: Configuration
    virtual: Configuration
    steppers: tuple[_Stepper, _Stepper]

    @classmethod
    def build(cls, problem: IKProblem, steppers: tuple[_Stepper, _Stepper]) -> _Solve:
        robot, t = problem.robot, problem.targets
        w_n = problem.tol_position / problem.tol_normal  # errors in units of their tolerances
        F = len(robot.fingers)
        positions: list[Task]
        normals: list[Task]
        pad = problem.pad
        if pad is None:  # point contacts, (4.16)-(4.17)
            positions = [FingertipPositionTask(i, t.points[i]) for i in range(F)]
            normals = [ContactNormalTask(i, t.normals[i], weight=w_n) for i in range(F)]
        else:  # rolling pad contacts (armhand.ik.contact)
            centres = pad.target_centres(t)
            positions = [PadCentreTask(i, centres[i], pad.radii[i]) for i in range(F)]
            normals = [PadConeTask(i, t.normals[i], pad.cone, weight=w_n) for i in range(F)]
        try:
            palm_rotation: FloatArray | None = estimate_palm_rotation(t.points, "targets.points")
        except InputError:  # collinear contacts: no palm plane to aim at
            palm_rotation = None
        c, cv = _configurations(robot)
        return cls(positions, normals, palm_rotation, c, cv, steppers)


def _configurations(robot: ArmHand) -> tuple[Configuration, Configuration]:
    """A physical and a virtual :class:`Configuration` of ``robot`` for this thread's solves
    (:func:`robots.configuration.scratch`, slot ``"qp"``), reused from one solve to the next
    (each attempt moves them to its own start; creating Pinocchio's ``Data`` costs ~50 us
    each). A solve never keeps them: results copy ``q``."""
    from robots.configuration import scratch

    return scratch(robot, False, "qp"), scratch(robot, True, "qp")


def _thumb_first_tasks(
    settings: QPSettings, q_start: FloatArray, shared: _Solve, c: Configuration
) -> list[list[Task]]:
    """Phase 1's levels from ``q_start`` (``c`` there): thumb position, thumb normal, the palm
    (where the targets and ``c``'s fingertips span a plane), posture."""
    palm: list[Task] = []
    if shared.palm_rotation is not None:
        try:
            palm = [PalmOrientationTask.from_estimate(shared.palm_rotation, c)]
        except InputError:  # the start's fingertips collinear: no reference palm plane
            palm = []
    phase1: list[list[Task]] = [[shared.positions[0]], [shared.normals[0]]]
    if palm:
        phase1.append(palm)
    phase1.append([PostureTask(q_start, weight=settings.posture_weight)])
    return phase1


def run_attempt(
    problem: IKProblem,
    settings: QPSettings,
    q_start: FloatArray,
    attempt: int,
    shared: _Solve,
) -> Attempt:
    """Phase 1 then phase 2 from ``q_start`` (module docstring)."""
    robot = problem.robot
    F = len(robot.fingers)
    c = shared.physical
    c.update(q_start)
    phase1 = _thumb_first_tasks(settings, q_start, shared, c)
    traces: list[PhaseTrace] = []
    cap1 = min(settings.phase1_max_iterations, problem.max_iterations)
    st1, k1, tr1 = _run_phase(
        problem, shared.steppers[0], c, phase1, THUMB, settings.phase1_fraction, cap1,
        "thumb_first", attempt,
    )  # fmt: skip
    if tr1 is not None:
        traces.append(tr1)
    if st1 == MAX_TIME:
        return Attempt(c.physical_q, 0.0, st1, k1, _score(problem, c, ALL), traces)
    q1 = c.physical_q
    cv = shared.virtual
    cv.update(robot.to_virtual(q1, 0.0))
    t = problem.targets
    others = list(range(1, F))
    phase2: list[list[Task]] = [
        [ClosedChainContactTask(_contact_target(cv, t.points[0], t.normals[0], problem))],
        [shared.positions[i] for i in others] + [shared.normals[i] for i in others],
        [PostureTask(q1, weight=settings.posture_weight)],
    ]
    cap2 = max(problem.max_iterations - k1, 0)
    st2, k2, tr2 = _run_phase(
        problem, shared.steppers[1], cv, phase2, ALL, 1.0, cap2, "closed_chain",
        attempt, hold=phase2[0],
    )  # fmt: skip
    if tr2 is not None:
        traces.append(tr2)
    return Attempt(cv.physical_q, cv.virtual_angle, st2, k1 + k2, _score(problem, cv, ALL), traces)


def _settings(problem: IKProblem) -> QPSettings:
    opts = dict(problem.options or {})
    known = set(QPSettings.__dataclass_fields__)
    unknown = sorted(set(opts) - known)
    if unknown:
        raise InputError("options", f"unknown qp option(s) {unknown}; expected {sorted(known)}")
    if "qp_backend" in opts:
        opts["qp_backend"] = as_choice("options.qp_backend", opts["qp_backend"], BACKENDS)
    return QPSettings(**opts)


def kernel_calls() -> list[tuple[Any, tuple[Any, ...]]]:
    """Every compiled kernel a solve uses, with arguments of the types it gets."""
    from armhand.ik import _box_kernel, _qp_kernel
    from armhand.ik.tasks import normal
    from robots import configuration

    ro = np.zeros((1, 3))
    ro.setflags(write=False)  # a configuration's arrays; the targets' are writable
    merit = [(_score_merit, (P, ro, np.zeros((1, 3)), np.ones((1, 3)), 1.0, 1.0, 0.0))
             for P in (ro, np.zeros((1, 3)))]  # fmt: skip
    return [*_box_kernel.kernel_calls(), *_qp_kernel.kernel_calls(), *normal.kernel_calls(),
            *configuration.kernel_calls(), *merit]  # fmt: skip


def _prepare() -> None:
    """Load every compiled kernel a solve uses (outside the solve's clock), announcing a
    compile on stderr (:func:`armhand.core.compiled.announced`)."""
    global _PREPARED
    if _PREPARED:
        return
    from armhand.core.compiled import load

    load("IK kernels", kernel_calls())
    _PREPARED = True


_PREPARED = False


def _steppers(problem: IKProblem, settings: QPSettings) -> tuple[_Stepper, _Stepper]:
    """The physical and the virtual model's steppers, with the environment's distance rows."""
    distances = (
        None
        if problem.environment is None
        else DistanceLimits(
            problem.environment,
            problem.d_min,
            settings.margin,
            settings.activation_distance,
            self_collision=settings.self_collision,
            self_d_min=problem.self_d_min,
            include_pads=problem.pad is not None,
        )
    )
    robot = problem.robot
    return (
        _Stepper(problem, settings, robot.model, distances),
        _Stepper(problem, settings, robot.virtual_model, distances),
    )


@register_method("qp", prepare=_prepare)
def solve_qp(problem: IKProblem) -> IKResult:
    """The ``qp`` method (module docstring): attempts from ``q0``, then seeded random restarts."""
    settings = _settings(problem)
    robot = problem.robot
    if problem.unreachable:
        return problem.result("qp", problem.q0, 0.0, INFEASIBLE, 0, 0, (),
                              problem.unreachable)  # fmt: skip
    shared = _Solve.build(problem, _steppers(problem, settings))
    rng = np.random.default_rng(problem.seed)
    best: Attempt | None = None
    iterations = 0
    traces: list[PhaseTrace] = []
    restarts = 0
    q_start = problem.q0
    while True:
        a = run_attempt(problem, settings, q_start, restarts, shared)
        iterations += a.iterations
        traces += a.trace
        if best is None or a.score < best.score or a.status == CONVERGED:
            best = a
        if a.status == CONVERGED or a.status == MAX_TIME:
            break
        if restarts >= problem.max_restarts or problem.out_of_time():
            if problem.out_of_time():
                best.status = MAX_TIME
            break
        restarts += 1
        q_start = robot.random_configuration(rng)
    status = best.status if best.status == CONVERGED else a.status
    if best.status != CONVERGED and problem.out_of_time():
        status = MAX_TIME
    return problem.result(
        "qp", best.q, best.virtual_angle, status, iterations, restarts, tuple(traces),
        configuration=shared.physical,
    )  # fmt: skip


def build_problem(
    robot: ArmHand,
    targets: GraspTarget | dict[str, Any],
    q: ArrayLike | None = None,
    environment: Environment | None = None,
    options: dict[str, Any] | None = None,
) -> list[LevelQP]:
    """Every hierarchy level's QP of one IK step, to hand to another solver (like mink's
    ``build_ik``).

    The step is the ``qp`` method's first one from ``q`` (:func:`armhand.ik.solve_ik`'s
    defaults): phase 1, Thumb-First, with its levels thumb position, thumb normal, palm
    orientation (where the contacts span a plane) and posture, under the joint limits
    intersected with the initial trust radius ``max_step`` and, with an environment, the
    active distance rows. Level ``k``'s QP (a ``qpsolvers.Problem`` in the null-space
    coordinates ``y`` of the levels above) is posed at the hierarchy's own solution of those
    levels (:meth:`armhand.ik.hierarchy.Hierarchy.level_qps`); ``levels[k].x(y)`` is the step
    after level ``k`` for an answer ``y``; the last level's is the step itself.

    Args:
        robot: the arm-hand system.
        targets: a :class:`GraspTarget` or its dict form, as for :func:`armhand.ik.solve_ik`.
        q: the configuration (physical model; default ``robot.q_home``).
        environment: table and objects as distance rows (``None``: none).
        options: ``qp`` settings (:class:`QPSettings`), as ``solve_ik``'s ``options``.

    Returns:
        One :class:`armhand.ik.hierarchy.LevelQP` per level that has freedom left.
    """
    stepper, c, tasks, radius = _first_step(robot, targets, q, environment, options)
    A, b, starts, lower, upper = stepper.stack(c, tasks, radius)
    rows = stepper.active_rows(c) or ()
    return stepper.hierarchy.level_qps(_levels(A, b, starts), lower, upper, *rows)


def _first_step(
    robot: ArmHand,
    targets: GraspTarget | dict[str, Any],
    q: ArrayLike | None,
    environment: Environment | None,
    options: dict[str, Any] | None,
) -> tuple[_Stepper, Configuration, list[list[Task]], float]:
    """:func:`build_problem`'s step, validated: the physical model's stepper, the configuration
    at ``q``, phase 1's levels and the trust radius (``stepper.direction(c, tasks, radius)`` is
    the hierarchy's own step)."""
    target = as_target(robot, targets)
    start = robot.start_configuration(q, "q")
    problem = IKProblem(robot=robot, targets=target, q0=start, environment=environment,
                        options=options)  # fmt: skip
    settings = _settings(problem)
    stepper = _steppers(problem, settings)[0]
    shared = _Solve.build(problem, (stepper, stepper))
    c = shared.physical
    c.update(start)
    return stepper, c, _thumb_first_tasks(settings, start, shared, c), settings.max_step
