r"""The approach motion (issue 12, item 5; beyond the thesis, whose Section 5.3.4 leaves collision
checking and motion planning as future work): a pre-grasp and a collision-free joint path from a
start configuration to it and on into the grasp.

**Pre-grasp.** The fingers opened back along the contact normals: with ``p_i`` the contacts and
``n_i`` the unit push directions (inward object normals, thumb first), first the hand alone
opened from the grasp, the arm still (:func:`open_fingers`: each fingertip moved back by ``d``
along ``n_i`` by the fingers' joints, as far as they allow), then, if that state or its segment
into the grasp is not valid, the pre-grasp that puts each
fingertip on ``p_i - d n_i`` with its normal along ``n_i``, solved by the ``qp`` IK
(:func:`armhand.ik.solve.solve_ik`, started at the grasp ``q_grasp``, with the table and the
objects as distance constraints; the normals within ``pregrasp_tol_normal``, 20 degrees by
default, since they only matter at the grasp). It is accepted when every robot geometry, **the
fingertip pads included**, clears the table and the objects by ``d_min``, every active
self-collision pair is at least ``self_d_min`` apart, and the straight joint segment from
it into the grasp (below) is valid; otherwise ``d`` is halved (``d, d/2, d/4``). The fingertips
back off along ``-n_i`` with its downward part removed (:func:`backoff_directions`: a fingertip
under an object backs off sideways, not into the table). A second candidate is the
**preshape**: the arm at the grasp and the hand in its ``q_home`` posture (wide open), its
segment into the grasp the fingers closing. RRT-Connect (below) runs to the first candidate
and, if it finds no path within an even share of the time left, to the next; the approach is
reported infeasible, with each try's reason, when no candidate is valid.

**Validity.** A state ``q`` is valid for the free motion when it lies within the joint limits,
every robot geometry (pads included) is at least ``d_min`` from the table and every object
(:meth:`robots.environment.Environment.distances` with ``include_pads=True``; the base is not
checked against the table it stands on) and every active self pair (:mod:`robots.self_distance`)
is at least ``self_d_min`` apart. Some palm-finger pairs are near-permanent: at ``q_home``
the Barrett palm is 6.1 mm from fingers 2 and 3's proximal links and the Allegro palm 6.1 mm
from the thumb's, so the self test is the one the IK's success uses (every self pair
``>= self_d_min``, the IK's ``d_min``, 5 mm by default), not the obstacles' ``d_min``. On the
last segment (pre-grasp to grasp) the pads are allowed to touch the object: they are left out
against the objects (the Environment's default pairs), everything else must stay ``d_min`` away.

**Path.** First the straight joint segment from ``q_start`` to the pre-grasp, interpolated as
below and every state checked as in the re-check (midpoints first, so a blocked segment is
refused after a few checks: :func:`bisection_order`); where it is valid, it is the path (no
search). Otherwise RRT-Connect (OMPL) in the joint space, bounded by the joint limits, from
``q_start`` to the pre-grasp; OMPL checks motions at a resolution of ``resolution_rad`` (its
``StateValidityCheckingResolution`` is a fraction of the space's extent, set to
``resolution_rad / extent``: OMPL's checked states are at most ``resolution_rad`` apart in the
Euclidean norm, hence in every joint). The solution is simplified (shortcuts, with the same
checks; a fixed number of OMPL's step-bounded ``reduceVertices`` rounds and one
``partialShortcutPath``, not its timed ``simplify``, whose result depends on the clock), then
interpolated linearly so that consecutive states differ by at most
``resolution_rad`` in every joint: a segment ``a -> b`` gets ``k = ceil(max_j |b_j - a_j| /
resolution_rad)`` steps. Every interpolated state is re-checked here (coal, full distances),
independently of OMPL's own checks; the straight segment into the grasp is interpolated and
checked the same way.

**Determinism and caps.** OMPL's global seed is set from ``seed`` before every plan
(``ompl.util.RNG.setSeed``; verified: two plans in one process with the same seed are bit-
identical, another seed gives another path), so a plan that finishes inside its time cap is the
same path for the same seed. The pre-grasp is rounded to :data:`PREGRASP_GRID` first: the IK's
last bits vary between identical solves (ProxSuite), and RRT-Connect amplifies a one-ulp change
of its goal into another path. Every stage runs against one deadline (``time_budget_s``): the
IK's budgets, ``ss.solve(t)``, the simplification and the re-check loops; a run that reaches it
says ``max_time``. OMPL's objects live in a context that clears and frees them (no nanobind
"leaked function" warnings at exit), and its log is silenced.
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.status import CONVERGED, INFEASIBLE, MAX_TIME, check_status
from armhand.core.validation import as_array, as_nonnegative, as_positive, as_unit_vectors
from armhand.ik.limits import CONTACT_D_MIN
from planning.final_check import QP_SLACK_M

if TYPE_CHECKING:
    from robots.arm_hand import ArmHand
    from robots.environment import Environment

__all__ = [
    "ApproachResult",
    "plan_approach",
    "interpolate_path",
    "StateCheck",
    "check_state",
    "open_fingers",
    "backoff_directions",
]


#: the approach's statuses (from :data:`armhand.core.status.STATUSES`)
STATUSES = (CONVERGED, INFEASIBLE, MAX_TIME)

#: the IK's default distance bound (m), the self-collision test of its success
SELF_D_MIN = 0.005

#: the pre-grasp IK's normal tolerance (rad): moving every tip back by ``d`` along its own
#: normal while keeping the normal exact asks more of a three-finger hand than it has (the
#: Barrett at d = 30 mm: 7 deg off at 3 deg, found at 20 deg), and the normals only matter at
#: the grasp
PREGRASP_TOL_NORMAL = float(np.deg2rad(20.0))

#: the self pairs measured for the report are those within this of ``self_d_min`` (m)
SELF_REPORT_DISTANCE = 0.02

#: the pre-grasp is rounded to this grid (rad) before planning: the ``qp`` IK with distance
#: rows returns results that differ in the last bits for identical inputs (ProxSuite's dense
#: solver, measured in tests/test_ik_solve.py), and RRT-Connect's path from a goal one ulp
#: away is another path; 1e-10 rad is far below every tolerance and far above that noise
PREGRASP_GRID = 1e-10

#: the hand is opened from the grasp (:func:`open_fingers`, the preshape) only when its
#: fingertips are this close to their contacts (m): backing off from elsewhere would not back
#: off from them
OPEN_FROM = 0.01

#: rounds of OMPL's ``reduceVertices`` shortcutting (each bounded by the path's state count)
SIMPLIFY_ROUNDS = 4
#: The part of each pre-grasp's share of the time that RRT-Connect leaves for re-checking the
#: path it returns (:func:`_path_through`): a search that found its path at the very end of
#: its share left no time for the re-check (``armhand bench anywhere``, the YCB tomato soup can
#: at placement 2: "time budget spent re-checking the path (state 0)" after 10 s).
RECHECK_RESERVE = 0.25


@dataclass(frozen=True)
class ApproachResult:
    """A planned approach (module docstring).

    Attributes:
        success: a path was found and every interpolated state passed the re-check.
        status: ``"converged"`` (success), ``"infeasible"`` (the start, the grasp or every
            pre-grasp tried is invalid) or ``"max_time"`` (the time budget ran out).
        reason: what went wrong (empty on success).
        q_pregrasp: the pre-grasp (physical joint order; ``None`` when none was found).
        pregrasp_distance: the ``d`` of the pre-grasp (m; ``nan`` when none, and for the
            preshape).
        pregrasp_kind: how the pre-grasp was made: ``"opened"`` (the hand opened back along
            the normals, the arm still: :func:`open_fingers`), ``"ik"`` (the IK on the
            backed-off contacts), ``"preshape"`` (the arm at the grasp, the hand in its
            ``q_home`` posture); ``""`` when none.
        path: ``(k, nq)`` physical joint vectors from ``q_start`` through ``q_pregrasp`` to
            ``q_grasp`` (robot joint order; ``(0, nq)`` on failure).
        pregrasp_index: the row of ``path`` that is ``q_pregrasp`` (``-1`` on failure).
        resolution_rad: the largest joint change between consecutive states of ``path``.
        d_min: the robot-obstacle distance bound (m).
        self_d_min: the self-collision distance bound (m).
        n_states_checked: states checked (OMPL's validity calls and the re-checks).
        min_distances: along ``path``, obstacle name -> the smallest distance of any checked
            geometry (pads included before the pre-grasp, not against the objects after it),
            and ``"self"`` -> the smallest self-pair distance, where it is below
            ``self_d_min + SELF_REPORT_DISTANCE`` (m; empty on failure).
        phases: wall time per stage (``"pregrasp"``, ``"plan"``, ``"simplify"``, ``"check"``,
            ``"total"``); :attr:`time_s` is the total.
    """

    success: bool
    status: str
    reason: str
    q_pregrasp: FloatArray | None
    pregrasp_distance: float
    path: FloatArray
    pregrasp_index: int
    resolution_rad: float
    d_min: float
    self_d_min: float
    n_states_checked: int
    min_distances: dict[str, float] = field(default_factory=dict)
    phases: dict[str, float] = field(default_factory=dict)
    pregrasp_kind: str = ""

    @property
    def time_s(self) -> float:
        """The approach plan's wall time (s)."""
        return float(self.phases.get("total", math.nan))

    def __post_init__(self) -> None:
        check_status(self.status, "ApproachResult.status")
        if self.status not in STATUSES:
            raise ValueError(f"approach status {self.status!r}; expected one of {STATUSES}")

    def to_json(self) -> dict[str, Any]:
        """The record: every field as plain values (``path`` as a list of joint vectors)."""
        return {
            "success": bool(self.success),
            "status": self.status,
            "reason": self.reason,
            "q_pregrasp": None if self.q_pregrasp is None else np.asarray(self.q_pregrasp).tolist(),
            "pregrasp_distance": float(self.pregrasp_distance),
            "pregrasp_kind": self.pregrasp_kind,
            "path": np.asarray(self.path, dtype=float).tolist(),
            "pregrasp_index": int(self.pregrasp_index),
            "resolution_rad": float(self.resolution_rad),
            "d_min": float(self.d_min),
            "self_d_min": float(self.self_d_min),
            "n_states_checked": int(self.n_states_checked),
            "min_distances": {k: float(v) for k, v in self.min_distances.items()},
            "time_s": self.time_s,
            "phases": {k: float(v) for k, v in self.phases.items()},
        }

    @property
    def min_distance(self) -> float:
        """The smallest robot-obstacle distance along the path (``inf`` if none)."""
        return min((v for k, v in self.min_distances.items() if k != "self"), default=math.inf)


# ---------------------------------------------------------------------------------- validity
@dataclass(frozen=True)
class StateCheck:
    """One state's check: ``valid``, the closest pair's description, and (``full``) the
    smallest distance per obstacle and ``"self"``."""

    valid: bool
    worst: str
    min_distances: dict[str, float]


def check_state(
    robot: ArmHand,
    environment: Environment,
    configuration: Any,
    q: FloatArray,
    d_min: float,
    self_d_min: float,
    pads_on_objects: bool,
    full: bool = False,
    report_below: float = math.inf,
) -> StateCheck:
    """Whether ``q`` is valid (module docstring: limits, obstacles at ``d_min`` with or
    without the pads against the objects, self pairs at ``self_d_min``; without the pads,
    the fingertip links' bodies against the objects at the grasp's own bound,
    :data:`armhand.ik.limits.CONTACT_D_MIN`).

    ``configuration`` is a physical :class:`robots.configuration.Configuration` of ``robot``
    that is moved to ``q``. Without ``full`` only the pairs the broad phases put within the
    bounds are measured (the verdict is the same either way); with it every robot-obstacle
    pair is, and the self pairs within ``self_d_min + SELF_REPORT_DISTANCE`` (a hand has
    hundreds of self pairs, 13 ms a state for all of the Allegro's 369, measured), so
    ``min_distances`` holds every obstacle's exact minimum and ``"self"`` where it is below
    that bound. ``report_below`` (``>= d_min``; with ``full``) leaves out the obstacle pairs
    farther apart than it: a caller whose running minimum of every obstacle is already at most
    ``report_below`` (:func:`_recheck`) loses nothing, and the verdict is the same.
    """
    from robots.self_distance import self_distances

    if not robot.within_limits(q, 1e-9):
        bad = robot.limit_violations(q)[0]
        return StateCheck(False, f"joint {bad}", {})
    configuration.update(q)
    cut_env = max(report_below, d_min) if full else d_min
    cut_self = self_d_min + (SELF_REPORT_DISTANCE if full else 0.0)
    mins: dict[str, float] = {}
    worst, worst_gap = "", math.inf
    for d in environment.distances(
        configuration, cut_env, include_pads=pads_on_objects, jacobians=False
    ):
        mins[d.obstacle] = min(mins.get(d.obstacle, math.inf), d.distance)
        # without the pads (the grasp and the segment into it) a fingertip link's body may
        # touch the object as the grasp itself does (armhand.ik.limits.CONTACT_D_MIN, less the
        # QPs' slack on that bound: planning.final_check.QP_SLACK_M; seen: -1.0000x mm)
        contact = d.contact_link and not pads_on_objects
        bound = CONTACT_D_MIN - QP_SLACK_M if contact else d_min
        gap = d.distance - bound
        if gap < worst_gap:
            worst, worst_gap = f"{d.geometry} - {d.obstacle} at {d.distance * 1e3:.1f} mm", gap
    own = self_distances(configuration, cut_self, environment.tolerance, jacobians=False)
    if own:
        mins["self"] = min(e.distance for e in own)
    for e in own:
        gap = e.distance - self_d_min
        if gap < worst_gap:
            worst = f"{e.geometry_a} - {e.geometry_b} (self) at {e.distance * 1e3:.1f} mm"
            worst_gap = gap
    return StateCheck(worst_gap >= -1e-12, worst, mins)


def interpolate_path(waypoints: ArrayLike, resolution: float) -> FloatArray:
    """Waypoints joined by straight joint-space segments, each split into ``k = ceil(max_j
    |b_j - a_j| / resolution)`` equal steps (consecutive states differ by at most
    ``resolution`` in every joint; the waypoints are kept)."""
    W = as_array("waypoints", waypoints, (None, None))
    res = as_positive("resolution", resolution)
    if W.shape[0] == 0:
        return W.copy()
    out = [W[:1]]
    for a, b in zip(W[:-1], W[1:]):
        k = max(1, math.ceil(float(np.max(np.abs(b - a))) / res - 1e-12))
        t = np.arange(1, k + 1)[:, None] / k
        seg = a + t * (b - a)
        seg[-1] = b
        out.append(seg)
    return np.vstack(out)


# ---------------------------------------------------------------------------------- OMPL
@contextmanager
def _ompl_setup(
    lower: FloatArray, upper: FloatArray, valid: Callable[[Any], bool], resolution: float
) -> Iterator[tuple[Any, Any]]:
    """An OMPL ``SimpleSetup`` in the box ``[lower, upper]`` with validity ``valid`` and motion
    checks every ``resolution`` (Euclidean), cleared and freed on exit."""
    import ompl.base as ob
    import ompl.geometric as og
    import ompl.util as ou

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    n = int(lower.size)
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(lower[i]))
        bounds.setHigh(i, float(upper[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    try:
        ss.setStateValidityChecker(valid)
        si = ss.getSpaceInformation()
        si.setStateValidityCheckingResolution(min(1.0, resolution / space.getMaximumExtent()))
        ss.setPlanner(og.RRTConnect(si))
        yield ss, space
    finally:
        ss.clear()
        del ss
        gc.collect()


def _ompl_state(space: Any, q: FloatArray) -> Any:
    s = space.allocState()
    for i, v in enumerate(q):
        s[i] = float(v)
    return s


def _rrt_connect(
    lower: FloatArray,
    upper: FloatArray,
    valid: Callable[[FloatArray], bool],
    q_start: FloatArray,
    q_goal: FloatArray,
    resolution: float,
    seed: int,
    deadline: float,
    times: dict[str, float],
) -> FloatArray | None:
    """RRT-Connect from ``q_start`` to ``q_goal``, simplified; its waypoints, or ``None`` when
    no exact solution was found before ``deadline``."""
    import ompl.util as ou

    n = int(lower.size)

    def ompl_valid(s: Any) -> bool:
        return bool(valid(np.fromiter((s[i] for i in range(n)), float, n)))

    ou.RNG.setSeed(int(seed) % (2**31 - 1) + 1)  # OMPL rejects a zero seed
    out: FloatArray | None = None
    with _ompl_setup(lower, upper, ompl_valid, resolution) as (ss, space):
        ss.setStartAndGoalStates(_ompl_state(space, q_start), _ompl_state(space, q_goal))
        t0 = time.perf_counter()
        ss.solve(max(1e-3, deadline - t0))
        times["plan"] += time.perf_counter() - t0
        if ss.haveExactSolutionPath():
            t1 = time.perf_counter()
            path = ss.getSolutionPath()
            simplifier = ss.getPathSimplifier()
            # step-bounded shortcuts (OMPL's timed simplify would make the path depend on
            # the clock); each round checks its shortcuts like the planner's motions
            for _ in range(SIMPLIFY_ROUNDS):
                if time.perf_counter() > deadline or not simplifier.reduceVertices(path):
                    break
            if time.perf_counter() < deadline:
                simplifier.partialShortcutPath(path)
            out = np.array(
                [[path.getState(k)[i] for i in range(n)] for k in range(path.getStateCount())]
            )
            times["simplify"] += time.perf_counter() - t1
    if out is not None:  # OMPL's ends are copies of ours: make them bit-identical
        out[0], out[-1] = q_start, q_goal
    return out


# ----------------------------------------------------------------------------- pre-grasp
def backoff_directions(normals: ArrayLike) -> FloatArray:
    """The directions the fingertips open back along: ``-n_i`` without its downward part
    (``z`` clipped at 0, renormalised; a fingertip pushing up from under an object backs off
    sideways, not into the table), unit, ``(F, 3)``."""
    B = -as_unit_vectors("normals", normals)
    B[:, 2] = np.maximum(B[:, 2], 0.0)
    norms = np.linalg.norm(B, axis=1)
    flat = norms < 1e-9  # a push straight up: back off... straight down is the table; stay
    B[flat] = 0.0
    B[~flat] /= norms[~flat, None]
    return B


def open_fingers(
    robot: ArmHand,
    q_grasp: ArrayLike,
    normals: ArrayLike,
    distance: float,
    iterations: int = 30,
    max_step: float = 0.2,
) -> FloatArray:
    """The hand opened from ``q_grasp`` with the arm still: each fingertip moved back by
    ``distance`` along its contact's push direction (``normals``), by the fingers' joints
    alone (damped least squares on the stacked fingertip position Jacobians' hand columns,
    ``iterations`` steps of at most ``max_step`` rad per joint, within the joint limits), along
    :func:`backoff_directions`. A
    finger with fewer joints than three moves as close as it can (least squares); the caller
    checks the result."""
    from robots.configuration import Configuration

    c = Configuration(robot, robot.check_q(q_grasp, "q_grasp"))
    B = backoff_directions(normals)
    cols = list(c.hand_columns)
    target = c.positions + float(distance) * B
    lo, hi = robot.lower[cols], robot.upper[cols]
    for _ in range(int(iterations)):
        err = (target - c.positions).reshape(-1)
        if float(np.max(np.abs(err))) < 1e-4:
            break
        J = c.position_jacobians.reshape(-1, c.nv)[:, cols]
        dq = np.linalg.solve(J.T @ J + 1e-4 * np.eye(len(cols)), J.T @ err)
        dq *= min(1.0, max_step / max(float(np.max(np.abs(dq))), 1e-12))
        q = c.q.copy()
        q[cols] = np.clip(q[cols] + dq, lo, hi)
        c.update(q)
    return np.asarray(c.q, dtype=float).copy()


# --------------------------------------------------------------------------------- the plan
def plan_approach(
    robot: ArmHand,
    environment: Environment,
    q_start: ArrayLike,
    q_grasp: ArrayLike,
    points: ArrayLike,
    normals: ArrayLike,
    pregrasp_distance: float = 0.03,
    pregrasp_tol_normal: float = PREGRASP_TOL_NORMAL,
    resolution_rad: float = 0.02,
    d_min: float = 0.005,
    self_d_min: float = SELF_D_MIN,
    time_budget_s: float = 2.0,
    seed: int = 0,
    pad_cone: float | None = None,
) -> ApproachResult:
    """Plan the approach from ``q_start`` to the grasp ``q_grasp`` (module docstring): the two
    ends checked, the pre-grasp candidates (:func:`_pregrasp_candidates`), then RRT-Connect to
    each in turn with every state re-checked (:func:`_path_through`).

    Args:
        robot: the arm-hand system.
        environment: the table and the objects (the grasped object among them).
        q_start: start configuration (physical model, robot joint order).
        q_grasp: the grasp configuration (e.g. :func:`armhand.ik.solve.solve_ik`'s ``q``).
        points: ``(F, 3)`` the grasp's contacts, thumb first (m, base frame).
        normals: ``(F, 3)`` unit push directions (inward object normals), thumb first.
        pregrasp_distance: ``d``, how far the fingertips open back along the normals (m).
        pregrasp_tol_normal: the pre-grasp IK's tolerance on the fingertip normals (rad; the
            position tolerance is the IK's 5 mm).
        resolution_rad: the largest joint change between consecutive checked states (rad).
        d_min: the smallest allowed robot-obstacle distance (m).
        self_d_min: the smallest allowed self-pair distance (m; the IK's ``d_min``).
        time_budget_s: wall-time cap of the whole plan (s).
        seed: OMPL's seed (same seed, same path when the plan ends inside its cap).
        pad_cone: the grasp's contact model (:func:`armhand.ik.solve.solve_ik`'s): ``None``
            point contacts, an angle: rolling pad contacts, whose pads the pre-grasp backs off
            along the normals.

    Returns:
        An :class:`ApproachResult`.

    Raises:
        InputError: a bad input, naming the field (shapes, NaN, non-unit normals, a
            non-positive resolution or budget).
    """
    t_begin = time.perf_counter()
    run = _Run.checked(
        robot, environment, q_start, q_grasp, points, normals, pregrasp_distance,
        pregrasp_tol_normal, resolution_rad, d_min, self_d_min, time_budget_s, seed,
        pad_cone, t_begin,
    )  # fmt: skip
    start = run.check(run.qs, pads=True)
    if not start.valid:
        return run.done(INFEASIBLE, f"q_start is in collision: {start.worst}")
    grasp = run.check(run.qg, pads=False)
    if not grasp.valid:
        return run.done(INFEASIBLE, f"q_grasp is in collision (pads excluded): {grasp.worst}")
    t0 = time.perf_counter()
    candidates, tries = _pregrasp_candidates(run)
    run.times["pregrasp"] = time.perf_counter() - t0
    if not candidates:
        if time.perf_counter() >= run.deadline:
            return run.done(MAX_TIME, "time budget spent finding a pre-grasp: " + "; ".join(tries))
        return run.done(INFEASIBLE, "no valid pre-grasp: " + "; ".join(tries))
    return _path_through(run, candidates)


#: A pre-grasp candidate: its configuration, its checked segment into the grasp, the distance
#: ``d`` it backs off (NaN: the preshape) and how it was made ("opened", "ik", "preshape").
_Candidate = tuple[FloatArray, FloatArray, float, str]


@dataclass
class _Run:
    """One approach plan's checked inputs, its clock and its state checks."""

    robot: ArmHand
    environment: Environment
    qs: FloatArray
    qg: FloatArray
    P: FloatArray
    N: FloatArray
    d0: float
    tol_n: float
    res: float
    clr: float
    self_clr: float
    pad: Any
    pad_cone: float | None
    budget: float
    seed: int
    t_begin: float
    deadline: float
    config: Any
    times: dict[str, float]
    n_checked: int = 0

    @classmethod
    def checked(
        cls, robot: ArmHand, environment: Environment, q_start: ArrayLike, q_grasp: ArrayLike,
        points: ArrayLike, normals: ArrayLike, pregrasp_distance: float,
        pregrasp_tol_normal: float, resolution_rad: float, d_min: float,
        self_d_min: float, time_budget_s: float, seed: int, pad_cone: float | None,
        t_begin: float,
    ) -> _Run:  # fmt: skip
        """The inputs of :func:`plan_approach`, checked (one-line errors naming the field)."""
        from armhand.ik.contact import PadContact
        from robots.configuration import Configuration

        qs = robot.check_q(q_start, "q_start").copy()
        qg = robot.check_q(q_grasp, "q_grasp").copy()
        F = len(robot.fingers)
        P = as_array("points", points, (F, 3))
        N = as_unit_vectors("normals", normals)
        if N.shape[0] != F:
            raise InputError("normals", f"expected shape ({F}, 3), got {N.shape}")
        d0 = as_positive("pregrasp_distance", pregrasp_distance)
        tol_n = as_positive("pregrasp_tol_normal", pregrasp_tol_normal)
        res = as_positive("resolution_rad", resolution_rad)
        clr = as_nonnegative("d_min", d_min)
        self_clr = as_nonnegative("self_d_min", self_d_min)
        pad = None if pad_cone is None else PadContact.of(robot, pad_cone)
        budget = as_positive("time_budget_s", time_budget_s)
        if not hasattr(environment, "distances"):
            raise InputError("environment", "expected a robots.environment.Environment")
        times = {"pregrasp": 0.0, "plan": 0.0, "simplify": 0.0, "check": 0.0}
        return cls(
            robot, environment, qs, qg, P, N, d0, tol_n, res, clr, self_clr, pad, pad_cone,
            budget, seed, t_begin, t_begin + budget, Configuration(robot, qs), times,
        )  # fmt: skip

    def check(
        self, q: FloatArray, pads: bool, full: bool = False, report_below: float = math.inf
    ) -> StateCheck:
        """:func:`check_state` of ``q``, counted."""
        self.n_checked += 1
        return check_state(self.robot, self.environment, self.config, q, self.clr,
                           self.self_clr, pads, full, report_below)  # fmt: skip

    def done(self, status: str, reason: str, **kw: Any) -> ApproachResult:
        """The result, with the times and the number of states checked."""
        self.times["total"] = time.perf_counter() - self.t_begin
        base: dict[str, Any] = {
            "q_pregrasp": None,
            "pregrasp_distance": math.nan,
            "path": np.zeros((0, self.robot.nq)),
            "pregrasp_index": -1,
            "min_distances": {},
        }
        base.update(kw)
        return ApproachResult(
            success=status == CONVERGED,
            status=status,
            reason=reason,
            resolution_rad=self.res,
            d_min=self.clr,
            self_d_min=self.self_clr,
            n_states_checked=self.n_checked,
            phases=dict(self.times),
            **base,
        )

    def segment_into_grasp(self, q_pre: FloatArray) -> tuple[FloatArray | None, str]:
        """The straight segment from a pre-grasp into the grasp, or ``None`` and what it hits
        (its ends are checked by the caller)."""
        segment = interpolate_path([q_pre, self.qg], self.res)
        for q in segment[1:-1]:
            c = self.check(q, pads=False)
            if not c.valid:
                return None, c.worst
        return segment, ""


def _pregrasp_candidates(run: _Run) -> tuple[list[_Candidate], list[str]]:
    """The pre-grasps (module docstring): along the normals (each distance ``d, d/2, d/4``:
    the hand opened with the arm still, cheap, then the IK) until one is valid, then the
    preshape (the arm at the grasp, the hand in its ``q_home`` posture), the wider opening
    RRT-Connect falls back to. Returns them and the reasons of the tries that failed."""
    from robots.configuration import Configuration

    tries: list[str] = []
    # opening the hand backs off from the grasp's own fingertips: only where they are on the
    # contacts (pad contacts: the pads' points along the normals)
    fk = Configuration(run.robot, run.qg)
    touch = fk.positions
    if run.pad is not None:
        touch = run.pad.touch_points(fk.positions, fk.normals, run.N)
    off = float(np.max(np.linalg.norm(touch - run.P, axis=1)))
    opens = off <= OPEN_FROM
    if not opens:
        tries.append(f"hand opened, preshape: the grasp's fingertips are {off * 1e3:.0f} mm "
                     "from their contacts")  # fmt: skip
    candidates = _along_normals(run, opens, tries)
    hand = list(run.config.hand_columns)
    q_shape = run.qg.copy()
    q_shape[hand] = run.robot.q_home[hand]
    if opens and run.deadline > time.perf_counter() and not np.array_equal(q_shape, run.qg):
        pre = run.check(q_shape, pads=True)
        segment, hit = run.segment_into_grasp(q_shape) if pre.valid else (None, pre.worst)
        if segment is None:
            tries.append(f"preshape: {hit}")
        else:
            candidates.append((q_shape, segment, math.nan, "preshape"))
    return candidates, tries


def _along_normals(run: _Run, opens: bool, tries: list[str]) -> list[_Candidate]:
    """The first valid pre-grasp backed off along the normals (``[]``: none), each distance
    tried with the hand opened (where ``opens``), then by the IK; failures go to ``tries``."""
    from armhand.ik.solve import solve_ik
    from armhand.ik.targets import GraspTarget

    distances = (run.d0, run.d0 / 2, run.d0 / 4)
    trials = [(d, how) for d in distances for how in (("opened", "ik") if opens else ("ik",))]
    n_ik = len(distances)
    for d, how in trials:
        left = run.deadline - time.perf_counter()
        if left <= 0:
            break
        label = f"d = {d * 1e3:.1f} mm ({'hand opened' if how == 'opened' else 'IK'})"
        if how == "opened":
            q_try = open_fingers(run.robot, run.qg, run.N, d)
        else:
            ik = solve_ik(
                run.robot,
                GraspTarget(run.P + d * backoff_directions(run.N), run.N, "pregrasp"),
                q0=run.qg,
                environment=run.environment,
                d_min=max(run.clr, run.self_clr),
                tol_normal=run.tol_n,
                time_budget_s=left / (n_ik + 1),  # leave time to plan
                seed=run.seed,
                pad_cone=run.pad_cone,
            )
            n_ik -= 1
            if not ik.success:
                tries.append(f"{label}: {ik.status}")
                continue
            q_try = ik.q
        grid = np.round(q_try / PREGRASP_GRID) * PREGRASP_GRID
        q_ik = np.clip(grid, run.robot.lower, run.robot.upper)
        pre = run.check(q_ik, pads=True)
        if not pre.valid:
            tries.append(f"{label}: pre-grasp too close: {pre.worst}")
            continue
        segment, hit = run.segment_into_grasp(q_ik)
        if segment is None:
            tries.append(f"{label}: the segment into the grasp hits {hit}")
            continue
        return [(q_ik, segment, d, how)]
    return []


def _path_through(run: _Run, candidates: list[_Candidate]) -> ApproachResult:
    """RRT-Connect from the start to each pre-grasp in turn (an even share of the time left
    each), the path interpolated and every state re-checked; a path failing the re-check is
    planned again with OMPL's checks twice as dense."""

    def free(q: FloatArray) -> bool:
        return run.check(q, pads=True).valid

    reasons: list[str] = []
    found: dict[str, Any] = {}
    for q_pre, final, d_used, kind in candidates:  # the straight segments first
        direct = _straight(run, q_pre, final, {"q_pregrasp": q_pre, "pregrasp_distance": d_used,
                                               "pregrasp_kind": kind})  # fmt: skip
        if direct is not None:
            return direct
    for n_cand, (q_pre, final, d_used, kind) in enumerate(candidates):
        found = {"q_pregrasp": q_pre, "pregrasp_distance": d_used, "pregrasp_kind": kind}
        now = time.perf_counter()
        share = now + (run.deadline - now) / (len(candidates) - n_cand)
        ompl_resolution = run.res
        failed = ""
        while True:
            # RRT-Connect's cap leaves part of the share for re-checking the path it returns
            t = time.perf_counter()
            cap = t + (1.0 - RECHECK_RESERVE) * max(0.0, share - t)
            waypoints = _rrt_connect(run.robot.lower, run.robot.upper, free, run.qs, q_pre,
                                     ompl_resolution, run.seed, cap, run.times)  # fmt: skip
            if waypoints is None:
                why = f"; the last path failed the re-check at {failed}" if failed else ""
                reasons.append(f"to the {kind} pre-grasp: none within its share{why}")
                break
            approach = interpolate_path(waypoints, run.res)
            path = np.vstack([approach, final[1:]])
            k_pre = approach.shape[0] - 1
            out = _recheck(run, path, k_pre, found)
            if isinstance(out, ApproachResult):
                return out
            failed = out
            # a state between two of OMPL's checks failed: plan again, checks twice as dense
            ompl_resolution /= 2
    return run.done(
        MAX_TIME,
        f"RRT-Connect found no path within the budget ({run.budget:g} s): " + "; ".join(reasons),
        **found,
    )


def bisection_order(n: int) -> list[int]:
    """The indices ``0..n-1`` ends first, then by halving: ``0, n-1``, the middle, the quarter
    points, ... (each once), so that a segment blocked anywhere meets a blocked state early."""
    if n <= 0:
        return []
    order, seen = [0, n - 1] if n > 1 else [0], {0, n - 1}
    spans = [(0, n - 1)]
    while spans:
        nxt = []
        for a, b in spans:
            if b - a < 2:
                continue
            m = (a + b) // 2
            if m not in seen:
                seen.add(m)
                order.append(m)
            nxt += [(a, m), (m, b)]
        spans = nxt
    return order


def _straight(
    run: _Run, q_pre: FloatArray, final: FloatArray, found: dict[str, Any]
) -> ApproachResult | None:
    """The straight joint segment from the start to ``q_pre`` and on into the grasp
    (``final``), checked by :func:`_recheck` in :func:`bisection_order`: the approach when
    every state is valid, ``None`` at the first invalid one or at the deadline (RRT-Connect then
    searches)."""
    approach = interpolate_path(np.stack([run.qs, q_pre]), run.res)
    path = np.vstack([approach, final[1:]])
    out = _recheck(run, path, approach.shape[0] - 1, found, bisection_order(path.shape[0]))
    return out if isinstance(out, ApproachResult) and out.success else None


def _recheck(
    run: _Run, path: FloatArray, k_pre: int, found: dict[str, Any],
    order: list[int] | None = None,
) -> ApproachResult | str:  # fmt: skip
    """Every state of ``path`` re-checked (coal, full distances; the pads only up to the
    pre-grasp ``k_pre``), in ``order`` (default: along the path): the result when the path
    passes or the deadline passes, else the failing state's description.

    The path's minimum per obstacle is exact without measuring every pair at every state: once
    each obstacle has a running minimum, a pair farther apart than the largest of them can lower
    none (``report_below`` of :func:`check_state`), nor break the clearance."""
    t0 = time.perf_counter()
    mins: dict[str, float] = {}
    names = {ob.name for ob in run.environment.obstacles}
    for k in range(path.shape[0]) if order is None else order:
        q = path[k]
        if time.perf_counter() > run.deadline:
            run.times["check"] += time.perf_counter() - t0
            return run.done(MAX_TIME, f"time budget spent re-checking the path (state {k})",
                            **found)  # fmt: skip
        seen = [mins[name] for name in names if name in mins]
        cut = max(seen) if len(seen) == len(names) else math.inf
        c = run.check(q, pads=k <= k_pre, full=True, report_below=cut)
        if not c.valid:
            run.times["check"] += time.perf_counter() - t0
            return f"state {k} of {path.shape[0]}: {c.worst}"
        for name, v in c.min_distances.items():
            mins[name] = min(mins.get(name, math.inf), v)
    run.times["check"] += time.perf_counter() - t0
    return run.done(CONVERGED, "", path=path, pregrasp_index=k_pre, min_distances=mins, **found)
