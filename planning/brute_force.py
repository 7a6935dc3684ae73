r"""The thesis' brute-force baseline (Alg. 5.6, Table 5.2): :func:`plan_brute_force`.

It solves grasp synthesis, quality and IK one after the other, with no search direction:

1. *Contact Point Extraction*: the same down-sampled candidates as the pipeline's Phase 1
   (:func:`planning.candidates.contact_point_analysis`, ``r_f = 20 mm``), **un-ranked**: taken
   in a fixed spatial order (lexicographic in x, y, z) instead of by (5.1), since the ranking
   is one of the pipeline's advantages the comparison measures (Section 5.3.3);
2. *Fingertip Grasp Synthesis*: every ordered triple of distinct candidates (thumb, finger 2,
   finger 3), ``n_pc (n_pc - 1) (n_pc - 2)`` grasps, enumerated lazily;
3. *force closure* (5.5) (QT.2, :func:`quality.force_closure.socp_force_closure` through
   :func:`planning.qualification.qualify`), ``mu = 0.5``, hard fingers;
4. *Q-distance*: the exact Q (L-inf) ``>= t_Q = 2.5e-4``;
5. *IK*: IK-TFCC (Chapter 4) from the fixed start with Table 5.2's parameters: 600 iterations,
   5 mm / 5 deg, EDLM ``W_N_bar = 2e5 I``, ``W_E = I`` on the closed chain with the virtual
   joint weighted 10, and on the serial arm-thumb chain EDLM with Table 5.1's Thumb-Reaching
   bias ``1e-6`` (Table 5.2 states one bias for "the IK"; ``2e5`` on the serial chain's
   normal rows, whose Jacobian is of order 1 rad/rad, would make every step about ``1e-5`` of
   the Gauss-Newton step and the thumb's normal could never be reached);
6. *grasp quality* (5.3) from the IK's errors: ``Q_scaled >= t_Q`` returns the grasp.

It is meant to be slow (Table 5.4: 5,757-86,201 s per object), so it has a time cap and
reports how far it got: ``candidates`` counts the triples ``examined``, those that were
``force_closure``, ``q_above_threshold`` and the ``ik_solves``; ``rejections`` counts
``force_closure``, ``q_threshold`` (``Q < t_Q``) and ``scaled_quality`` (the IK's
``Q_scaled < t_Q``). ``success`` as in :mod:`planning.thesis` (``require_tolerance``). No
collision checking inside; the returned configuration is checked by coal afterwards.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.status import INFEASIBLE, MAX_TIME
from armhand.ik.solve import solve_ik
from armhand.ik.targets import GraspTarget
from planning.candidates import contact_point_analysis
from planning.clock import Clock
from planning.qualification import Qualification, Rejections, qualify, scaled_quality
from planning.result import PlanResult
from planning.thesis import THESIS_SETTINGS, ThesisSettings, _Best, acceptance, thesis_start

if TYPE_CHECKING:
    from armhand.core.objects import ObjectModel
    from armhand.ik.result import IKResult
    from robots.arm_hand import ArmHand

__all__ = ["BruteForceIK", "plan_brute_force"]


@dataclass(frozen=True)
class BruteForceIK:
    """Table 5.2, Step 5 (module docstring): IK-TFCC's cap, tolerances and weights."""

    max_iterations: int = 600
    tol_position: float = 0.005
    tol_normal: float = float(np.deg2rad(5.0))
    closed_chain_bias: float = 2e5
    virtual_weight: float = 10.0
    serial_bias: float = 1e-6

    def options(self) -> dict[str, float]:
        """The :class:`armhand.ik.tfcc.TFCCSettings` options."""
        return {"closed_chain_bias": self.closed_chain_bias,
                "virtual_weight": self.virtual_weight, "serial_bias": self.serial_bias}  # fmt: skip


