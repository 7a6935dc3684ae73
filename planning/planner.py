r"""Our grasp planner and the one entry point :func:`plan_grasp`.

The thesis' coarse-to-fine structure (Alg. 5.1), made collision-aware and exact, with the
fingertips as **rolling pad contacts** by default (:class:`armhand.ik.contact.PadContact`,
``PlannerSettings.pad_cone``; ``None``: the thesis' point contacts): every IK solve reaches a
contact with the pad sphere (centre on ``p - r n``, the tip normal within the pad cone of
``n``) and holds the pads against the object to at most 1 mm deep. :func:`plan_ours` is a
pipeline of stages, each a function of its own module, timed by one
:class:`planning.clock.Clock` (``PlanResult.phases``) and tallied in one :class:`PlanLog`
(``PlanResult.rejections``, ``PlanResult.candidates``):

====  ======================  ============================================================
 #    stage                   function (module)
====  ======================  ============================================================
1     contact candidates      :func:`planning.candidates.contact_point_analysis` (Alg. 5.2)
2     single-contact screens  :class:`planning.search.Scene` (:mod:`planning.screens`): the
                              table, the access line, the hull depth (``"table"``,
                              ``"concave"``)
3     thumb order             :func:`search_thumbs` over the ranked thumb contacts (on a
                              mesh those whose far side faces the push first,
                              :func:`planning.candidates.antipodal_first`), with their
                              initial targets
                              (:func:`planning.initial_grasp.initial_targets`, Alg. 5.4's
                              Virtual Finger; ``"no_far_side"``)
4     initial solve           :func:`planning.search.initial_solve` (``"thumb_unreachable"``:
                              the thumb's whole group is skipped, Section 5.3.3)
5     neighbour grasps        :func:`planning.search.ranked_grasps` (Alg. 5.5 stage 2)
6     qualification, reach    :func:`planning.qualification.qualify` (QT.1, QT.2, the exact Q
                              as QT.4) and :func:`planning.search.reach_grasp` (the ``qp`` IK
                              at the final tolerances, with re-targeting, :mod:`planning.
                              retarget`; ``"QT.*"``, ``"ik"``, ``"retarget"``)
7     verdict                 :func:`planning.final_check.check_configuration` (coal;
                              ``"collision"``)
8     approach                :func:`planning.approach.plan_approach` (OMPL)
====  ======================  ============================================================

Stages 4-7 run per thumb contact in :func:`planning.search.judge_thumb`, until a grasp passes
the verdict. The search repeats on finer grids (the passes, :meth:`PlannerSettings.passes`):

* **Coarse to fine** (``fine_fingertip_size``): when Table 5.1's 20 mm grid gives no grasp,
  a 10 mm grid with the budget left. The coarse grid suits the thesis' objects; on a flat one
  it leaves too few candidates where a pad can touch the sides (a 30 mm high box; the YCB
  claw hammer lying on the table).
* **The relaxed pass** (``relaxed_pad_cone``) last: a 5 mm grid, a 45 deg pad cone (or the
  robot's own, :meth:`PlannerSettings.for_robot`) and the ``"pad"`` table screen, for objects
  lying lower than about two pad diameters (the YCB banana and large marker).
  ``PlanResult.pad_cone_rad`` is the cone of the pass that found the grasp.

**Batches of candidates on a process pool** (``workers > 1``, :mod:`planning.pool`): the
thumb contacts of stage 3 (each with its stages 4-7) are judged ``workers`` at a time, one per
process, and their outcomes taken in the thumbs' ranked order: the first success wins, later
thumbs of its batch are told to stop and their tallies dropped, and a thumb found unreachable
still skips its group. So the plan is the one judged in one process, bit for bit, for every
``workers`` (``tests/test_planning_pool.py``); only the wall time differs.

**Budgets.** The compiled kernels are loaded before the clock starts
(:func:`planning.kernels.prepare_kernels`); every solve's cap is the smaller of its own and the
time left, and a pool's workers start within the budget (they hold the plan's deadline).

Success: the IK converged (every fingertip within ``tol_position`` and ``tol_normal`` of its
contact, pad contacts: its pad centre within ``tol_position`` of ``p - r n`` and its normal
within the cone + ``tol_normal``, every joint within limits, every obstacle distance and
self pair within bounds), the exact Q is at least ``t_Q`` (so is ``Q_scaled`` (5.3), which is
computed from the final errors) and the verdict passes. Deterministic for a seed (the surface
sampling and the IK's restarts are seeded; the IK's QPs are made reproducible,
:mod:`armhand.ik.hierarchy`).
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.errors import InputError
from armhand.core.status import CONVERGED, INFEASIBLE, MAX_TIME
from armhand.core.validation import as_choice, as_count, as_positive
from armhand.ik.contact import PAD_CONE, PadContact
from armhand.ik.limits import GRASP_SELF_D_MIN
from planning.candidates import antipodal_first, contact_point_analysis
from planning.clock import Clock
from planning.initial_grasp import initial_targets
from planning.kernels import prepare_kernels
from planning.qualification import MU, T_Q, Rejections, scaled_quality
from planning.result import PlannedGrasp, PlanResult
from planning.search import Found, Judgement, Scene, build_scene, judge_thumb
from planning.start import check_start

if TYPE_CHECKING:
    from armhand.core.objects import ObjectModel
    from planning.approach import ApproachResult
    from robots.arm_hand import ArmHand

__all__ = ["PlannerSettings", "plan_ours", "plan_grasp", "PLAN_METHODS"]

#: The planners by name: ours, the thesis' pipeline (Alg. 5.1-5.5), the brute force (Alg. 5.6).
PLAN_METHODS = ("ours", "thesis", "brute")


@dataclass(frozen=True)
class PlannerSettings:
    """Settings of :func:`plan_ours` (defaults: Table 5.1 where the thesis has one).

    Attributes:
        fingertip_size: ``r_f`` of the contact analysis (m).
        fine_fingertip_size: coarse to fine: when no grasp is found on the ``fingertip_size``
            grid, the contact analysis is run again on this finer grid and the search repeated
            on its candidates with the budget left (m; ``None``: one grid only). A 20 mm grid
            leaves a flat object (a 30 mm high box, a hammer lying on the table) too few
            candidates where a pad can touch its sides: none of the touchable ones form a
            force-closure grasp; 10 mm gives four times as many.
        mu: friction coefficient of the Q (0.5, Table 5.1).
        t_q: quality threshold ``t_Q``.
        tol_position: final IK tolerance per fingertip (m).
        tol_normal: final IK tolerance per normal (rad; Table 5.1's Phase-4 5 deg).
        initial_tol_position: the initial grasp's tolerance (m; Phase 3's 10 mm).
        initial_tol_normal: its normal tolerance (rad; Phase 3's 10 deg).
        thumb_reach_tol: an initial solve leaving the thumb farther than this from its contact
            marks the thumb contact unreachable (m). The final ``tol_position``: the initial
            solve's first phase drives the thumb to within half its 10 mm tolerance unless it
            stalls, and a thumb it leaves farther than 5 mm stays where it is in every later
            solve of its grasps (the thumb is held first; seen on the YCB power drill and
            large marker: the same thumb error, to 0.1 mm, over all their neighbour solves).
            With 10 mm those grasps take the budget: the YCB banana, 5 of 5 placements with
            5 mm, gets 0 of 5 with 10 mm, each spending its 20 s (``docs/experiments/
            planner_settings_runs.py --objects ycb:banana --settings '{"thumb_reach_tol":
            0.01}'``; the large marker
            4 of 5 either way).
        finger_spacing: the spacing of adjacent non-thumb fingers across the thumb's normal in
            the initial grasp (m; ``None``: their fingertips' spacing at ``robot.q_home``,
            clipped to [30, 60] mm).
        retargets: rounds of contact re-targeting after a neighbour solve that fell short
            (:func:`planning.retarget.retarget_contacts`).
        retarget_radius: how far from a fingertip a re-targeted contact may lie (m).
        neighbours: candidate points per finger in the neighbour grasps.
        grasps_per_thumb: neighbour grasps tried (IK) per thumb contact.
        thumbs: thumb contacts given an initial solve at most, per pass (those without a
            touchable far side are skipped without one).
        d_min: the robot's clearance from the object and the table (m; the fingertips: see
            :class:`armhand.ik.limits.DistanceLimits`).
        initial_time_s: the initial solve's safety cap (s, restarts included): solves end by
            their iteration caps, not by time, so that a plan does not depend on the machine's
            speed (only the planner's own ``time_budget_s``, checked between solves, does).
        grasp_time_s: each neighbour solve's safety cap (s).
        max_iterations: iteration cap of each IK attempt.
        restarts: random restarts of the initial solve (default none: each thumb contact
            judged is already a new start; on 60 problems of ``armhand bench plan`` (12
            objects, 5 placements, no approach; ``docs/experiments/planner_settings_runs.py``,
            two runs)
            4 restarts took 2.1-3.2x the median time and found 1-3 successes fewer (55-57 of
            60, against 58 without; one run of 1 restart: 1.5-1.9x, 57).
        pad_cone: the fingertips' contact model: an angle ``alpha`` (rad; default 30 deg,
            :data:`armhand.ik.contact.PAD_CONE`, or the robot's own with :meth:`for_robot`,
            which a plan without settings uses): rolling contacts on the fingertip pads
            (:class:`armhand.ik.contact.PadContact`: each pad sphere touches its point with the
            surface normal as its own, the finger's axis within ``alpha`` of it);
            ``None``: the thesis' point contacts (the tip point on the contact, its normal
            along the surface normal).
        table_screen: which contacts the table screen keeps
            (:func:`planning.screens.screen_points`): ``"height"``, those at least
            ``1.5 r_pad`` above the table (room for the finger above a pad that touches a
            side); ``"pad"``, those where a pad within
            ``tol_position`` of the one that touches them clears the table by ``d_min``.
        relaxed_pad_cone: **the relaxed pass**: when neither grid gives a grasp, the search
            runs once more with this pad cone (rad; ``pad_cone`` where that is wider;
            ``None``: no relaxed pass; point contacts have none), on a ``relaxed_fingertip_size``
            grid and with the ``"pad"`` table screen, with the budget left. An object lying
            on the table lower than about two pad diameters (the YCB banana, 37 mm; the large
            marker, 19 mm) leaves too few contacts 1.5 pad radii up, and its width is under the
            30 deg cone's narrowest thumb-finger grip (``armhand aperture``: 36.9 mm; 8.7 mm at
            45 deg); the pads' collision geometry still keeps the finger's links out of the
            object and the table.
        relaxed_fingertip_size: the relaxed pass's contact grid (m).
        vf_slack: how far from the VF contact the nearest point a pad can touch may lie for a
            thumb to be judged (m; a pad radius): on an object lying low, the thumb's normal
            line often leaves the far side just below the band a pad can touch (the YCB
            banana: 5 of 5 placements, 0 of 5 with ``vf_slack`` 0, ``docs/experiments/
            planner_settings_runs.py``).
        object_model: how the IK's distance rows, its screens and the coal re-check see a
            mesh: ``"parts"``, as its convex parts (:func:`armhand.core.objects.parts.
            convex_parts`: a pad reaches a surface the hull hides, a mug's inside, a scanned
            bottle's hollow label), or ``"hull"``, as its one convex hull.
        verdict: judge every grasp reached on the TRUE surface (:func:`planning.verdict.
            judge_grasp`; stage 7): a grasp it refuses is not the plan's. ``False`` only to
            measure what it catches.
        seats: rounds of seating (:func:`planning.search.seat_fingers`) for a grasp whose
            fingers fail the verdict: the IK to the true surface's touch points from there.
        seat_tol_position: the seating's position tolerance (m), under the verdict's 1 mm gap.
        hand_row: the initial grasp's fingers line up the way the hand's row runs from where
            the palm starts (:class:`planning.initial_grasp.HandRow`); ``False``: along the
            object's axis as its eigenvector's sign gives it.
        self_collision_rows: which of the robot's own pairs every solve keeps apart as
            distance rows (the ``qp`` method's ``self_collision`` option), not only as a check
            at the end: ``None`` (default), the robot's own choice
            (:attr:`robots.arm_hand.ArmHand.ik_self_rows`) on a mesh or a primitive and none
            on a sensor cloud; ``"wrist"``, the pairs of an arm-carried body with one on the
            palm's joint (:func:`armhand.ik.limits.arm_pairs`); ``"arm"``, every pair of two
            arm-carried bodies; ``True`` all; ``False`` none. Without rows a solve to a grasp
            near the base drives the KUKA's wrist ``a6`` to its 120 deg limit, where arm link
            5 enters the palm by 15 mm, and stalls there, and every neighbour solve from that
            start inherits it (the YCB can at random placements took 9-14 s; the power drill
            failed at its 20 s budget). ``armhand bench anywhere --n 3``, one run each: the
            KUKA-Barrett's mesh track 39 of 48 without rows, 41 with every pair, 41 with the
            arm's (median 2.7, 1.9, 1.9 s to the grasp); the Panda-Allegro's 32 without, 31
            with every pair, 28 with the arm's, 31 with the wrist's (median 7.0, 12.9, 14.0,
            13.9 s): rows slow its every solve and it has no such fold, so it keeps none.
            ``"fingers"``, the pairs of two fingers but the thumb (:func:`armhand.ik.limits.
            finger_pairs`): the Allegro's neighbours cross, and solves to a grasp stall with
            two of them in each other (the YCB mug); side by side on the
            Panda-Allegro's 48 mesh problems of ``bench anywhere --n 3``
            (``docs/experiments/contact_rows_runs.py --compare fingers``) 39 held with the
            rows and 39 without (median 2.8 s both; the mug twice and the marker once
            more, the bowl, the hammer and the drill once less), so it keeps none. On
            the sensor tracks the wrist's rows held 20 and 20 of 48 (side and top camera)
            against 24 and 23 without, and the solves they steered to passed two grasps that
            the true mesh refuses (a pad 38.2 deg from the true normal, at most 35; an exact Q
            of 1.7e-4 on the true contacts, at least 2.5e-4): the sensor verdict's margins do
            not cover them (an open defect), so clouds keep no rows.
    """

    fingertip_size: float = 0.020
    fine_fingertip_size: float | None = 0.010
    mu: float = MU
    t_q: float = T_Q
    tol_position: float = 0.005
    tol_normal: float = float(np.deg2rad(5.0))
    initial_tol_position: float = 0.010
    initial_tol_normal: float = float(np.deg2rad(10.0))
    thumb_reach_tol: float = 0.005
    finger_spacing: float | None = None
    retargets: int = 3
    retarget_radius: float = 0.03
    neighbours: int = 4
    grasps_per_thumb: int = 6
    thumbs: int = 24
    d_min: float = 0.002
    initial_time_s: float = 5.0
    grasp_time_s: float = 3.0
    max_iterations: int = 100
    restarts: int = 0
    pad_cone: float | None = PAD_CONE
    table_screen: str = "height"
    relaxed_pad_cone: float | None = float(np.deg2rad(45.0))
    relaxed_fingertip_size: float = 0.005
    vf_slack: float = 0.010
    object_model: str = "parts"
    verdict: bool = True
    seats: int = 2
    seat_tol_position: float = 0.0008
    hand_row: bool = True
    self_collision_rows: bool | str | None = None

    @classmethod
    def for_robot(cls, robot: ArmHand, **changes: Any) -> PlannerSettings:
        """The default settings for ``robot`` (``changes`` on top): its own pad cone where it
        has one (:attr:`robots.arm_hand.ArmHand.pad_cone`: the Panda-Allegro's, the cone its
        distal links leave free about its tilted pad axes), in the relaxed pass too (a wider
        cone reaches directions its links keep from the surface), else :data:`PAD_CONE` and
        the relaxed pass's 45 deg. A plan without settings uses these.

        On ``armhand bench anywhere``'s 48 Panda-Allegro problems (seed 0), planned side by
        side: 41 held on the true mesh with the tilted pads and this cone, 39 with palmar pads
        and the default cones, medians to the grasp 1.02 s and 3.27 s; on 32 fresh placements
        (seed 7) 28 and 26, 0.93 s and 4.89 s (``docs/experiments/pad_axis_runs.py``;
        docs/benchmark_notes.md)."""
        if robot.pad_cone is None:
            return replace(cls(), **changes)
        cone = float(robot.pad_cone)
        return replace(cls(pad_cone=cone, relaxed_pad_cone=cone), **changes)

    def passes(self) -> list[PlannerSettings]:
        """The settings of each pass of the search, in order: the ``fingertip_size`` grid, the
        ``fine_fingertip_size`` grid (coarse to fine) and the relaxed pass (class docstring)."""
        out = [self]
        if self.fine_fingertip_size is not None and self.fine_fingertip_size < self.fingertip_size:
            out.append(replace(self, fingertip_size=self.fine_fingertip_size))
        relaxed = self.relaxed_pad_cone
        if relaxed is not None and self.pad_cone is not None:
            out.append(
                replace(
                    self,
                    fingertip_size=self.relaxed_fingertip_size,
                    pad_cone=max(relaxed, self.pad_cone),
                    table_screen="pad",
                )
            )
        return out


#: the plan's reason while no grid has given a thumb contact past the screens
_SCREENED_OUT = "no thumb contact passed the table, accessibility and hull-depth screens"

#: a batch of thumbs to judge: ``(thumb, initial targets)``, ``None`` for a thumb skipped
#: without a solve (no touchable far side)
Batch = list[tuple[int, tuple[np.ndarray, np.ndarray]] | None]


@dataclass
class PlanLog:
    """A plan's tallies: rejections per test, candidate counts, IK solves and the reason of
    the last failure (merged from each :class:`planning.search.Judgement` in ranked order)."""

    rejections: Rejections = field(default_factory=Rejections)
    counts: dict[str, int] = field(
        default_factory=lambda: dict.fromkeys(("contacts", "thumbs", "initial_grasps",
                                               "neighbours", "qualified", "retargeted",
                                               "seated", "closed"), 0)
    )  # fmt: skip
    solves: int = 0
    reason: str = _SCREENED_OUT

    def screened(self, sc: Scene) -> None:
        """Tally one grid's candidates and its screens' rejections."""
        self.counts["contacts"] += len(sc.contacts)
        self.counts["grids"] = self.counts.get("grids", 0) + 1
        self.rejections.add("table", int((~sc.screened).sum()))
        edge = np.zeros(len(sc.ok), dtype=bool) if sc.edge is None else sc.screened & sc.edge
        if edge.any():
            self.rejections.add("edge", int(edge.sum()))
        if (sc.screened & ~sc.ok & ~edge).any():
            self.rejections.add("concave", int((sc.screened & ~sc.ok & ~edge).sum()))
        if sc.ok.any() and self.reason == _SCREENED_OUT:
            self.reason = "no thumb contact was judged"

    def merge(self, jd: Judgement, clock: Clock, count_thumb: bool) -> None:
        """Add one thumb's judgement."""
        self.counts["thumbs"] += count_thumb
        self.rejections.merge(jd.rejections)
        for k, v in jd.counts.items():
            self.counts[k] += v
        for k, dt in jd.phases.items():
            clock.phases[k] = clock.phases.get(k, 0.0) + dt
        self.solves += jd.solves
        if jd.reason is not None:
            self.reason = jd.reason


class _Judges:
    """Judges a batch of thumbs: in this process, or ``workers`` at a time on a process pool
    (:mod:`planning.pool`), taking the outcomes in ranked order (after a success, the rest of
    its batch is cancelled and dropped)."""

    def __init__(self, robot: ArmHand, workers: int) -> None:
        self.workers = workers
        self.executor = None
        if workers > 1:
            from planning import pool
            from robots import available

            if robot.name not in available():
                raise InputError(
                    "workers", f"a pool needs a robot that loads by its name; '{robot.name}' "
                    "does not (use workers=1)",
                )  # fmt: skip
            self.executor = pool.pool(robot.name, int(workers))
        self.token, self.payload = "", b""

    def new_scene(self, sc: Scene) -> None:
        """Ship the scene's inputs to the pool (once per grid)."""
        if self.executor is not None:
            from planning import pool

            self.token = uuid.uuid4().hex
            self.payload = pool.dumps((sc.obj, sc.contacts, sc.settings, sc.seed, sc.start,
                                       sc.table_height))  # fmt: skip

    def __call__(self, sc: Scene, batch: Batch, deadline: float) -> list[Judgement | None]:
        jobs = [b for b in batch if b is not None]
        if self.executor is None or len(jobs) <= 1:
            return [None if b is None else judge_thumb(sc, b[0], b[1], deadline) for b in batch]
        from planning import pool

        number = pool.new_batch()
        futures = [
            None if b is None else pool.submit(self.executor, build_scene, judge_thumb,
                                               self.token, self.payload, number, b[0], b[1],
                                               deadline)
            for b in batch
        ]  # fmt: skip
        results: list[Judgement | None] = []
        for f in futures:  # in ranked order: after a success the rest is not wanted
            results.append(None if f is None else f.result())
            if results[-1] is not None and results[-1].found is not None:
                pool.cancel(self.executor, number)
                break
        return results


def _next_batch(
    sc: Scene, tries: Iterator[int], mode: str, workers: int, skip: set[int], judged: int
) -> tuple[Batch, bool, int]:
    """Up to ``workers`` thumbs to judge (those without a touchable far side listed as
    ``None`` before them), whether the ranked thumbs are exhausted, and the count judged."""
    s = sc.settings
    batch: Batch = []
    n_jobs = 0
    while n_jobs < workers:
        thumb = next(tries, None)
        if thumb is None:
            return batch, True, judged
        if thumb in skip or judged >= s.thumbs:
            continue  # the thumb's reachability does not depend on the fingers' spacing
        init = initial_targets(sc.contacts, thumb, len(sc.robot.fingers), sc.spacing, mode,
                               sc.touchable, s.vf_slack, sc.row)  # fmt: skip
        if init is None:
            batch.append(None)
            continue
        judged += 1
        n_jobs += 1
        batch.append((thumb, init))
    return batch, False, judged


def search_thumbs(sc: Scene, clock: Clock, log: PlanLog, judges: _Judges) -> Found | None:
    """Stages 4-7 over the ranked thumb contacts of one grid (on a mesh or a primitive those
    whose far side faces their push first, :func:`planning.candidates.antipodal_first`; a
    sensor cloud's far side is estimated or inferred, and there the order was not measured
    apart from the wrist rows, :class:`PlannerSettings`' ``self_collision_rows``, so clouds
    keep the thesis' order), the fingers along the object's major axis, then across it: the
    first grasp found, or ``None``."""
    unreachable: set[int] = set()
    order = np.flatnonzero(sc.ok)
    if not sc.obj.is_sensor:  # on a cloud the far side's normal is estimated or inferred
        order = antipodal_first(sc.contacts, order, sc.settings.mu)
    for mode in ("axis", "across"):
        judged, exhausted = 0, False
        tries = iter(order.tolist())
        while not exhausted and not clock.expired():
            batch, exhausted, judged = _next_batch(sc, tries, mode, judges.workers,
                                                   unreachable, judged)  # fmt: skip
            for b, jd in zip(batch, judges(sc, batch, clock.deadline)):
                if b is None or jd is None:
                    log.rejections.add("no_far_side")
                    continue
                log.merge(jd, clock, mode == "axis")
                if jd.unreachable:
                    unreachable.add(b[0])
                if jd.found is not None:
                    return jd.found
    return None


def _check_settings(robot: ArmHand, s: PlannerSettings) -> None:
    """Refuse settings the passes cannot run with (each named)."""
    if s.relaxed_pad_cone is not None and s.pad_cone is not None:  # the relaxed pass runs
        PadContact.of(robot, s.relaxed_pad_cone, "settings.relaxed_pad_cone")
        as_positive("settings.relaxed_fingertip_size", s.relaxed_fingertip_size)
    if s.pad_cone is not None:
        PadContact.of(robot, s.pad_cone, "settings.pad_cone")


def plan_ours(
    robot: ArmHand,
    obj: ObjectModel,
    q0: ArrayLike | None = None,
    seed: int = 0,
    time_budget_s: float = 30.0,
    approach: bool = True,
    table_height: float = 0.0,
    settings: PlannerSettings | None = None,
    workers: int = 1,
) -> PlanResult:
    """Plan a fingertip grasp of ``obj`` (in the base frame, e.g. ``builtin_object("can")
    .placed(0.6, 0.0)``) with the arm-hand ``robot`` (module docstring).

    Args:
        robot: the arm-hand system.
        obj: the object, placed on the table.
        q0: the start configuration (default ``robot.q_home``); the approach starts here.
        seed: seeds the surface sampling and the IK's restarts.
        time_budget_s: the planner's wall-time cap (s), the approach included; the compiled
            kernels are loaded before it starts (:func:`planning.kernels.prepare_kernels`).
        approach: plan the approach motion of the grasp found.
        table_height: z of the table top (m).
        settings: :class:`PlannerSettings`.
        workers: thumb contacts judged side by side: 1 (default) in this process, one after
            another; ``n > 1``: in batches of ``n`` (at most the machine's cores) on a process
            pool (:mod:`planning.pool`; the robot must load by its name,
            :func:`robots.load`), started within the budget. The plan is the same for every
            ``workers`` (the first success in the thumbs' ranked order wins, the tallies of
            the thumbs after it in its batch are dropped), unless the time budget runs out.

    Raises:
        InputError: ``workers`` not a positive integer, or ``> 1`` for a robot that does not
            load by its name.
    """
    s = settings or PlannerSettings.for_robot(robot)
    budget = as_positive("time_budget_s", time_budget_s)
    _check_settings(robot, s)
    workers = min(as_count("workers", workers), os.cpu_count() or 1)
    start = robot.q_home.copy() if q0 is None else check_start(robot, q0, obj, table_height)
    prepare_kernels()
    clock = Clock(budget)
    log = PlanLog()
    judges = _Judges(robot, workers)
    found, cone = None, s.pad_cone
    for ps in s.passes():
        if clock.expired():
            break
        with clock.stage("contact_analysis"):
            contacts = contact_point_analysis(obj, fingertip_size=ps.fingertip_size, seed=seed)
            sc = Scene.build(robot, obj, contacts, ps, seed, start, table_height)
        log.screened(sc)
        judges.new_scene(sc)
        found = search_thumbs(sc, clock, log, judges)
        if found is not None:
            cone = ps.pad_cone
            break
    if found is None:
        return _failure(robot, obj, s, seed, clock, log)
    approach_result = _approach(robot, sc, start, found, clock, seed) if approach else None
    return _success(robot, obj, s, seed, clock, log, found, cone, approach_result)


def _approach(
    robot: ArmHand, sc: Scene, start: np.ndarray, found: Found, clock: Clock, seed: int
) -> ApproachResult:
    """Stage 8: the approach motion from ``start`` to the grasp (at least 0.5 s, at most 10 s,
    of the budget left), among the obstacles the grasp was checked against (a mesh's parts for
    the fingertip pads, where it has them: :meth:`planning.search.Scene.environment`)."""
    from planning.approach import plan_approach

    with clock.stage("approach"):
        return plan_approach(
            robot, sc.environment(), start, found.ik.q, found.points, found.normals,
            d_min=sc.settings.d_min, self_d_min=GRASP_SELF_D_MIN,
            time_budget_s=min(max(0.5, clock.remaining()), 10.0), seed=seed,
            pad_cone=sc.settings.pad_cone,
        )  # fmt: skip


def _result(
    robot: ArmHand, obj: ObjectModel, s: PlannerSettings, seed: int, clock: Clock,
    log: PlanLog, success: bool, status: str, reason: str, cone: float | None, **kw: Any,
) -> PlanResult:  # fmt: skip
    pads = None if s.pad_cone is None else PadContact.of(robot, s.pad_cone, "settings.pad_cone")
    return PlanResult(
        success, status, reason, "ours", robot.name, obj.name, obj.object_in_base.copy(),
        phases=clock.phases, rejections=log.rejections.to_json(), candidates=log.counts,
        iterations=log.solves, time_s=clock.elapsed(), seed=int(seed), pad_cone_rad=cone,
        pad_radii_m=None if pads is None else pads.radii.copy(), **kw,
    )  # fmt: skip


def _failure(
    robot: ArmHand, obj: ObjectModel, s: PlannerSettings, seed: int, clock: Clock, log: PlanLog
) -> PlanResult:
    timed_out = clock.expired()
    reason = log.reason + (f" (time budget {clock.budget_s:g} s spent)" if timed_out else "")
    status = MAX_TIME if timed_out else INFEASIBLE
    return _result(robot, obj, s, seed, clock, log, False, status, reason, s.pad_cone)


def _success(
    robot: ArmHand, obj: ObjectModel, s: PlannerSettings, seed: int, clock: Clock,
    log: PlanLog, found: Found, cone: float | None, approach: ApproachResult | None,
) -> PlanResult:  # fmt: skip
    ik = found.ik
    reason = ""
    if approach is not None and not approach.success:
        reason = f"grasp found; approach failed: {approach.reason}"
    return _result(
        robot, obj, s, seed, clock, log, True, CONVERGED, reason, cone,
        grasp=PlannedGrasp(found.points, found.normals, tuple(f.name for f in robot.fingers)),
        q=ik.q.copy(), q_unscaled=found.q_unscaled,
        q_scaled=scaled_quality(found.q_unscaled, ik.position_errors_m, ik.normal_errors_rad),
        position_errors_m=ik.position_errors_m.copy(),
        normal_errors_rad=ik.normal_errors_rad.copy(), min_distances=found.min_distances,
        collision_free=True, stages={"initial_grasp": found.q_initial, "grasp": ik.q.copy()},
        approach=approach, verdict=found.verdict,
    )  # fmt: skip


def plan_grasp(
    robot: ArmHand,
    obj: ObjectModel,
    method: str = "ours",
    q0: ArrayLike | None = None,
    seed: int = 0,
    time_budget_s: float | None = None,
    approach: bool = True,
    settings: PlannerSettings | None = None,
    workers: int = 1,
) -> PlanResult:
    """Plan a grasp of ``obj`` (base frame) by ``method``: ``"ours"`` (:func:`plan_ours`, with
    ``settings``), ``"thesis"`` (:func:`planning.thesis.plan_thesis`, Alg. 5.1-5.5) or
    ``"brute"`` (:func:`planning.brute_force.plan_brute_force`, Alg. 5.6). ``time_budget_s``
    ``None``: 30 s for ours, 600 s for the thesis' two; ``workers``: ours' thumb contacts
    judged side by side on a process pool (:func:`plan_ours`)."""
    m = as_choice("method", method, PLAN_METHODS)
    if m == "ours":
        return plan_ours(robot, obj, q0, seed, 30.0 if time_budget_s is None else time_budget_s,
                         approach, settings=settings, workers=workers)  # fmt: skip
    if settings is not None:
        raise InputError(
            "settings", f"PlannerSettings are method 'ours''s; method '{m}' has Table 5.1's"
        )
    if workers != 1:
        raise InputError("workers", f"is method 'ours''s; method '{m}' runs in one process")
    budget = 600.0 if time_budget_s is None else time_budget_s
    if m == "thesis":
        from planning.thesis import plan_thesis

        return plan_thesis(robot, obj, q0, seed, budget)
    from planning.brute_force import plan_brute_force

    return plan_brute_force(robot, obj, q0, seed, budget)
