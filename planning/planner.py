r"""Our grasp planner (issue 12 item 4) and the one entry point :func:`plan_grasp`.

The thesis' coarse-to-fine structure (Alg. 5.1), made collision-aware and exact, with the
fingertips as **rolling pad contacts** by default (:class:`armhand.ik.contact.PadContact`,
``PlannerSettings.pad_cone``; ``None``: the thesis' point contacts). Every IK solve below
reaches a contact with the pad sphere (centre on ``p - r n``, the tip normal within the pad
cone of ``n``) and holds the pads against the object to at most 1 mm deep:

1. **Contact Point Analysis** (Alg. 5.2, :func:`planning.candidates.contact_point_analysis`),
   then a cheap screen of single contacts: a pad must fit above the table (``z >= 1.5 r_pad``), a
   push direction must not point up out of the table (inward ``n_z <= 0.9``: the underside is
   unreachable), the line the fingertip comes in along must be free of the object for 6 cm
   (a cup's inner wall is not), and the point must lie no deeper inside the object's convex
   hull than a pad can reach (``tol_position`` + 1 mm, :meth:`armhand.core.objects.ObjectModel.
   hull_depths`): the IK's distance rows see a mesh or a cloud as its hull, so a pad stops on
   the hull over a concavity (the YCB power drill's handle under its housing: such thumbs
   were judged for the whole 20 s budget at 3 of its 5 placements, none reachable, before this
   screen). Rejected here: ``"table"`` and ``"concave"``.
2. For each thumb contact in ranked order, an **initial grasp** (Alg. 5.4's Virtual Finger
   made concrete): the other fingers on the object's far side, around the point where the
   thumb's normal leaves it (:func:`planning.candidates.virtual_finger_contact`), spaced
   ``finger_spacing`` apart along the object's major axis (across the thumb's normal; at most
   70 % of the object's extent that way; a second pass over the thumb contacts spaces them
   across it), each on the nearest cloud point a pad can touch (a thumb whose far side no pad
   can touch, e.g. one pushing down on a low object, is skipped without a solve), solved by
   the ``qp`` IK with the object, the table and self-collision as constraints, at the thesis'
   Phase-3 tolerance (10 mm, 10 deg). A thumb contact whose initial solve leaves the thumb
   short (its error above ``thumb_reach_tol``) is **unreachable**: the whole group of grasps
   sharing it is skipped (the thesis' reachability reuse, Section 5.3.3).
3. **Neighbour grasps** (Alg. 5.5 stage 2, :func:`planning.candidates.neighbour_grasps`) around
   the fingertips the initial solve reached, ranked by how far the candidate normals are from the
   fingertip normals there (the IK's own prediction of what it can reach), then by (5.4).
4. **Qualification** QT.1, QT.2 and the exact Q (QT.4: :func:`planning.qualification.qualify`);
   the thesis' upper bound QT.3 is skipped, the exact Q costs less than it.
5. **Reachability**: the ``qp`` IK from the initial grasp's configuration at the final
   tolerances (``tol_position``, ``tol_normal``) with every distance constraint; the first grasp
   reached is re-checked by coal (:func:`planning.final_check.check_configuration`) and, when
   asked, given an approach motion (:func:`planning.approach.plan_approach`).

**Coarse to fine** (``PlannerSettings.fine_fingertip_size``): when steps 1-5 find no grasp on
Table 5.1's 20 mm grid, they run again on a 10 mm grid with the budget left. The coarse grid
suits the thesis' objects; on a flat one it leaves too few candidates where a pad can touch
the sides (a 30 mm high box: none of them forms a force-closure grasp; the YCB claw hammer
lying on the table: 0 of 5 placements, 5 of 5 with the second grid). **The relaxed pass**
(``PlannerSettings.relaxed_pad_cone``) comes last: a 5 mm grid, a 45 deg pad cone and a table
screen that keeps every contact a pad can reach clear of the table, for objects lying lower
than about two pad diameters (the YCB banana and large marker: 0 of 5 placements each
without it). ``PlanResult.pad_cone_rad`` is the cone of the pass that found the grasp.

**Batches of candidates on a process pool** (``workers > 1``, :mod:`planning.pool`): the
thumb contacts of step 2 (each with its own steps 3-5) are judged ``workers`` at a time, one
per process, and their outcomes are taken in the thumbs' ranked order: the first success wins,
later thumbs of its batch are told to stop and their tallies are dropped, and a thumb found
unreachable still skips its group. So the plan is the one judged in one process, bit for bit,
for every ``workers`` (``tests/test_planning_pool.py``); only the wall time differs.

Success: the IK converged (every fingertip within ``tol_position`` and ``tol_normal`` of its
contact, pad contacts: its pad centre within ``tol_position`` of ``p - r n`` and its normal
within the cone + ``tol_normal``, every joint within limits, every obstacle distance and
self pair within bounds), the exact Q is at least ``t_Q`` (so is ``Q_scaled`` (5.3), which is
computed from the final errors) and the independent coal check finds no collision.
Deterministic for a seed (the surface sampling and the IK's restarts are seeded; the IK's QPs
are made reproducible, :mod:`armhand.ik.hierarchy`).
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.errors import InputError
from armhand.core.status import CONVERGED, INFEASIBLE, MAX_TIME
from armhand.core.validation import as_choice, as_count, as_positive
from armhand.ik.contact import PAD_CONE, PadContact
from armhand.ik.limits import CONTACT_D_MIN
from planning.candidates import (
    ContactSet,
    contact_point_analysis,
    major_axis,
    neighbour_grasps,
    virtual_finger_contact,
)
from planning.final_check import check_configuration
from planning.qualification import MU, T_Q, Rejections, qualify, scaled_quality
from planning.result import PlannedGrasp, PlanResult

if TYPE_CHECKING:
    from armhand.core.objects import ObjectModel
    from robots.arm_hand import ArmHand

__all__ = ["PlannerSettings", "plan_ours", "plan_grasp", "PLAN_METHODS"]

#: The planners by name: ours, the thesis' pipeline (Alg. 5.1-5.5), the brute force (Alg. 5.6).
PLAN_METHODS = ("ours", "thesis", "brute")

#: ``PlannerSettings.table_screen``'s choices
TABLE_SCREENS = ("height", "pad")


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
            5 mm, gets 0 of 5 with 10 mm, each spending its 20 s (``tests/planner_settings_runs.
            py --objects ycb:banana --settings '{"thumb_reach_tol": 0.01}'``; the large marker
            4 of 5 either way).
        finger_spacing: the spacing of adjacent non-thumb fingers across the thumb's normal in
            the initial grasp (m; ``None``: their fingertips' spacing at ``robot.q_home``,
            clipped to [30, 60] mm).
        retargets: rounds of contact re-targeting after a neighbour solve that fell short
            (:func:`retarget_contacts`).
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
            objects, 5 placements, no approach; ``tests/planner_settings_runs.py``, two runs)
            4 restarts took 2.1-3.2x the median time and found 1-3 successes fewer (55-57 of
            60, against 58 without; one run of 1 restart: 1.5-1.9x, 57).
        pad_cone: the fingertips' contact model: an angle ``alpha`` (rad; default 30 deg,
            :data:`armhand.ik.contact.PAD_CONE`): rolling contacts on the fingertip pads
            (:class:`armhand.ik.contact.PadContact`: each pad sphere touches its point with the
            surface normal as its own, the finger's axis within ``alpha`` of it);
            ``None``: the thesis' point contacts (the tip point on the contact, its normal
            along the surface normal).
        table_screen: which contacts the table screen keeps (:func:`_screen_points`):
            ``"height"``, those at least ``1.5 r_pad`` above the table (room for the finger
            above a pad that touches a side); ``"pad"``, those where a pad within
            ``tol_position`` of the one that touches them clears the table by ``d_min``.
        relaxed_pad_cone: **the relaxed pass**: when neither grid gives a grasp, the search
            runs once more with this pad cone (rad; ``None``: no relaxed pass; point contacts,
            and a ``pad_cone`` at least as wide, have none), on a ``relaxed_fingertip_size``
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
            banana: 5 of 5 placements, 0 of 5 with ``vf_slack`` 0, ``tests/
            planner_settings_runs.py``).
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

    def passes(self) -> list[PlannerSettings]:
        """The settings of each pass of the search, in order: the ``fingertip_size`` grid, the
        ``fine_fingertip_size`` grid (coarse to fine) and the relaxed pass (class docstring)."""
        out = [self]
        if self.fine_fingertip_size is not None and self.fine_fingertip_size < self.fingertip_size:
            out.append(replace(self, fingertip_size=self.fine_fingertip_size))
        relaxed = self.relaxed_pad_cone
        if relaxed is not None and self.pad_cone is not None and relaxed > self.pad_cone:
            out.append(
                replace(
                    self,
                    fingertip_size=self.relaxed_fingertip_size,
                    pad_cone=relaxed,
                    table_screen="pad",
                )
            )
        return out


def _screen_points(
    points: np.ndarray,
    normals: np.ndarray,
    pad_radius: float,
    table_height: float,
    clearance: float | None = None,
    reach: float = 0.0,
) -> np.ndarray:
    """Contacts a pad can touch, not from below (inward ``n_z <= 0.9``) and, with
    ``clearance`` ``None``, ``1.5 r_pad`` above the table (a pad touching a side there clears
    the table by half a radius); else where a pad sphere whose centre lies within ``reach`` of
    the one touching ``p`` (at ``p - r n``, :class:`armhand.ik.contact.PadContact`, whatever
    the finger's roll) clears the table by ``clearance``:
    ``p_z - r n_z + reach >= h + r + clearance`` (with the IK's ``tol_position`` as ``reach``,
    what a converged solve can reach)."""
    if clearance is None:
        above = points[:, 2] >= table_height + 1.5 * pad_radius
    else:
        centre_z = points[:, 2] - pad_radius * normals[:, 2]
        above = centre_z + reach >= table_height + pad_radius + clearance
    not_under = normals[:, 2] <= 0.9
    return np.asarray(above & not_under)


def _accessible(contacts: ContactSet, pad_radius: float, length: float = 0.06) -> np.ndarray:
    """Contacts a fingertip can come to from outside: no cloud point within a pad radius of the
    line it comes in along (``p - s n`` for ``s`` from a pad diameter to ``length``); this drops
    a cup's inner wall, whose line crosses the cavity to the opposite wall."""
    tree = contacts.cloud_tree
    s = np.arange(2.0 * pad_radius, length + 1e-12, pad_radius / 2)
    probes = contacts.points[:, None, :] - s[None, :, None] * contacts.normals[:, None, :]
    hits = tree.query_ball_point(probes.reshape(-1, 3), pad_radius, return_length=True)
    return np.asarray(hits.reshape(len(contacts), -1).sum(axis=1) == 0)


def _screen(
    contacts: ContactSet,
    pad_radius: float,
    table_height: float,
    clearance: float | None = None,
    reach: float = 0.0,
) -> np.ndarray:
    """:func:`_screen_points` and :func:`_accessible` of every candidate."""
    return _screen_points(
        contacts.points, contacts.normals, pad_radius, table_height, clearance, reach
    ) & _accessible(contacts, pad_radius)


def _pad_radius(robot: ArmHand) -> float:
    """The largest fingertip pad radius (:attr:`robots.arm_hand.Finger.pad_radius`; 10 mm for
    a robot whose fingers have none)."""
    return max((f.pad_radius for f in robot.fingers), default=0.0) or 0.01


class _Touchable:
    """The cloud points a pad can touch (:func:`_screen_points`, among those ``within`` keeps:
    within a pad's reach of the hull), with their own KD-tree: where the initial grasp puts the
    other fingers and the re-targeting slides them."""

    def __init__(
        self,
        contacts: ContactSet,
        pad_radius: float,
        table_height: float,
        within: np.ndarray,
        clearance: float | None = None,
        reach: float = 0.0,
    ) -> None:
        from scipy.spatial import cKDTree

        self.mask = within & _screen_points(contacts.cloud, contacts.cloud_normals, pad_radius,
                                            table_height, clearance, reach)  # fmt: skip
        self.index = np.flatnonzero(self.mask)
        self.tree = cKDTree(contacts.cloud[self.index]) if self.index.size else None

    def nearest(self, points: np.ndarray) -> np.ndarray:
        """Cloud indices of the touchable points nearest to ``points`` (k, 3)."""
        assert self.tree is not None
        _, j = self.tree.query(points)
        return np.asarray(self.index[np.asarray(j)])


def _initial_targets(
    contacts: ContactSet,
    thumb: int,
    n_fingers: int,
    spacing: float,
    mode: str = "axis",
    touchable: _Touchable | None = None,
    vf_slack: float = 0.0,
) -> tuple[np.ndarray, np.ndarray] | None:
    """The initial grasp: the thumb's contact and the other fingers around the VF contact,
    side by side along the object's major axis (``mode="axis"``) or across it (``"across"``),
    each on the nearest cloud point a pad can touch (``touchable``; default any cloud point).
    ``None`` when the VF contact has no far side, or (``touchable``) none a pad can touch within
    ``vf_slack`` of it: a thumb pushing down on a low object has its VF contact under it,
    on the table."""
    pt, nt = contacts.points[thumb], contacts.normals[thumb]
    try:
        p_vf, _ = virtual_finger_contact(contacts, pt, nt)
    except InputError:
        return None
    # the fingers side by side along the object's major axis (across the thumb's normal), as a
    # hand holds a can or a bottle; across it horizontally when the axis runs along the normal
    m = major_axis(contacts.cloud)
    side = m - (m @ nt) * nt
    if mode == "across":
        side = np.cross(nt, side) if np.linalg.norm(side) >= 0.3 else side
    if np.linalg.norm(side) < 0.3:
        side = np.cross(nt, [0.0, 0.0, 1.0])
        if np.linalg.norm(side) < 1e-6:
            side = np.cross(nt, [1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    k = n_fingers - 1
    extent = float(np.ptp(contacts.cloud @ side))
    half = min(spacing * (k - 1) / 2, 0.35 * extent)
    offsets = np.linspace(-half, half, k) if k > 1 else np.zeros(1)
    wanted = p_vf + offsets[:, None] * side
    if touchable is not None:
        vf = int(contacts.cloud_tree.query(p_vf)[1])
        if touchable.tree is None:
            return None
        if not touchable.mask[vf] and touchable.tree.query(p_vf)[0] > vf_slack:
            return None  # the far side is out of the pads' reach (under the object)
        idx = touchable.nearest(wanted)
    else:
        _, idx = contacts.cloud_tree.query(wanted)
    P = np.vstack([pt, contacts.cloud[idx]])
    N = np.vstack([nt, contacts.cloud_normals[idx]])
    return P, N


def _finger_spacing(robot: ArmHand) -> float:
    """The non-thumb fingertips' mean adjacent spacing at ``q_home``, clipped to [30, 60] mm."""
    P = robot.fingertip_positions(robot.q_home)[1:]
    if len(P) < 2:
        return 0.05
    return float(np.clip(np.mean(np.linalg.norm(np.diff(P, axis=0), axis=1)), 0.03, 0.06))


def retarget_contacts(
    contacts: ContactSet,
    tips: np.ndarray,
    tip_normals: np.ndarray,
    radius: float,
    tol_position: float,
    tol_normal: float,
    pad_radii: np.ndarray | None = None,
    pad_cone: float = 0.0,
    allowed: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """New contacts for fingers that fell short of theirs: for each fingertip, the cloud point
    within ``radius`` minimising ``e_p / tol_position + e_n / tol_normal``, the errors the
    finger would have there as it stands (point contacts: ``|p - tip|`` and
    ``angle(n_p, n_tip)``; pad contacts of ``pad_radii`` and ``pad_cone``: the pad centre's
    distance from ``p - r n_p`` and the angle beyond the cone, :class:`armhand.ik.contact.
    PadContact`), with its inward normal: the nearby point whose surface normal the finger
    already nearly matches, so the next solve starts almost within tolerance (among the cloud
    points ``allowed``, a boolean mask, when given). Our addition to
    the thesis: its neighbour grasps are fixed points of the 20 mm grid; these slide on the
    full cloud."""
    tree = contacts.cloud_tree
    P, N = [], []
    for i, (tip, n) in enumerate(zip(tips, tip_normals)):
        r = 0.0 if pad_radii is None else float(pad_radii[i])
        centre = tip - r * n
        idx = np.asarray(tree.query_ball_point(tip, radius), dtype=np.int64)
        if allowed is not None:
            idx = idx[allowed[idx]]
        if idx.size == 0:
            idx = np.array([int(tree.query(tip)[1])])
        Nc = contacts.cloud_normals[idx]
        ang = np.arccos(np.clip(Nc @ n, -1.0, 1.0))
        cost = (
            np.linalg.norm(contacts.cloud[idx] - r * Nc - centre, axis=1) / tol_position
            + np.maximum(ang - pad_cone, 0.0) / tol_normal
        )
        j = int(idx[int(np.argmin(cost))])
        P.append(contacts.cloud[j])
        N.append(contacts.cloud_normals[j])
    return np.array(P), np.array(N)


#: the plan's reason while no grid has given a thumb contact past the screens
_SCREENED_OUT = "no thumb contact passed the table, accessibility and hull-depth screens"


@dataclass
class _Scene:
    """What every thumb contact's judgement reads: built once per plan (in each worker of a
    pool from the same inputs, :func:`_build_scene`)."""

    robot: ArmHand
    obj: ObjectModel
    contacts: ContactSet
    settings: PlannerSettings
    seed: int
    start: np.ndarray
    table_height: float
    screened: np.ndarray
    ok: np.ndarray
    touchable: _Touchable
    env: Any
    spacing: float
    pad: float
    pads: PadContact | None
    clearance: float | None

    @classmethod
    def build(
        cls,
        robot: ArmHand,
        obj: ObjectModel,
        contacts: ContactSet,
        settings: PlannerSettings,
        seed: int,
        start: np.ndarray,
        table_height: float,
    ) -> _Scene:
        """The screens (``screened``: table and access; ``ok``: those within a pad's reach of
        the hull too), the touchable cloud, the environment and the pad model of a plan."""
        from robots.environment import Environment, Table

        s = settings
        pad = _pad_radius(robot)
        pads = None if s.pad_cone is None else PadContact.of(robot, s.pad_cone, "settings.pad_cone")
        spacing = _finger_spacing(robot) if s.finger_spacing is None else s.finger_spacing
        # the IK sees the object as its convex hull: a pad ends at most |CONTACT_D_MIN| inside
        # it, so a point deeper in a concavity than that plus tol_position is out of reach
        depth = s.tol_position - CONTACT_D_MIN
        pad_screen = as_choice("settings.table_screen", s.table_screen, TABLE_SCREENS) == "pad"
        clearance = s.d_min if pad_screen else None
        screened = _screen(contacts, pad, table_height, clearance, s.tol_position)
        return cls(
            robot, obj, contacts, s, int(seed), start, float(table_height),
            screened, screened & (obj.hull_depths(contacts.points) <= depth),
            _Touchable(contacts, pad, table_height, obj.hull_depths(contacts.cloud) <= depth,
                       clearance, s.tol_position),
            Environment(Table(float(table_height)), [obj]), spacing, pad, pads, clearance,
        )  # fmt: skip

    def ik_args(self) -> dict[str, Any]:
        """The keyword arguments every solve of the plan shares."""
        s = self.settings
        return {"environment": self.env, "d_min": s.d_min, "seed": self.seed,
                "pad_cone": s.pad_cone}  # fmt: skip


def _build_scene(robot: ArmHand, payload: bytes) -> _Scene:
    """A worker's :class:`_Scene` from the plan's pickled inputs (:mod:`planning.pool`)."""
    import pickle

    obj, contacts, settings, seed, start, table_height = pickle.loads(payload)
    return _Scene.build(robot, obj, contacts, settings, seed, start, table_height)


@dataclass
class _Judgement:
    """What judging one thumb contact found: its tallies (merged into the plan's in the
    thumbs' ranked order), whether the thumb was unreachable, the last failure reason it
    gave (``None``: none) and the grasp found (``None``: none)."""

    rejections: Rejections
    counts: dict[str, int]
    solves: int
    phases: dict[str, float]
    reason: str | None = None
    unreachable: bool = False
    found: tuple[Any, ...] | None = None


def _judge_thumb(
    sc: _Scene,
    thumb: int,
    init: tuple[np.ndarray, np.ndarray],
    left_s: float,
    stop: Callable[[], bool] | None = None,
) -> _Judgement:
    """Steps 2-5 of the module docstring for one thumb contact: the initial solve (the thumb
    unreachable: stop), the neighbour grasps ranked, qualified, solved (with re-targeting)
    and re-checked by coal, until one succeeds; within ``left_s`` seconds, and (in a pool)
    until ``stop()`` says an earlier thumb has already succeeded (the judgement is then
    dropped)."""
    from armhand.ik.solve import solve_ik

    s, robot, contacts, touchable = sc.settings, sc.robot, sc.contacts, sc.touchable
    t_start = time.perf_counter()
    deadline = t_start + left_s
    F = len(robot.fingers)
    rej = Rejections()
    counts = {"initial_grasps": 0, "neighbours": 0, "qualified": 0, "retargeted": 0}
    phases: dict[str, float] = {}
    j = _Judgement(rej, counts, 0, phases)
    ik_args = sc.ik_args()
    cone = 0.0 if sc.pads is None else sc.pads.cone
    radii = None if sc.pads is None else sc.pads.radii[1:]

    def tick(name: str, since: float) -> float:
        now = time.perf_counter()
        phases[name] = phases.get(name, 0.0) + now - since
        return now

    t = t_start
    ig = solve_ik(
        robot,
        {"points": init[0], "normals": init[1]},
        q0=sc.start,
        tol_position=s.initial_tol_position,
        tol_normal=s.initial_tol_normal,
        time_budget_s=max(1e-3, min(s.initial_time_s, deadline - time.perf_counter())),
        max_restarts=s.restarts,
        max_iterations=s.max_iterations,
        **ik_args,
    )
    j.solves += 1
    t = tick("initial_grasp", t)
    if ig.position_errors_m[0] > s.thumb_reach_tol:
        rej.add("thumb_unreachable")
        j.unreachable = True
        j.reason = "no thumb contact was reachable without collisions"
        return j
    counts["initial_grasps"] += 1
    fk = robot.forward_kinematics(ig.q)
    tips, tip_normals = fk.positions[1:], fk.normals[1:]
    grasps = neighbour_grasps(
        contacts, contacts.points[thumb], contacts.normals[thumb], tips, k=s.neighbours
    )
    if ig.success:  # the initial grasp itself is a candidate (Alg. 5.5 stage 1)
        grasps = [np.array([-1])] + grasps
    mismatch = [
        0.0
        if g[0] < 0
        else float(
            np.sum(
                np.maximum(
                    np.arccos(np.clip(np.sum(contacts.normals[g] * tip_normals, 1), -1, 1)) - cone,
                    0.0,
                )
            )
        )
        for g in grasps
    ]
    order = np.argsort(mismatch, kind="stable")
    counts["neighbours"] += len(grasps)
    tried = 0
    for gi in order:
        if tried >= s.grasps_per_thumb or time.perf_counter() >= deadline:
            break
        if stop is not None and stop():
            break
        g = grasps[gi]
        if g[0] < 0:
            P, N = init
        else:
            if not sc.ok[g].all():  # a contact failing a single-contact screen (any of them)
                rej.add("table")
                continue
            P = np.vstack([contacts.points[thumb], contacts.points[g]])
            N = np.vstack([contacts.normals[thumb], contacts.normals[g]])
        t = time.perf_counter()
        qual = qualify(
            P, N, contacts.centroid, mu=s.mu, t_q=s.t_q, tests=("QT.1", "QT.2", "QT.4"),
            rejections=rej,
        )  # fmt: skip
        t = tick("qualification", t)
        if not qual.passed:
            continue
        counts["qualified"] += 1
        tried += 1
        q_from = ig.q
        ik = None
        for round_ in range(s.retargets + 1):
            left = deadline - time.perf_counter()
            if left <= 0 or (stop is not None and stop()):
                break
            ik = solve_ik(
                robot,
                {"points": P, "normals": N},
                q0=q_from,
                tol_position=s.tol_position,
                tol_normal=s.tol_normal,
                time_budget_s=max(1e-3, min(s.grasp_time_s, left)),
                max_restarts=0,
                max_iterations=s.max_iterations,
                **ik_args,
            )
            j.solves += 1
            t = tick("reachability", t)
            if ik.success or round_ == s.retargets:
                break
            # slide the other fingers' contacts to where the fingers nearly are
            fk = robot.forward_kinematics(ik.q)
            P23, N23 = retarget_contacts(
                contacts, fk.positions[1:], fk.normals[1:], s.retarget_radius,
                s.tol_position, s.tol_normal, radii, cone, touchable.mask,
            )  # fmt: skip
            P2, N2 = np.vstack([P[:1], P23]), np.vstack([N[:1], N23])
            if (
                not _screen_points(
                    P2, N2, sc.pad, sc.table_height, sc.clearance, s.tol_position
                ).all()
                or len({tuple(p) for p in P2}) < F
            ):
                rej.add("retarget")
                break
            qual = qualify(
                P2, N2, contacts.centroid, mu=s.mu, t_q=s.t_q,
                tests=("QT.1", "QT.2", "QT.4"), rejections=rej,
            )  # fmt: skip
            t = tick("qualification", t)
            if not qual.passed:
                break
            P, N, q_from = P2, N2, ik.q
            counts["retargeted"] += 1
        if ik is None:
            break  # the budget ran out before the solve
        if not ik.success:
            rej.add("ik")
            j.reason = "no qualified grasp was reached by the IK within the budget"
            continue
        md, free = check_configuration(robot, ik.q, sc.obj, sc.table_height)
        t = tick("final_check", t)
        if not free:
            rej.add("collision")
            j.reason = "the grasps reached failed the coal re-check"
            continue
        j.found = (P, N, qual.q_unscaled, ik, md, ig.q.copy())
        break
    if tried == 0 and j.reason is None:
        j.reason = "no grasp around the reachable thumb contacts passed the qualification tests"
    return j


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
        time_budget_s: the planner's wall-time cap (s), the approach included.
        approach: plan the approach motion of the grasp found.
        table_height: z of the table top (m).
        settings: :class:`PlannerSettings`.
        workers: thumb contacts judged side by side: 1 (default) in this process, one after
            another; ``n > 1``: in batches of ``n`` on a process pool of ``n`` workers
            (:mod:`planning.pool`; the robot must load by its name, :func:`robots.load`).
            The plan is the same for every ``workers`` (the first success in the thumbs'
            ranked order wins, the tallies of the thumbs after it in its batch are dropped),
            unless the time budget runs out, which is checked between batches.

    Raises:
        InputError: ``workers`` not a positive integer, or ``> 1`` for a robot that does not
            load by its name.
    """
    s = settings or PlannerSettings()
    budget = as_positive("time_budget_s", time_budget_s)
    if s.relaxed_pad_cone is not None and s.pad_cone is not None:  # the relaxed pass runs
        PadContact.of(robot, s.relaxed_pad_cone, "settings.relaxed_pad_cone")
        as_positive("settings.relaxed_fingertip_size", s.relaxed_fingertip_size)
    workers = as_count("workers", workers)
    start = robot.q_home.copy() if q0 is None else robot.check_q(q0, "q0").copy()
    t0 = time.perf_counter()
    deadline = t0 + budget
    phases: dict[str, float] = {}
    rej = Rejections()
    counts = {"contacts": 0, "thumbs": 0, "initial_grasps": 0, "neighbours": 0, "qualified": 0,
              "retargeted": 0}  # fmt: skip
    solves = 0
    names = tuple(f.name for f in robot.fingers)
    F = len(names)

    from planning import pool

    executor = token = payload = None
    if workers > 1:
        from robots import available

        if robot.name not in available():
            raise InputError(
                "workers", f"a pool needs a robot that loads by its name; '{robot.name}' does "
                "not (use workers=1)",
            )  # fmt: skip
        executor = pool.pool(robot.name, int(workers))
    found = None
    best_reason = _SCREENED_OUT
    passes = s.passes()
    for ps in passes:
        if found is not None or time.perf_counter() >= deadline:
            break
        t = time.perf_counter()
        try:
            contacts = contact_point_analysis(obj, fingertip_size=ps.fingertip_size, seed=seed)
        except InputError:
            if ps is passes[0]:
                raise
            break  # a finer grid cannot have fewer candidates; kept for safety
        sc = _Scene.build(robot, obj, contacts, ps, seed, start, table_height)
        ok = sc.ok
        counts["contacts"] += len(contacts)
        counts["grids"] = counts.get("grids", 0) + 1
        rej.add("table", int((~sc.screened).sum()))
        if (sc.screened & ~ok).any():
            rej.add("concave", int((sc.screened & ~ok).sum()))
        phases["contact_analysis"] = phases.get("contact_analysis", 0.0) + time.perf_counter() - t
        if executor is not None:
            token = uuid.uuid4().hex
            payload = pool.dumps((obj, contacts, ps, int(seed), start, float(table_height)))
        if ok.any() and best_reason == _SCREENED_OUT:
            best_reason = "no thumb contact was judged"
        unreachable: set[int] = set()
        for mode in ("axis", "across"):
            judged = 0  # thumbs given an initial solve in this pass
            tries = iter(np.flatnonzero(ok).tolist())
            exhausted = False
            while found is None and not exhausted and time.perf_counter() < deadline:
                # the next batch: up to `workers` thumbs to judge, with the skips before each
                batch: list[tuple[int, tuple[np.ndarray, np.ndarray]] | None] = []
                n_jobs = 0
                while n_jobs < workers:
                    thumb = next(tries, None)
                    if thumb is None:
                        exhausted = True
                        break
                    if thumb in unreachable or judged >= s.thumbs:
                        continue  # the thumb's reachability does not depend on the fingers' spacing
                    init = _initial_targets(contacts, thumb, F, sc.spacing, mode, sc.touchable,
                                            s.vf_slack)  # fmt: skip
                    if init is None:
                        batch.append(None)  # no touchable far side: skipped without a solve
                        continue
                    judged += 1
                    n_jobs += 1
                    batch.append((thumb, init))
                left = deadline - time.perf_counter()
                if executor is not None and n_jobs > 1:
                    number = pool.new_batch()
                    futures = [
                        None if b is None else pool.submit(
                            executor, _build_scene, _judge_thumb, str(token), bytes(payload or b""),
                            number, b[0], b[1], left,
                        )
                        for b in batch
                    ]  # fmt: skip
                    results: list[_Judgement | None] = []
                    for f in futures:  # in ranked order: after a success the rest is not wanted
                        results.append(None if f is None else f.result())
                        if results[-1] is not None and results[-1].found is not None:
                            pool.cancel(executor, number)
                            break
                else:
                    results = [
                        None if b is None else _judge_thumb(sc, b[0], b[1], left) for b in batch
                    ]
                for b, jd in zip(batch, results):
                    if b is None or jd is None:
                        rej.add("no_far_side")
                        continue
                    counts["thumbs"] += mode == "axis"
                    rej.merge(jd.rejections)
                    for k, v in jd.counts.items():
                        counts[k] += v
                    for k, dt in jd.phases.items():
                        phases[k] = phases.get(k, 0.0) + dt
                    solves += jd.solves
                    if jd.reason is not None:
                        best_reason = jd.reason
                    if jd.unreachable:
                        unreachable.add(b[0])
                    if jd.found is not None:
                        found = jd.found
                        break
            if found is not None:
                break

    def result(success: bool, status: str, reason: str, **kw: Any) -> PlanResult:
        return PlanResult(
            success, status, reason, "ours", robot.name, obj.name, obj.object_in_base.copy(),
            phases=phases, rejections=rej.to_json(), candidates=counts, iterations=solves,
            time_s=time.perf_counter() - t0, seed=int(seed),
            pad_cone_rad=s.pad_cone if found is None else sc.settings.pad_cone,
            pad_radii_m=None if sc.pads is None else sc.pads.radii.copy(), **kw,
        )  # fmt: skip

    if found is None:
        timed_out = time.perf_counter() >= deadline
        reason = best_reason + (f" (time budget {budget:g} s spent)" if timed_out else "")
        return result(False, MAX_TIME if timed_out else INFEASIBLE, reason)
    P, N, q_un, ik, md, q_ig = found
    q_sc = scaled_quality(q_un, ik.position_errors_m, ik.normal_errors_rad)
    approach_result = None
    if approach:
        from planning.approach import plan_approach

        t = time.perf_counter()
        left = max(0.5, deadline - time.perf_counter())
        approach_result = plan_approach(
            robot, sc.env, start, ik.q, P, N, clearance=s.d_min, self_clearance=0.001,
            time_budget_s=min(left, 10.0), seed=seed, pad_cone=sc.settings.pad_cone,
        )  # fmt: skip
        phases["approach"] = time.perf_counter() - t
    plan = result(
        True,
        CONVERGED,
        "",
        grasp=PlannedGrasp(P, N, names),
        q=ik.q.copy(),
        q_unscaled=q_un,
        q_scaled=q_sc,
        position_errors_m=ik.position_errors_m.copy(),
        normal_errors_rad=ik.normal_errors_rad.copy(),
        min_distances=md,
        collision_free=True,
        stages={"initial_grasp": q_ig, "grasp": ik.q.copy()},
        approach=approach_result,
    )
    if approach_result is not None and not approach_result.success:
        plan = replace(plan, reason=f"grasp found; approach failed: {approach_result.reason}")
    return plan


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
