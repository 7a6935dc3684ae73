r"""Judging one thumb contact (stages 4-7 of :func:`planning.planner.plan_ours`).

:func:`judge_thumb` runs, for one ranked thumb contact and its initial targets
(:func:`planning.initial_grasp.initial_targets`):

4. the **initial solve** (:func:`initial_solve`): the ``qp`` IK to the initial grasp at the
   thesis' Phase-3 tolerances, with the object, the table and self-collision as constraints;
   a thumb left farther than ``thumb_reach_tol`` from its contact is **unreachable** (the
   whole group sharing it is skipped: the thesis' reachability reuse, Section 5.3.3);
5. the **neighbour grasps** (:func:`ranked_grasps`, Alg. 5.5 stage 2) around the fingertips
   the initial solve reached, ranked by how far the candidate normals are beyond the pad cone
   of the fingertip normals there (the IK's own prediction of what it can reach), then by
   (5.4); the initial grasp itself first when it converged (stage 1);
6. per grasp, the **qualification** QT.1, QT.2 and the exact Q (QT.4,
   :func:`planning.qualification.qualify`) and the **reach** (:func:`reach_grasp`): the ``qp``
   IK from the initial configuration at the final tolerances, with up to ``retargets`` rounds
   of contact re-targeting (:func:`planning.retarget.retarget_contacts`);
7. the **verdict** on the grasp reached: the coal re-check against the IK's own model
   (:func:`planning.final_check.check_configuration`), then the true-surface verdict
   (:func:`planning.verdict.judge_grasp`: each pad's gap, penetration and angle to the TRUE
   normal where it meets the mesh, or the sensor's cloud with its normal uncertainty, the
   exact Q at those touch points, no other link on the surface); the first grasp that passes
   both is the plan's. A grasp the true surface refuses is tallied ``verdict_<test>``.

On a sensor cloud (:attr:`armhand.core.objects.ObjectModel.is_sensor`) the qualification runs
with the friction cone shrunk by the contact normals' uncertainty
(:func:`planning.qualification.effective_mu`), so no uncertainty widens what QT.1-QT.4 rely on.

Everything a judgement reads is one :class:`Scene` (built once per plan and grid, in each
worker of a pool from the same inputs); what it found is one :class:`Judgement`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from armhand.core.validation import as_choice
from armhand.ik.contact import PadContact
from armhand.ik.limits import CONTACT_D_MIN, GRASP_SELF_D_MIN
from planning.candidates import ContactSet, neighbour_grasps
from planning.clock import Clock
from planning.final_check import check_configuration
from planning.initial_grasp import HandRow, finger_spacing, hand_row
from planning.qualification import Qualification, Rejections, cone_friction, qualify
from planning.retarget import retarget_contacts
from planning.screens import Touchable, near_crease, pad_radius, screen_contacts, screen_points
from planning.verdict import Verdict, judge_grasp

if TYPE_CHECKING:
    from armhand.core.objects import ObjectModel
    from armhand.ik.result import IKResult
    from robots.arm_hand import ArmHand

__all__ = ["Scene", "Found", "Judgement", "judge_thumb", "initial_solve", "ranked_grasps",
           "reach_grasp", "build_scene", "true_verdict", "TABLE_SCREENS", "OBJECT_MODELS",
           "QUALIFICATION_TESTS"]  # fmt: skip

#: ``PlannerSettings.object_model``'s choices: how the IK sees a mesh
OBJECT_MODELS = ("parts", "hull")
#: ``PlannerSettings.table_screen``'s choices (:func:`planning.screens.screen_points`)
TABLE_SCREENS = ("height", "pad")
#: the qualification tests our planner runs (QT.3, the thesis' upper bound, costs more than
#: the exact Q it bounds)
QUALIFICATION_TESTS = ("QT.1", "QT.2", "QT.4")

Stop = Callable[[], bool] | None


@dataclass
class Scene:
    """What every thumb contact's judgement reads (built once per plan and grid).

    Attributes:
        screened: the candidates passing the table and access screens.
        ok: those within a pad's reach of the hull too, and on a sensor cloud not near a crease
            (the thumbs judged).
        touchable: the cloud points the other fingers may be put on.
        env: the IK's environment (the table and the object).
        spacing: the initial grasp's finger spacing (m).
        pad: the largest pad radius (m); ``pads``: the pad model (``None``: point contacts).
        d_min: the pad table screen's bound, the IK's ``d_min`` (``None``: the height screen).
        env_parts: the IK's environment with a mesh's convex parts for the fingertip pads
            (``settings.object_model`` ``"parts"`` and a mesh; else ``None``): used where the
            hull lies more than ``|CONTACT_D_MIN|`` off a contact (:meth:`environment`).
        row: the hand's finger row (:func:`planning.initial_grasp.hand_row`; ``None``: off).
        edge: the candidates near a crease (:func:`planning.screens.near_crease`; a sensor
            cloud's, all ``False`` otherwise).
    """

    robot: ArmHand
    obj: ObjectModel
    contacts: ContactSet
    settings: Any  # planning.planner.PlannerSettings (a layer below would import it upward)
    seed: int
    start: np.ndarray
    table_height: float
    screened: np.ndarray
    ok: np.ndarray
    touchable: Touchable
    env: Any
    spacing: float
    pad: float
    pads: PadContact | None
    d_min: float | None
    env_parts: Any = None
    row: HandRow | None = None
    edge: np.ndarray | None = None

    @classmethod
    def build(
        cls, robot: ArmHand, obj: ObjectModel, contacts: ContactSet, settings: Any, seed: int,
        start: np.ndarray, table_height: float,
    ) -> Scene:  # fmt: skip
        """The screens, the touchable cloud, the environment and the pad model of a plan."""
        from robots.environment import Environment, Table, object_obstacles

        s = settings
        pad = pad_radius(robot)
        pads = None if s.pad_cone is None else PadContact.of(robot, s.pad_cone, "settings.pad_cone")
        spacing = finger_spacing(robot) if s.finger_spacing is None else s.finger_spacing
        # the IK sees the object as its convex hull: a pad ends at most |CONTACT_D_MIN| inside
        # it, so a point deeper in a concavity than that plus tol_position is out of reach
        depth = s.tol_position - CONTACT_D_MIN
        pad_screen = as_choice("settings.table_screen", s.table_screen, TABLE_SCREENS) == "pad"
        d_min = s.d_min if pad_screen else None
        screened = screen_contacts(contacts, pad, table_height, d_min, s.tol_position)
        parts = as_choice("settings.object_model", s.object_model, OBJECT_MODELS) == "parts"
        crease = np.zeros(len(contacts.cloud), dtype=bool)
        edge = np.zeros(len(contacts.points), dtype=bool)
        if obj.is_sensor:  # a pad's reach: its radius and the IK's position tolerance
            crease = near_crease(contacts.cloud, contacts.cloud_normals, pad + s.tol_position)
            edge = crease[np.asarray(contacts.cloud_tree.query(contacts.points)[1])]
        return cls(
            robot, obj, contacts, s, int(seed), start, float(table_height),
            screened, screened & ~edge & (obj.model_depths(contacts.points, parts) <= depth),
            Touchable(contacts, pad, table_height,
                      ~crease & (obj.model_depths(contacts.cloud, parts) <= depth), d_min,
                      s.tol_position),
            Environment(Table(float(table_height)), [obj]), spacing, pad, pads, d_min,
            Environment(Table(float(table_height)), object_obstacles(obj))
            if parts and (obj.has_parts or obj.is_sensor) else None,
            hand_row(robot, start) if s.hand_row else None, edge,
        )  # fmt: skip

    def environment(self, P: np.ndarray | None = None) -> Any:
        """The IK's environment for contacts ``P``: the hull's (:attr:`env`, exact on a convex
        surface and the fewest rows) where it lies within ``|CONTACT_D_MIN|`` of every contact,
        else the convex parts' (:attr:`env_parts`, where there are; ``P`` ``None``: they)."""
        if self.env_parts is None:
            return self.env
        if P is not None and (self.obj.hull_depths(P) <= -CONTACT_D_MIN).all():
            return self.env
        return self.env_parts

    def ik_args(self, P: np.ndarray | None = None) -> dict[str, Any]:
        """The keyword arguments every solve of the plan shares (the environment for ``P``).
        On a sensor cloud, a solve to contacts ``P`` aims inside the cone the verdict allows
        there: the pad cone less the largest of the contacts' :data:`SENSOR_KAPPA` normal
        uncertainties (:func:`sensor_pad_cone`)."""
        s = self.settings
        cone = s.pad_cone
        if cone is not None and P is not None and self.obj.is_sensor:
            cone = sensor_pad_cone(cone, _sigma(self.obj, P))
        mode = s.self_collision_rows
        if mode is None:  # the robot's own choice, on a mesh (PlannerSettings)
            mode = False if self.obj.is_sensor else self.robot.ik_self_rows
        rows = {"self_collision": mode}
        return {"environment": self.environment(P), "d_min": s.d_min, "seed": self.seed,
                "pad_cone": cone, "options": rows}  # fmt: skip


def build_scene(robot: ArmHand, payload: bytes) -> Scene:
    """A worker's :class:`Scene` from the plan's pickled inputs (:mod:`planning.pool`)."""
    import pickle

    obj, contacts, settings, seed, start, table_height = pickle.loads(payload)
    return Scene.build(robot, obj, contacts, settings, seed, start, table_height)


@dataclass(frozen=True)
class Found:
    """A grasp that passed every stage: its contacts (thumb first), its exact Q, the IK's
    result, the coal re-check's distances, the initial grasp's configuration and the
    true-surface verdict."""

    points: np.ndarray
    normals: np.ndarray
    q_unscaled: float
    ik: IKResult
    min_distances: dict[str, float]
    q_initial: np.ndarray
    verdict: Verdict | None = None


@dataclass
class Judgement:
    """What judging one thumb contact found: its tallies (merged into the plan's in the
    thumbs' ranked order), whether the thumb was unreachable, the last failure reason it
    gave (``None``: none) and the grasp found (``None``: none)."""

    rejections: Rejections = field(default_factory=Rejections)
    counts: dict[str, int] = field(
        default_factory=lambda: dict.fromkeys(
            ("initial_grasps", "neighbours", "qualified", "retargeted", "seated", "closed"), 0
        )  # fmt: skip
    )
    solves: int = 0
    phases: dict[str, float] = field(default_factory=dict)
    reason: str | None = None
    unreachable: bool = False
    found: Found | None = None


def _stopped(stop: Stop) -> bool:
    return stop is not None and stop()


def initial_solve(sc: Scene, init: tuple[np.ndarray, np.ndarray], clock: Clock) -> IKResult:
    """Stage 4: the ``qp`` IK from the start to the initial targets ``init`` (points,
    normals) at the initial tolerances, within the initial solve's cap and the time left."""
    from armhand.ik.solve import solve_ik

    s = sc.settings
    return solve_ik(
        sc.robot, {"points": init[0], "normals": init[1]}, q0=sc.start,
        tol_position=s.initial_tol_position, tol_normal=s.initial_tol_normal,
        time_budget_s=clock.cap(s.initial_time_s), max_restarts=s.restarts,
        max_iterations=s.max_iterations, **sc.ik_args(init[0]),
    )  # fmt: skip


def ranked_grasps(sc: Scene, thumb: int, ig: IKResult) -> list[np.ndarray]:
    """Stage 5: the neighbour grasps of ``thumb`` around the fingertips of the initial
    configuration, best first: by the summed angle of the candidate normals beyond the pad
    cone of the fingertip normals (stable), then in (5.4)'s order; ``[-1]`` stands for the
    initial grasp itself, first when the initial solve converged."""
    c = sc.contacts
    cone = 0.0 if sc.pads is None else sc.pads.cone
    fk = sc.robot.forward_kinematics(ig.q)
    tips, tip_normals = fk.positions[1:], fk.normals[1:]
    grasps = neighbour_grasps(c, c.points[thumb], c.normals[thumb], tips, k=sc.settings.neighbours)
    if ig.success:
        grasps = [np.array([-1])] + grasps

    def beyond_cone(g: np.ndarray) -> float:
        if g[0] < 0:
            return 0.0
        cos = np.clip(np.sum(c.normals[g] * tip_normals, 1), -1, 1)
        return float(np.sum(np.maximum(np.arccos(cos) - cone, 0.0)))

    order = np.argsort([beyond_cone(g) for g in grasps], kind="stable")
    return [grasps[i] for i in order]


#: Adjacent non-thumb fingers' pads (their centres ``p - r n``) closer than this fraction of the
#: initial grasp's finger spacing (:attr:`Scene.spacing`) are refused before any IK: the
#: fingers' links would overlap (the Allegro's index and middle distal links, 12-15 mm deep,
#: at every local minimum of the ``qp`` IK on the YCB mustard bottle's neighbour grasps; the
#: Barrett's fingers 2 and 3 stand 50 mm apart side by side and cannot come closer). On a
#: curved object the pads lie nearer each other than their contacts (by ``(R - r) / R`` on a
#: ball of radius ``R``): the YCB apple's first placement on the Panda-Allegro, planned with
#: the pad gaps, failed at its 20 s budget with the contacts' (``/tmp`` runs, not committed).
SPACING_FLOOR = 0.5


def too_close(sc: Scene, P: np.ndarray, N: np.ndarray) -> bool:
    """Whether two adjacent non-thumb fingers' pads at contacts ``P`` with normals ``N``
    (thumb first; pad centres ``p - r n``, the contacts themselves for point contacts) lie
    closer than :data:`SPACING_FLOOR` times the finger spacing."""
    if len(P) < 3:
        return False
    C = P if sc.pads is None else sc.pads.centres(P, N)
    gaps = np.linalg.norm(np.diff(C[1:], axis=0), axis=1)
    return bool(gaps.min() < SPACING_FLOOR * sc.spacing)


def _sigma(obj: ObjectModel, P: np.ndarray) -> np.ndarray:
    """The normal uncertainty (rad) the tests allow for at contacts ``P``: on a sensor cloud
    :data:`SENSOR_KAPPA` times the nearest cloud point's (:attr:`armhand.core.objects.
    ObjectModel.normal_uncertainty`), as in the verdict; else zeros."""
    if not obj.is_sensor:
        return np.zeros(len(P))
    from planning.true_surface import cloud_nearest

    return allowed_uncertainty(obj)[cloud_nearest(obj, P).index]


def allowed_uncertainty(obj: ObjectModel) -> np.ndarray:
    """The per-point normal uncertainty (rad) every sensor test allows for: :data:`SENSOR_KAPPA`
    times :attr:`armhand.core.objects.ObjectModel.normal_uncertainty` (the qualification, the
    IK's cone, the verdict and :func:`closing_risk` alike)."""
    return np.asarray(SENSOR_KAPPA * obj.normal_uncertainty)


def sensor_pad_cone(cone: float, sigma: np.ndarray) -> float:
    """The pad cone an IK solve aims inside on a sensor cloud: ``max(0, cone - max sigma)``
    (``sigma`` the contacts' allowed uncertainties, :func:`_sigma`): the verdict's angle
    limit at contact ``i`` is ``cone + tol_normal - sigma_i``
    (:func:`planning.verdict.judge_grasp`), and the IK stops within ``tol_normal`` of its own
    cone."""
    return float(max(0.0, cone - float(np.max(sigma, initial=0.0))))


def _qualify(sc: Scene, P: np.ndarray, N: np.ndarray, rej: Rejections) -> Qualification:
    """QT.1, QT.2 and the exact Q of ``(P, N)``, the cone shrunk by the normals' uncertainty."""
    s = sc.settings
    friction = cone_friction(s.mu, _sigma(sc.obj, P))
    if friction is None:
        rej.add("uncertain_normal")
        return Qualification(False, "uncertain_normal", None, None)
    mu, each = friction
    return qualify(P, N, sc.contacts.centroid, mu=mu, contact_mu=each, t_q=s.t_q,
                   tests=QUALIFICATION_TESTS, rejections=rej)  # fmt: skip


def seat_fingers(sc: Scene, ik: IKResult, v: Verdict, clock: Clock) -> IKResult:
    """Stage 7's seating: from ``ik.q``, the ``qp`` IK to the touch points the verdict found
    (the true surface nearest each pad) with the true normals there, at ``seat_tol_position``
    (under the verdict's 1 mm gap) and the final normal tolerance: a pad the IK left within its
    5 mm tolerance but off the surface is pressed onto it."""
    from armhand.ik.solve import solve_ik

    s = sc.settings
    P = np.array([f.touch_point for f in v.fingers])
    N = np.array([f.normal for f in v.fingers])
    return solve_ik(
        sc.robot, {"points": P, "normals": N}, q0=ik.q, tol_position=s.seat_tol_position,
        tol_normal=s.tol_normal, time_budget_s=clock.cap(s.grasp_time_s), max_restarts=0,
        max_iterations=s.max_iterations, **sc.ik_args(),
    )  # fmt: skip


def verdict_stage(
    sc: Scene, ik: IKResult, clock: Clock, j: Judgement
) -> tuple[IKResult, dict[str, float], Verdict | None] | None:
    """Stage 7: the coal re-check and the true-surface verdict; where a finger fails it (a gap
    or a penetration) on a mesh or a primitive, first the fingers **closed** on the surface as
    the hand will close them (:func:`close_on_model`; taken if the closed configuration passes
    both), then up to ``seats`` rounds of :func:`seat_fingers`, each re-checked and re-judged.
    On a sensor cloud a grasp that passes must also survive its closing
    (:func:`closing_risk`). The solve (its ``q`` the closed one where the fingers were closed;
    its errors the solve's), its distances and its verdict, or ``None`` (tallied)."""
    s = sc.settings
    for round_ in range(s.seats + 1):
        with clock.stage("final_check"):
            md, free = check_configuration(sc.robot, ik.q, sc.obj, sc.table_height,
                                           parts=sc.env_parts is not None)  # fmt: skip
        if not free:
            j.rejections.add("collision")
            j.reason = "the grasps reached failed the coal re-check"
            return None
        if not s.verdict:
            return ik, md, None
        with clock.stage("verdict"):
            v = true_verdict(sc, ik.q)
        if v.success and sc.obj.is_sensor:
            with clock.stage("verdict"):
                why = closing_risk(sc, ik.q)
            if why is not None:
                j.rejections.add("verdict_closing")
                j.reason = f"the grasps reached could close on a wrong surface (last: {why})"
                return None
        if v.success:
            return ik, md, v
        if v.failed not in ("gap", "penetration", "angle") or clock.expired():
            break
        if round_ == 0 and v.failed != "angle" and not sc.obj.is_sensor:
            with clock.stage("verdict"):
                done = _closed_grasp(sc, ik)
            if done is not None:
                j.counts["closed"] += 1
                return done
        if round_ == s.seats:
            break
        with clock.stage("verdict"):
            seated = seat_fingers(sc, ik, v, clock)
        j.solves += 1
        if not seated.success:
            break
        ik = seated
        j.counts["seated"] += 1
    j.rejections.add(f"verdict_{v.failed}")
    j.reason = f"the grasps reached failed the true-surface verdict (last: {v.reason})"
    return None


def _closed_grasp(sc: Scene, ik: IKResult) -> tuple[IKResult, dict[str, float], Verdict] | None:
    """The solve with its fingers closed on the object (:func:`close_on_model`), its coal
    re-check, the approach's test of its end (:func:`approachable`) and its verdict, when it
    passes all three; else ``None``."""
    q_closed = close_on_model(sc, ik.q)
    if q_closed is None:
        return None
    md, free = check_configuration(sc.robot, q_closed, sc.obj, sc.table_height,
                                   parts=sc.env_parts is not None)  # fmt: skip
    if not free or not approachable(sc.robot, sc.environment(), q_closed, sc.settings.d_min):
        return None
    v = true_verdict(sc, q_closed)
    return (replace(ik, q=q_closed), md, v) if v.success else None


def approachable(robot: ArmHand, environment: Any, q: np.ndarray, d_min: float) -> bool:
    """Whether the approach motion can end at ``q`` (:func:`planning.approach.check_state`
    without the pads, as :func:`planning.approach.plan_approach` tests its ``q_grasp``): every
    link but a fingertip's ``d_min`` from ``environment``'s obstacles, the fingertip links' bodies
    at the contacts' own bound, the self pairs :data:`GRASP_SELF_D_MIN` apart. A solve keeps
    this through its distance rows; fingers closed past the solve (:func:`close_on_model`)
    need not: on a Panda-Allegro plan of the shampoo bottle (``armhand bench anywhere``,
    placement 2, the fingers' self rows on), a closed grasp with a finger's link 1.8 mm from
    the bottle passed the coal re-check (which asks only ``> 0``) and the approach then
    refused it."""
    from planning.approach import check_state
    from robots.configuration import Configuration

    config = Configuration(robot, q)
    check = check_state(robot, environment, config, q, d_min, GRASP_SELF_D_MIN, False)
    return check.valid


#: The gap and penetration a pad may show against a sensor cloud's nearest point (m): twice the
#: benchmark camera's 1.5 mm depth noise.
SENSOR_GAP_M = 0.003
#: On a sensor cloud the verdict's angle limits (and :func:`closing_risk`'s) take this many
#: normal uncertainties off the pad cone: one covers the true normal at about 90 % of the
#: points (:attr:`armhand.core.objects.ObjectModel.normal_uncertainty`), too few for three
#: contacts at once (``armhand bench anywhere --n 3``: 4 wrong answers of 96 with one, each a
#: pad 36-40 deg from the true normal after closing against the 35 deg limit).
SENSOR_KAPPA = 2.0


#: How far (m) the true surface may lie nearer or farther along a finger's push axis than a
#: sensor cloud's model puts it (its completed back is 1-5 mm off): :func:`closing_risk`.
CLOSING_DEPTH_M = 0.003


def closing_angles(
    robot: ArmHand, q: np.ndarray, obj: ObjectModel, pad_cone: float | None
) -> tuple[np.ndarray, np.ndarray]:
    """Each pad's angle to the surface it would meet were the surface :data:`CLOSING_DEPTH_M`
    nearer or farther along its push axis, and the verdict's limit there (:func:`closing_risk`):
    ``(angles, limits)``, each ``(2, F)`` (rows: ``-d``, ``+d``; rad; the limits less
    :data:`SENSOR_KAPPA` normal uncertainties)."""
    from planning.true_surface import nearest_surface
    from planning.verdict import TOL_NORMAL

    cone = 0.0 if pad_cone is None else float(pad_cone)
    n = len(robot.fingers)
    radii = np.zeros(n) if pad_cone is None else np.asarray(PadContact.of(robot, cone).radii)
    fk = robot.forward_kinematics(q)
    axes = np.asarray(fk.normals, dtype=float)
    centres = np.asarray(fk.positions, dtype=float) - radii[:, None] * axes
    sigma = allowed_uncertainty(obj)
    angles, limits = np.zeros((2, n)), np.zeros((2, n))
    for row, d in enumerate((-CLOSING_DEPTH_M, CLOSING_DEPTH_M)):
        surf = nearest_surface(obj, centres + d * axes)
        angles[row] = np.arccos(np.clip(np.einsum("ij,ij->i", axes, surf.normals), -1.0, 1.0))
        sig = sigma[surf.index] if len(sigma) and surf.index.min() >= 0 else 0.0
        limits[row] = np.maximum(0.0, cone + TOL_NORMAL - sig)
    return angles, limits


def closing_risk(sc: Scene, q: np.ndarray) -> str | None:
    """On a sensor cloud, whether a finger's closing could end on a surface facing the wrong
    way: each pad centre moved ``+-`` :data:`CLOSING_DEPTH_M` along its push axis ``n_i`` (where
    it would touch were the surface that much nearer or farther), the model's surface nearest
    it must face the finger within the verdict's angle limit there (the pad cone and the
    tolerance less the normal's uncertainty; :mod:`planning.verdict`; :func:`closing_angles`).
    A pad near a rim or an edge, where the normal turns within a few millimetres, fails. The
    failing finger and its angle, or ``None``."""
    angles, limits = closing_angles(sc.robot, q, sc.obj, sc.settings.pad_cone)
    for row, d in enumerate((-CLOSING_DEPTH_M, CLOSING_DEPTH_M)):
        bad = np.flatnonzero(angles[row] > limits[row])
        if bad.size:
            i = int(bad[0])
            return (f"{sc.robot.fingers[i].name} would push {np.degrees(angles[row, i]):.1f} deg "
                    f"from the surface {d * 1e3:+.0f} mm along its axis (max "
                    f"{np.degrees(limits[row, i]):.1f} deg)")  # fmt: skip
    return None


def close_on_model(sc: Scene, q: np.ndarray) -> np.ndarray | None:
    """``q`` with every finger closed onto the planner's object (:func:`planning.closing.
    close_fingers`), or ``None`` when some finger finds no surface within its travel."""
    from planning.closing import close_fingers

    n = len(sc.robot.fingers)
    radii = np.zeros(n) if sc.pads is None else np.asarray(sc.pads.radii)
    c = close_fingers(sc.robot, q, sc.obj, radii)
    return c.q if all(c.touched) else None


def true_verdict(sc: Scene, q: np.ndarray) -> Verdict:
    """Stage 7's true-surface verdict of ``q`` (:func:`planning.verdict.judge_grasp`) with the
    plan's contact model, friction, threshold and table; on a sensor cloud, its per-point
    normal uncertainty and a gap and penetration of :data:`SENSOR_GAP_M` (the nearest noisy
    point lies up to that off the surface the IK's hull of the points bounds; the hand closes
    its fingers on the object, :mod:`planning.closing`, and ``armhand bench anywhere`` judges
    the grasp on the true mesh after that)."""
    s = sc.settings
    if not sc.obj.is_sensor:
        return judge_grasp(sc.robot, q, sc.obj, pad_cone=s.pad_cone, mu=s.mu, t_q=s.t_q,
                           table_height=sc.table_height)  # fmt: skip
    return judge_grasp(sc.robot, q, sc.obj, pad_cone=s.pad_cone, mu=s.mu, t_q=s.t_q,
                       table_height=sc.table_height,
                       normal_uncertainty=allowed_uncertainty(sc.obj),
                       max_gap=SENSOR_GAP_M, max_penetration=SENSOR_GAP_M)  # fmt: skip


def _retarget(
    sc: Scene, ik: IKResult, P: np.ndarray, N: np.ndarray, j: Judgement
) -> tuple[np.ndarray, np.ndarray] | None:
    """The re-targeted contacts after the short solve ``ik`` (the thumb's kept), or ``None``
    when they fail the table screen or two fingers share a point."""
    s = sc.settings
    cone = 0.0 if sc.pads is None else sc.pads.cone
    radii = None if sc.pads is None else sc.pads.radii[1:]
    fk = sc.robot.forward_kinematics(ik.q)
    P23, N23 = retarget_contacts(
        sc.contacts, fk.positions[1:], fk.normals[1:], s.retarget_radius, s.tol_position,
        s.tol_normal, radii, cone, sc.touchable.mask,
    )  # fmt: skip
    P2, N2 = np.vstack([P[:1], P23]), np.vstack([N[:1], N23])
    kept = screen_points(P2, N2, sc.pad, sc.table_height, sc.d_min, s.tol_position).all()
    if not kept or len({tuple(p) for p in P2}) < len(sc.robot.fingers):
        j.rejections.add("retarget")
        return None
    return P2, N2


def reach_grasp(
    sc: Scene, P: np.ndarray, N: np.ndarray, qual: Qualification, q_from: np.ndarray,
    clock: Clock, j: Judgement, stop: Stop = None,
) -> tuple[IKResult | None, np.ndarray, np.ndarray, Qualification]:  # fmt: skip
    """Stage 6's reach: the ``qp`` IK to the qualified grasp ``(P, N)`` from ``q_from`` at the
    final tolerances; while it falls short, up to ``retargets`` rounds of re-targeting (each
    re-qualified; a round failing a screen or the qualification ends the rounds). Returns the
    last solve (``None``: the budget ran out first) and the grasp and qualification it solved
    for."""
    from armhand.ik.solve import solve_ik

    s = sc.settings
    ik = None
    for round_ in range(s.retargets + 1):
        if clock.remaining() <= 0 or _stopped(stop):
            break
        with clock.stage("reachability"):
            ik = solve_ik(
                sc.robot, {"points": P, "normals": N}, q0=q_from, tol_position=s.tol_position,
                tol_normal=s.tol_normal, time_budget_s=clock.cap(s.grasp_time_s),
                max_restarts=0, max_iterations=s.max_iterations, **sc.ik_args(P),
            )  # fmt: skip
        j.solves += 1
        if ik.success or round_ == s.retargets:
            break
        with clock.stage("qualification"):
            moved = _retarget(sc, ik, P, N, j)
            qual2 = None if moved is None else _qualify(sc, moved[0], moved[1], j.rejections)
        if moved is None or qual2 is None:
            break
        if too_close(sc, moved[0], moved[1]):
            j.rejections.add("spacing")
            break
        if not qual2.passed:
            break
        (P, N), qual, q_from = moved, qual2, ik.q
        j.counts["retargeted"] += 1
    return ik, P, N, qual


def _grasp_contacts(
    sc: Scene, thumb: int, init: tuple[np.ndarray, np.ndarray], g: np.ndarray
) -> tuple[np.ndarray, np.ndarray] | None:
    """The contacts of grasp ``g`` (``[-1]``: the initial targets), thumb first; ``None``
    when one of them fails a single-contact screen."""
    if g[0] < 0:
        return init
    if not sc.ok[g].all():
        return None
    c = sc.contacts
    return np.vstack([c.points[thumb], c.points[g]]), np.vstack([c.normals[thumb], c.normals[g]])


def judge_thumb(
    sc: Scene, thumb: int, init: tuple[np.ndarray, np.ndarray], deadline: float,
    stop: Stop = None,
) -> Judgement:  # fmt: skip
    """Stages 4-7 (module docstring) for one thumb contact, until a grasp passes the verdict;
    until ``deadline`` (``time.perf_counter()`` seconds, :meth:`planning.clock.Clock.until`),
    and (in a pool) until ``stop()`` says an earlier thumb has already succeeded (the
    judgement is then dropped)."""
    s = sc.settings
    clock = Clock.until(deadline)
    j = Judgement(phases=clock.phases)
    if clock.expired():
        return j
    with clock.stage("initial_grasp"):
        ig = initial_solve(sc, init, clock)
    j.solves += 1
    if ig.position_errors_m[0] > s.thumb_reach_tol:
        j.rejections.add("thumb_unreachable")
        j.unreachable = True
        j.reason = "no thumb contact was reachable without collisions"
        return j
    j.counts["initial_grasps"] += 1
    grasps = ranked_grasps(sc, thumb, ig)
    j.counts["neighbours"] += len(grasps)
    tried = 0
    for g in grasps:
        if tried >= s.grasps_per_thumb or clock.expired() or _stopped(stop):
            break
        contacts = _grasp_contacts(sc, thumb, init, g)
        if contacts is None:  # a contact failing a single-contact screen (any of them)
            j.rejections.add("table")
            continue
        if too_close(sc, contacts[0], contacts[1]):
            j.rejections.add("spacing")
            continue
        with clock.stage("qualification"):
            qual = _qualify(sc, contacts[0], contacts[1], j.rejections)
        if not qual.passed:
            continue
        j.counts["qualified"] += 1
        tried += 1
        ik, P, N, qual = reach_grasp(sc, *contacts, qual, ig.q, clock, j, stop)
        if ik is None:
            break  # the budget ran out before the solve
        if not ik.success:
            j.rejections.add("ik")
            j.reason = "no qualified grasp was reached by the IK within the budget"
            continue
        checked = verdict_stage(sc, ik, clock, j)
        if checked is None:
            continue
        ik, md, v = checked
        j.found = Found(P, N, float(qual.q_unscaled), ik, md, ig.q.copy(), v)
        break
    if tried == 0 and j.reason is None:
        j.reason = "no grasp around the reachable thumb contacts passed the qualification tests"
    return j