def plan_brute_force(
    robot: ArmHand,
    obj: ObjectModel,
    q0: ArrayLike | None = None,
    seed: int = 0,
    time_budget_s: float = 600.0,
    settings: ThesisSettings = THESIS_SETTINGS,
    ik: BruteForceIK | None = None,
) -> PlanResult:
    """Alg. 5.6 on ``obj`` (base frame) from ``q0`` (default ``robot.q_home``) until a grasp is
    accepted, every triple is examined, or ``time_budget_s`` (module docstring)."""
    budget, start, clock = thesis_start(robot, q0, time_budget_s)
    ik = BruteForceIK() if ik is None else ik
    s = settings

    t = time.perf_counter()
    contacts = contact_point_analysis(obj, seed=seed)
    order = np.lexsort(contacts.points.T[::-1])  # x, then y, then z: no ranking
    P_all, N_all = contacts.points[order], contacts.normals[order]
    clock.add("contact_extraction", t)
    n = len(P_all)
    counts = {"contacts": n, "triples": n * (n - 1) * (n - 2), "examined": 0,
              "force_closure": 0, "q_above_threshold": 0, "ik_solves": 0}  # fmt: skip
    rej = Rejections()
    best = _Best()

    def result(success: bool, status: str, reason: str) -> PlanResult:
        return best.plan_result(
            robot, obj, "brute", success, status, reason, s.table_height, clock.phases, clock.t0,
            rejections=rej.to_json(), candidates=counts, iterations=counts["ik_solves"],
            seed=int(seed),
        )  # fmt: skip

    for triple in itertools.permutations(range(n), 3):
        if clock.expired():
            return result(False, MAX_TIME,
                          f"time cap of {budget:g} s reached after {counts['examined']} of "
                          f"{counts['triples']} grasps")  # fmt: skip
        counts["examined"] += 1
        idx = list(triple)
        P, N = P_all[idx], N_all[idx]
        examined = _qualify_and_solve(robot, P, N, contacts.centroid, start, s, ik, clock,
                                      counts, rej)  # fmt: skip
        if examined is None:
            continue
        qual, res = examined
        # Step 6: (5.3)
        pos, ang = res.position_errors_m, res.normal_errors_rad
        q_s = scaled_quality(qual.q_unscaled, pos, ang)
        best.offer(q_s, P, N, res.q, qual.q_unscaled, pos, ang)
        if q_s >= s.t_q:
            best.q_scaled, best.points, best.normals = q_s, P, N
            best.q, best.q_unscaled, best.pos, best.ang = res.q, qual.q_unscaled, pos, ang
            return result(
                *acceptance(q_s, pos, ang, ik.tol_position, ik.tol_normal, s.require_tolerance)
            )
        rej.add("scaled_quality")
    return result(False, INFEASIBLE, f"no grasp accepted among all {counts['triples']} grasps")


def _qualify_and_solve(
    robot: ArmHand, P: FloatArray, N: FloatArray, centroid: FloatArray, start: FloatArray,
    s: ThesisSettings, ik: BruteForceIK, clock: Clock, counts: dict[str, int], rej: Rejections,
) -> tuple[Qualification, IKResult] | None:  # fmt: skip
    """Steps 3-5 of Alg. 5.6 on one grasp ``(P, N)``: force closure (5.5), then the Q-distance
    against ``t_Q``, then IK-TFCC from ``start``; ``None`` (the rejection counted) where a test
    fails. Counts the grasps that pass each step and times the steps on ``clock``."""
    # Steps 3-4: force closure (5.5), then the Q-distance against t_Q
    t = time.perf_counter()
    qual = qualify(P, N, centroid, s.mu, s.t_q, ("QT.2", "QT.4"),
                   time_budget_s=s.quality_time_s, contact=s.contact)  # fmt: skip
    clock.add("quality", t)
    if qual.failed == "QT.2":
        rej.add("force_closure")
        return None
    counts["force_closure"] += 1
    if qual.failed == "QT.4":
        rej.add("q_threshold")
        return None
    counts["q_above_threshold"] += 1
    # Step 5: IK-TFCC
    t = time.perf_counter()
    res = solve_ik(
        robot, GraspTarget(P, N), method="tfcc", q0=start, tol_position=ik.tol_position,
        tol_normal=ik.tol_normal, max_iterations=ik.max_iterations,
        time_budget_s=clock.cap(30.0),
        max_restarts=0, options=ik.options(),
    )  # fmt: skip
    counts["ik_solves"] += 1
    clock.add("ik", t)
    return qual, res
