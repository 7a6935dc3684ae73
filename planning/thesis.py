r"""The thesis' integrated grasp planner (Chapter 5, Alg. 5.1-5.5, Table 5.1), faithfully:
:func:`plan_thesis`. KUKA-Barrett only (the virtual finger is the Barrett's fingers 2 and 3).

Alg. 5.1, from the object's point cloud (a mesh is sampled, :func:`planning.candidates.
surface_cloud`):

1. **Contact Point Analysis** (Alg. 5.2, :func:`planning.candidates.contact_point_analysis`):
   the candidates ``cp_i, cn_i`` ranked by (5.1); the major axis ``m`` of the cloud
   (:func:`planning.candidates.major_axis`).
2. for each candidate, best first, until a grasp is accepted or the time cap:

   * **Thumb Reaching** (Alg. 5.3, :func:`planning.thesis_phases.thumb_reaching_phase`) from
     the fixed start ``q0`` (Fig. 5.8; default ``robot.q_home``); unreachable: next candidate;
   * **Initial Grasp Synthesis** (Alg. 5.4): the VF contact where the thumb's normal leaves
     the object (:func:`planning.candidates.virtual_finger_contact`), ``cn_v = -cn_TR``, then
     :func:`planning.thesis_phases.initial_grasp_phase`; unreachable: next candidate;
   * **Grasp Optimization** (Alg. 5.5):

     - *Initial Grasp Evaluation*: ``g_IG`` is the thumb's ``cp_TR, cn_TR`` and, for fingers 2
       and 3, the points of the cloud closest to their fingertips at ``q_IG`` with those points'
       normals; its Q (the exact Q, :func:`quality.exact.exact_quality`, the project's Q in
       place of the thesis' Chapter-3 bound, erratum 1) scaled by (5.3) with ``q_IG``'s errors
       to those contacts; ``Q_scaled >= t_Q`` returns it;
     - *Neighbour Grasp Synthesis* (:func:`planning.candidates.neighbour_grasps`, ranked by
       (5.4));
     - per neighbour, *Grasp Qualification* QT.1-QT.4 (:func:`planning.qualification.qualify`,
       each failure counted under its test's name), then the *Reachability Test*
       (:func:`planning.thesis_phases.reachability_phase` from ``q_IG``) and (5.3) with its
       errors: ``Q_scaled >= t_Q`` returns it.

Table 5.1's parameters throughout (``mu = 0.5``, hard fingers, L-inf, ``t_Q = 2.5e-4``, the
phases' caps and tolerances in :mod:`planning.thesis_phases`). **No collision checking inside**
(faithful: Section 5.3.4); the returned configuration is then checked by coal
(:func:`planning.final_check.check_configuration`) and the result says what it found
(``min_distances``, ``collision_free``), which ``success`` does not require.

``success``: a grasp was accepted by (5.3) **and** every fingertip is within Phase 4's 5 mm /
5 deg of its contact (the thesis accepts on ``Q_scaled`` alone, which tolerates errors up to
the (5.3) thresholds; such an acceptance is reported with status ``local_minimum`` and the
errors in ``reason``; ``ThesisSettings(require_tolerance=False)`` counts it a success, as the
thesis does). Either way the search ends at the first acceptance, as Alg. 5.1 does.
``rejections``: ``thumb_reaching``, ``vf_contact`` (no far side),
``initial_grasp``, ``initial_evaluation`` (``Q_scaled < t_Q`` of ``g_IG``), ``QT.1``-``QT.4``,
``reachability`` (the IK's ``Q_scaled < t_Q``). ``phases``: wall time per phase (s).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.status import CONVERGED, INFEASIBLE, LOCAL_MINIMUM, MAX_TIME
from armhand.core.validation import as_positive
from armhand.ik.result import IKResult
from armhand.ik.targets import GraspTarget
from armhand.ik.tasks import normal_angle
from planning.candidates import (
    ContactSet,
    contact_point_analysis,
    major_axis,
    neighbour_grasps,
    virtual_finger_contact,
)
from planning.clock import Clock
from planning.final_check import check_configuration
from planning.kernels import prepare_kernels
from planning.qualification import MU, T_Q, Rejections, qualify, scaled_quality
from planning.result import PlannedGrasp, PlanResult
from planning.thesis_phases import (
    REACHABILITY,
    check_thesis_robot,
    initial_grasp_phase,
    reachability_phase,
    thumb_reaching_phase,
)

if TYPE_CHECKING:
    from armhand.core.objects import ObjectModel
    from robots.arm_hand import ArmHand

__all__ = ["ThesisSettings", "THESIS_SETTINGS", "imprecise_acceptance", "plan_thesis"]


@dataclass(frozen=True)
class ThesisSettings:
    """The pipeline's settings (Table 5.1 where it gives them).

    Attributes:
        mu: friction coefficient (0.5).
        t_q: quality threshold ``t_Q`` (2.5e-4).
        contact: contact model of the Q (``"hard"``).
        neighbours_k: candidate points per finger in the neighbour grasps (the thesis gives no
            number; :func:`planning.candidates.neighbour_grasps`' default).
        quality_time_s: time cap of each quality / force-closure solve (s).
        table_height: the table top's z for the final coal check (m).
        require_tolerance: ``success`` also needs every fingertip within Phase 4's 5 mm / 5 deg
            (module docstring); ``False``: the thesis' own acceptance, ``Q_scaled >= t_Q``
            alone (how Table 5.3 counts).
    """

    mu: float = MU
    t_q: float = T_Q
    contact: str = "hard"
    neighbours_k: int = 8
    quality_time_s: float = 1.0
    table_height: float = 0.0
    require_tolerance: bool = True


#: the default settings (Table 5.1)
THESIS_SETTINGS = ThesisSettings()


def imprecise_acceptance(q_s: float, pos: FloatArray, ang: FloatArray) -> str:
    """The reason of a grasp accepted by (5.3) whose fingertips are beyond 5 mm / 5 deg."""
    return (
        f"accepted by (5.3) (Q_scaled {q_s:.3g} >= t_Q) with fingertip errors "
        f"{np.round(1e3 * pos, 1).tolist()} mm, {np.round(np.degrees(ang), 1).tolist()} deg, "
        "beyond 5 mm / 5 deg"
    )


def acceptance(
    q_s: float, pos: FloatArray, ang: FloatArray, tol_position: float, tol_normal: float,
    require_tolerance: bool,
) -> tuple[bool, str, str]:  # fmt: skip
    """A grasp accepted by (5.3) as a plan's ``(success, status, reason)``: converged when
    every fingertip is within ``tol_position`` / ``tol_normal`` or ``require_tolerance`` is
    off, else a local minimum with :func:`imprecise_acceptance`'s reason."""
    precise = bool(np.all(pos <= tol_position) and np.all(ang <= tol_normal))
    if precise or not require_tolerance:
        return True, CONVERGED, ""
    return False, LOCAL_MINIMUM, imprecise_acceptance(q_s, pos, ang)


def thesis_start(
    robot: ArmHand, q0: ArrayLike | None, time_budget_s: float
) -> tuple[float, NDArray[np.float64], Clock]:
    """Both thesis planners' start (:func:`plan_thesis`, :func:`planning.brute_force.
    plan_brute_force`): the robot (KUKA-Barrett), the budget and the start (``q0``, default
    ``robot.q_home``) checked, the compiled kernels loaded, then the clock started."""
    check_thesis_robot(robot)
    budget = as_positive("time_budget_s", time_budget_s)
    start = robot.start_configuration(q0)
    prepare_kernels()
    return budget, start, Clock(budget)


@dataclass
class _Best:
    """The best attempt so far (for a failure's result)."""

    q_scaled: float = -np.inf
    points: FloatArray | None = None
    normals: FloatArray | None = None
    q: FloatArray | None = None
    q_unscaled: float | None = None
    pos: FloatArray | None = None
    ang: FloatArray | None = None

    def offer(
        self, q_s: float, P: FloatArray, N: FloatArray, q: FloatArray, q_u: float,
        pos: FloatArray, ang: FloatArray,
    ) -> None:  # fmt: skip
        if q_s > self.q_scaled:
            self.take(q_s, P, N, q, q_u, pos, ang)

    def take(
        self, q_s: float, P: FloatArray, N: FloatArray, q: FloatArray, q_u: float,
        pos: FloatArray, ang: FloatArray,
    ) -> None:  # fmt: skip
        """Take the attempt as the best, whatever came before (an accepted grasp)."""
        self.q_scaled, self.points, self.normals = q_s, P, N
        self.q, self.q_unscaled, self.pos, self.ang = q, q_u, pos, ang

    def plan_result(
        self, robot: ArmHand, obj: ObjectModel, method: str, success: bool, status: str,
        reason: str, table_height: float, phases: dict[str, float], t0: float,
        **fields: Any,
    ) -> PlanResult:  # fmt: skip
        """The :class:`PlanResult` of the thesis' pipeline or its brute force: this best attempt,
        its configuration checked by coal (timed as the phase ``collision_check``); ``fields``:
        ``rejections``, ``candidates``, ``iterations``, ``seed``; ``t0`` the run's start."""
        grasp = q = None
        md: dict[str, float] = {}
        free = False
        if self.points is not None and self.normals is not None and self.q is not None:
            grasp = PlannedGrasp(self.points, self.normals, tuple(f.name for f in robot.fingers))
            q = self.q
            t = time.perf_counter()
            md, free = check_configuration(robot, q, obj, table_height)
            phases["collision_check"] = phases.get("collision_check", 0.0) + (
                time.perf_counter() - t
            )
        return PlanResult(
            success=success,
            status=status,
            reason=reason,
            method=method,
            robot=robot.name,
            object_name=obj.name,
            object_pose=np.asarray(obj.object_in_base, dtype=float).copy(),
            grasp=grasp,
            q=q,
            q_unscaled=self.q_unscaled,
            q_scaled=None if self.points is None else float(self.q_scaled),
            position_errors_m=self.pos,
            normal_errors_rad=self.ang,
            min_distances=md,
            collision_free=free,
            phases=dict(phases),
            time_s=time.perf_counter() - t0,
            **fields,
        )


def _initial_grasp(
    robot: ArmHand, contacts: ContactSet, ig: IKResult, cp: FloatArray, cn: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``g_IG`` (module docstring) and ``q_IG``'s errors to it: points, normals, position and
    normal errors (thumb first)."""
    fk = robot.forward_kinematics(ig.q)
    P, N = [cp], [cn]
    for tip in fk.positions[1:]:
        k = int(np.argmin(np.linalg.norm(contacts.cloud - tip, axis=1)))
        P.append(contacts.cloud[k])
        N.append(contacts.cloud_normals[k])
    Pa, Na = np.array(P), np.array(N)
    pos = np.linalg.norm(fk.positions - Pa, axis=1)
    ang = np.array([normal_angle(a, b) for a, b in zip(fk.normals, Na)])
    return Pa, Na, pos, ang


def plan_thesis(
    robot: ArmHand,
    obj: ObjectModel,
    q0: ArrayLike | None = None,
    seed: int = 0,
    time_budget_s: float = 600.0,
    settings: ThesisSettings = THESIS_SETTINGS,
) -> PlanResult:
    """Alg. 5.1 on ``obj`` (in the base frame, e.g. :meth:`ObjectModel.placed`) from ``q0``
    (module docstring): Phase 1, the Contact Point Analysis, then Phases 2-4 per thumb contact
    (:func:`_try_contact`) until a grasp is accepted. ``seed``: the surface sampling of a mesh.
    ``time_budget_s``: the cap.

    Raises:
        InputError: not KUKA-Barrett; a bad ``q0``; an object too small for candidates.
    """
    budget, start, clock = thesis_start(robot, q0, time_budget_s)
    t = time.perf_counter()
    contacts = contact_point_analysis(obj, seed=seed)
    m = major_axis(contacts.cloud)
    clock.add("contact_analysis", t)
    run = _Thesis(robot, obj, settings, start, int(seed), budget, clock, contacts, m)
    run.counts["contacts"] = len(contacts)
    for i in range(len(contacts)):
        if clock.remaining() <= 0:
            return run.out_of_time()
        out = _try_contact(run, i)
        if out is not None:
            return out
    return run.result(False, INFEASIBLE,
                      f"no grasp accepted: all {len(contacts)} thumb contacts tried")  # fmt: skip


@dataclass
class _Thesis:
    """One run of :func:`plan_thesis`: its inputs, clock, tallies and best grasp so far."""

    robot: ArmHand
    obj: ObjectModel
    s: ThesisSettings
    start: NDArray[np.float64]
    seed: int
    budget: float
    clock: Clock
    contacts: Any
    m: NDArray[np.float64]
    rej: Rejections = field(default_factory=Rejections)
    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(
        ("contacts", "thumb_reached", "initial_grasps", "neighbours", "qualified"), 0))  # fmt: skip
    solves: int = 0
    best: _Best = field(default_factory=_Best)

    def result(self, success: bool, status: str, reason: str) -> PlanResult:
        """The run's :class:`PlanResult` (the best grasp offered so far)."""
        return self.best.plan_result(
            self.robot, self.obj, "thesis", success, status, reason, self.s.table_height,
            self.clock.phases, self.clock.t0, rejections=self.rej.to_json(),
            candidates=dict(self.counts), iterations=self.solves, seed=self.seed,
        )  # fmt: skip

    def accepted(self, q_s: float) -> PlanResult:
        """Success, or (``require_tolerance``) a local minimum when the grasp is imprecise."""
        best = self.best
        assert best.pos is not None and best.ang is not None
        tol_p, tol_o = REACHABILITY.tol_position, REACHABILITY.tol_normal
        return self.result(
            *acceptance(q_s, best.pos, best.ang, tol_p, tol_o, self.s.require_tolerance)
        )

    def out_of_time(self) -> PlanResult:
        return self.result(False, MAX_TIME, f"time cap of {self.budget:g} s reached")

    def solved(self, phase: str, t: float, success: bool, counter: str) -> bool:
        """Tally one solve of ``phase`` begun at ``t`` (its time on the clock): on success it
        counts in ``counts[counter]``, else it is a rejection by ``phase``; ``success``."""
        self.solves += 1
        self.clock.add(phase, t)
        if not success:
            self.rej.add(phase)
            return False
        self.counts[counter] += 1
        return True

    def cap(self, default: float) -> float:
        """A phase's time cap: ``default``, within what is left."""
        return max(1e-3, min(default, self.clock.remaining()))


def _try_contact(run: _Thesis, i: int) -> PlanResult | None:
    """Phases 2-4 for thumb contact ``i``: Thumb Reaching (Alg. 5.3), the Initial Grasp
    Synthesis (Alg. 5.4) and its evaluation, then the neighbours (:func:`_try_neighbours`);
    the accepted result, or ``None``."""
    robot, s, clock, rej, contacts = run.robot, run.s, run.clock, run.rej, run.contacts
    cp, cn = contacts.points[i], contacts.normals[i]
    # Phase 2: Thumb Reaching
    t = time.perf_counter()
    tr = thumb_reaching_phase(robot, run.start, cp, cn, run.m, time_budget_s=run.cap(5.0))
    if not run.solved("thumb_reaching", t, tr.success, "thumb_reached"):
        return None
    # Phase 3: Initial Grasp Synthesis
    try:
        cp_v, cn_v = virtual_finger_contact(contacts, cp, cn)
    except InputError:
        rej.add("vf_contact")
        return None
    t = time.perf_counter()
    ig = initial_grasp_phase(robot, tr.q, cp, cn, cp_v, cn_v, time_budget_s=run.cap(10.0))
    if not run.solved("initial_grasp", t, ig.success, "initial_grasps"):
        return None
    # Phase 4, stage 1: Initial Grasp Evaluation
    t = time.perf_counter()
    P, N, pos, ang = _initial_grasp(robot, contacts, ig, cp, cn)
    ev = qualify(P, N, contacts.centroid, s.mu, s.t_q, ("QT.4",),
                 time_budget_s=s.quality_time_s, contact=s.contact)  # fmt: skip
    q_s = scaled_quality(ev.q_unscaled, pos, ang)
    best = run.best
    best.offer(q_s, P, N, ig.q, ev.q_unscaled, pos, ang)
    clock.add("initial_evaluation", t)
    if q_s >= s.t_q:
        best.take(q_s, P, N, ig.q, ev.q_unscaled, pos, ang)
        return run.accepted(q_s)
    rej.add("initial_evaluation")
    return _try_neighbours(run, cp, cn, ig)


def _try_neighbours(
    run: _Thesis, cp: NDArray[np.float64], cn: NDArray[np.float64], ig: IKResult
) -> PlanResult | None:
    """Phase 4, stages 2-4 (Alg. 5.5): the neighbour grasps of the initial grasp ``ig``, each
    through QT.1-QT.4 and the Reachability Test; the accepted result, or ``None``."""
    robot, s, clock, rej, contacts = run.robot, run.s, run.clock, run.rej, run.contacts
    # stage 2: Neighbour Grasp Synthesis
    t = time.perf_counter()
    tips = robot.forward_kinematics(ig.q).positions[1:]
    ranked = neighbour_grasps(contacts, cp, cn, tips, k=s.neighbours_k)
    run.counts["neighbours"] += len(ranked)
    clock.add("neighbours", t)
    for idx in ranked:
        if clock.remaining() <= 0:
            return run.out_of_time()
        P = np.vstack([cp, contacts.points[idx]])
        N = np.vstack([cn, contacts.normals[idx]])
        # stage 3: QT.1-QT.4
        t = time.perf_counter()
        qual = qualify(P, N, contacts.centroid, s.mu, s.t_q, rejections=rej,
                       time_budget_s=s.quality_time_s, contact=s.contact)  # fmt: skip
        clock.add("qualification", t)
        if not qual.passed:
            continue
        run.counts["qualified"] += 1
        # stage 4: the Reachability Test
        t = time.perf_counter()
        res = reachability_phase(robot, ig.q, GraspTarget(P, N), time_budget_s=run.cap(10.0))
        run.solves += 1
        pos, ang = res.position_errors_m, res.normal_errors_rad
        q_s = scaled_quality(qual.q_unscaled, pos, ang)
        run.best.offer(q_s, P, N, res.q, qual.q_unscaled, pos, ang)
        clock.add("reachability", t)
        if q_s >= s.t_q:
            run.best.take(q_s, P, N, res.q, qual.q_unscaled, pos, ang)
            return run.accepted(q_s)
        rej.add("reachability")
    return None
