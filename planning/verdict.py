r"""The true-surface verdict of a planned grasp (issue 19 item 1): :func:`judge_grasp`.

The planner chooses contacts on a sampled cloud and checks the robot against the object's
convex hull (:func:`planning.final_check.check_configuration`); this judge measures the
configuration ``q`` against the TRUE surface (:mod:`planning.true_surface`: a primitive's exact
shape, the triangle mesh itself, or the sensor's cloud), independently of how ``q`` was found.

**Fingers** (thumb first). A pad contact (``pad_cone`` given) is the pad sphere of radius
``r_i`` centred at ``c_i = p_i(q) - r_i n_i(q)`` (:class:`armhand.ik.contact.PadContact`); a
point contact (``pad_cone=None``) is the tip point itself (``r_i = 0``, ``c_i = p_i``). With
``x_i`` the true surface point nearest ``c_i``, ``m_i`` the true inward normal there and
``s_i`` the signed distance of ``c_i``:

* the gap ``g_i = s_i - r_i`` (> 0: a gap, < 0: penetration) must satisfy
  ``-max_penetration <= g_i <= max_gap``;
* the angle ``theta_i = angle(n_i(q), m_i)`` between the finger's push axis (the pad's axis,
  the tip normal of forward kinematics) and the true normal must satisfy
  ``theta_i <= max(0, alpha + tol_normal - sigma_i)`` with ``alpha`` the pad cone (0 for a point
  contact) and ``sigma_i`` the normal's uncertainty at ``x_i`` (``normal_uncertainty``; 0 when
  not given).

**Quality**: the exact Ferrari-Canny Q (QT.1, QT.2, QT.4 of :func:`planning.qualification.
qualify`, as the planner runs them) of the touch points ``x_i`` with the true normals ``m_i``
about the object's centroid, must reach ``t_Q``. An uncertain normal shrinks the friction cone:
``mu_i = tan(max(0, atan(mu) - sigma_i))``, and the smallest ``mu_i`` is used at every contact
(conservative; why not each contact its own, :attr:`quality.grasp.Grasp.contact_mu`:
:data:`planning.qualification.SHARED_CONE`).

**The rest of the robot**: every collision geometry except the fingertip pads at a positive
distance from the true surface (``link_contact``); the other geometries of a pad's own link
(the distal link's body) may touch it, as the IK lets them (``contact_d_min``), but not lie
deeper in it than ``max_penetration`` (a cloud gives no depth: they are left out there); every
geometry not fixed to the world at or above the table top (``table``); no self-collision
(``self``). Against a mesh, coal's BVH distance is exact outside the mesh, crossing triangles
reads 0 (coal gives no depth against a mesh) and a geometry wholly inside a closed part reads
minus its distance (the witness point's side of the nearest face, :mod:`planning.true_surface`).
Against a cloud, the distance is the nearest cloud point's to the geometry (coal point queries on
the points that can be nearest by the bounding spheres).

The verdict's ``failed`` is the first failing test of :data:`VERDICT_TESTS`: gap, penetration,
angle (each naming the first finger, thumb first, that fails it), quality, link_contact, table,
self.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.output import finite_json
from armhand.core.validation import as_array, as_nonnegative, as_positive
from planning.qualification import MU, T_Q
from planning.true_surface import SurfaceQuery, nearest_surface

if TYPE_CHECKING:
    from armhand.core.objects import ObjectModel
    from robots.arm_hand import ArmHand
    from robots.configuration import Configuration

__all__ = ["FingerVerdict", "Verdict", "judge_grasp", "VERDICT_TESTS", "TOL_NORMAL"]


#: The verdict's tests, in the order they decide ``Verdict.failed``.
VERDICT_TESTS = ("gap", "penetration", "angle", "quality", "link_contact", "table", "self")
#: The angle tolerance beyond the pad cone (rad): the planner's IK tolerance, 5 degrees.
TOL_NORMAL = float(np.deg2rad(5.0))


@dataclass(frozen=True)
class FingerVerdict:
    """One finger against the true surface (module docstring).

    Attributes:
        finger: the finger's name (thumb first).
        touch_point: ``x_i``, the true surface point nearest the pad's centre (base frame, m).
        normal: ``m_i``, the true inward unit normal there.
        gap_m: ``g_i`` (m; > 0 a gap, < 0 penetration).
        angle_rad: ``theta_i``, the push axis against ``m_i``.
        ok: every finger test passed.
        failed: ``"gap"``, ``"penetration"``, ``"angle"`` or ``None``.
    """

    finger: str
    touch_point: FloatArray
    normal: FloatArray
    gap_m: float
    angle_rad: float
    ok: bool
    failed: str | None

    def to_json(self) -> dict[str, Any]:
        """Strict JSON (``None`` for non-finite numbers)."""
        return {
            "finger": self.finger,
            "touch_point": [float(v) for v in self.touch_point],
            "normal": [float(v) for v in self.normal],
            "gap_m": finite_json(self.gap_m),
            "angle_rad": finite_json(self.angle_rad),
            "ok": self.ok,
            "failed": self.failed,
        }


@dataclass(frozen=True)
class Verdict:
    """The true-surface verdict of a grasp (module docstring).

    Attributes:
        success: every test passed.
        failed: the first failing test (:data:`VERDICT_TESTS`) or ``None``.
        reason: one sentence naming the finger or geometry and the figure (``""`` on success).
        fingers: per finger, thumb first.
        q_exact: the exact Q at the touch points with the true normals (0 when not force
            closure).
        link_distance_m: the smallest distance of a non-pad geometry to the true surface.
        table_distance_m: the smallest distance of a robot geometry to the table top.
        self_distance_m: the smallest self-collision distance.
        time_s: the judge's wall time.
    """

    success: bool
    failed: str | None
    reason: str
    fingers: tuple[FingerVerdict, ...]
    q_exact: float
    link_distance_m: float
    table_distance_m: float
    self_distance_m: float
    time_s: float

    def to_json(self) -> dict[str, Any]:
        """Strict JSON (``None`` for non-finite numbers)."""
        return {
            "success": self.success,
            "failed": self.failed,
            "reason": self.reason,
            "fingers": [f.to_json() for f in self.fingers],
            "q_exact": finite_json(self.q_exact),
            "link_distance_m": finite_json(self.link_distance_m),
            "table_distance_m": finite_json(self.table_distance_m),
            "self_distance_m": finite_json(self.self_distance_m),
            "time_s": float(self.time_s),
        }


def _uncertainty(obj: ObjectModel, value: ArrayLike | None) -> FloatArray | float:
    """``normal_uncertainty`` checked: a scalar, or one value per cloud point (rad, >= 0)."""
    if value is None:
        return 0.0
    arr = as_array("normal_uncertainty", value)
    if arr.ndim == 0:
        return as_nonnegative("normal_uncertainty", arr)
    if obj.faces is not None or arr.shape != (len(obj.points),):
        raise InputError(
            "normal_uncertainty",
            f"expected a scalar or one value per cloud point ({len(obj.points)}), "
            f"got shape {arr.shape}",
        )
    if (arr < 0).any():
        raise InputError("normal_uncertainty", "must be >= 0 (rad)")
    return arr


def _finger_test(
    gap: float, angle: float, limit: float, max_gap: float, max_pen: float
) -> str | None:
    """The first failing finger test (``None``: passed)."""
    if gap > max_gap:
        return "gap"
    if gap < -max_pen:
        return "penetration"
    if angle > limit:
        return "angle"
    return None


def _finger_reason(name: str, test: str, gap: float, angle: float, limit: float,
                   max_gap: float, max_pen: float) -> str:  # fmt: skip
    """The sentence of a failed finger test."""
    if test == "gap":
        return f"{name}'s pad is {gap * 1e3:.1f} mm off the true surface (max {max_gap * 1e3:g} mm)"
    if test == "penetration":
        return (
            f"{name}'s pad is {-gap * 1e3:.1f} mm inside the true surface "
            f"(max {max_pen * 1e3:g} mm)"
        )
    return (
        f"{name} pushes {np.degrees(angle):.1f} deg from the true normal "
        f"(max {np.degrees(limit):.1f} deg)"
    )


def _angles(axes: FloatArray, normals: FloatArray) -> FloatArray:
    """Angles between unit rows (rad; ``atan2(|u x v|, u.v)``, accurate near 0)."""
    cross = np.linalg.norm(np.cross(axes, normals), axis=1)
    return np.asarray(np.arctan2(cross, np.einsum("ij,ij->i", axes, normals)))


def _self_distance(c: Configuration) -> tuple[float, str]:
    """The smallest self-collision distance and the pair's sentence."""
    from robots.self_distance import self_distances

    ds = self_distances(c, jacobians=False)
    if not ds:
        return np.inf, ""
    e = min(ds, key=lambda s: s.distance)
    return e.distance, f"{e.geometry_a} and {e.geometry_b} collide ({e.distance * 1e3:.1f} mm)"


def _rest_of_robot(
    c: Configuration, obj: ObjectModel, table_height: float, max_penetration: float
) -> dict[str, Any]:
    """Link, table and self distances with the nearest geometry's name (module docstring)."""
    from armhand.core.objects.shapes import Primitive
    from robots.environment import Environment, Obstacle, Table

    obstacles: list[Obstacle] = []
    if isinstance(obj, Primitive):
        obstacles = [Obstacle.from_object(obj)]
    elif obj.faces is not None:
        obstacles = [Obstacle(obj.name, obj._cached("verdict_bvh", obj.to_coal), np.eye(4))]
    env = Environment(Table(table_height), obstacles)
    link, link_name, table, table_name = np.inf, "", np.inf, ""
    for d in env.distances(c, jacobians=False):
        if d.obstacle == "table":
            if d.distance < table:
                table, table_name = d.distance, d.geometry
            continue
        dist = d.distance
        if obj.faces is not None and not isinstance(obj, Primitive):
            dist = _mesh_link_distance(obj, dist, d.point_robot)
        if d.contact_link and dist >= -max_penetration:
            continue  # the link carrying a pad: touching allowed (no deeper than the pad)
        if dist < link:
            link, link_name = dist, d.geometry
    if obj.faces is None:
        link, link_name = _cloud_link_distance(c, obj)
    sd, self_reason = _self_distance(c)
    return {"link": (link, link_name), "table": (table, table_name), "self": (sd, self_reason)}


def _mesh_link_distance(obj: ObjectModel, d: float, witness: FloatArray) -> float:
    """The BVH distance (coal) made signed: 0 when crossing the triangles, ``-d`` when the robot's
    witness point lies inside the nearest face (a geometry wholly inside a closed part)."""
    if d <= 0.0:
        return 0.0
    s = nearest_surface(obj, np.asarray(witness, dtype=float)[None])
    return -d if s.signed_distances[0] < 0.0 else d


def _cloud_link_distance(c: Configuration, obj: ObjectModel) -> tuple[float, str]:
    """The smallest distance from a cloud point to a non-pad geometry (coal point queries,
    pruned by the bound ``|p - o| - R`` of each geometry's bounding sphere ``(o, R)``)."""
    import coal

    from robots.environment import distance_request
    from robots.self_distance import local_bounding_spheres, sphere_centres

    gm = c.collision_model
    local, radii = local_bounding_spheres(gm)
    centres = sphere_centres(c.geometry_transforms, local)
    pads = set(c.robot.fingertip_geometries)
    pad_joints = {int(o.parentJoint) for o in gm.geometryObjects if o.name in pads}
    request, point = distance_request(), coal.Sphere(1e-9)
    at = coal.Transform3s()
    # |p - o| - R bounds a point's distance to the geometry from below: the geometries nearest
    # by it first, each one's points in order of it, stopping where it passes the best so far
    todo = []
    for g, go in enumerate(gm.geometryObjects):
        if int(go.parentJoint) in pad_joints:
            continue  # a pad, or the link carrying one (touching allowed, module docstring)
        lower = np.linalg.norm(obj.points - centres[g], axis=1) - radii[g]
        todo.append((float(lower.min()), g, lower))
    best, name = np.inf, ""
    for low, g, lower in sorted(todo, key=lambda t: t[:2]):
        if low >= best:
            break
        go = gm.geometryObjects[g]
        M = c.geometry_data.oMg[g]
        T = coal.Transform3s(M.rotation, M.translation)
        for i in np.argsort(lower, kind="stable"):
            if lower[i] >= best:
                break
            at.setTranslation(obj.points[i])
            d = coal.distance(go.geometry, T, point, at, request, coal.DistanceResult())
            if d < best:
                best, name = float(d), str(go.name)
    return best, name


def _check_inputs(robot: ArmHand, q: ArrayLike, pad_cone: float | None, values: dict[str, Any]
                  ) -> tuple[FloatArray, FloatArray, float]:  # fmt: skip
    """``q``, the pad radii (0 for point contacts) and the cone (0 for point contacts)."""
    from armhand.ik.contact import PadContact

    qq = robot.check_q(q, "q")
    for name in ("max_gap", "max_penetration", "tol_normal"):
        values[name] = as_nonnegative(name, values[name])
    for name in ("mu", "t_q"):
        values[name] = as_positive(name, values[name])
    values["table_height"] = float(as_array("table_height", values["table_height"], ()))
    if pad_cone is None:
        return qq, np.zeros(len(robot.fingers)), 0.0
    pads = PadContact.of(robot, pad_cone)
    return qq, np.asarray(pads.radii, dtype=float), pads.cone


def _quality(obj: ObjectModel, surf: SurfaceQuery, sigma: FloatArray, mu: float, t_q: float
             ) -> tuple[float, bool]:  # fmt: skip
    """The exact Q at the true contacts with ``mu_eff = min_i tan(max(0, atan(mu) - sigma_i))``
    and whether it reaches ``t_q`` (module docstring)."""
    from planning.qualification import cone_friction, qualify

    friction = cone_friction(mu, sigma)
    if friction is None:
        return 0.0, False
    mu_eff, each = friction
    qual = qualify(surf.points, surf.normals, obj.centroid, mu=mu_eff, contact_mu=each, t_q=t_q,
                   tests=("QT.1", "QT.2", "QT.4"))  # fmt: skip
    return qual.q_unscaled, qual.passed


def judge_grasp(
    robot: ArmHand,
    q: ArrayLike,
    obj: ObjectModel,
    *,
    pad_cone: float | None,
    mu: float = MU,
    t_q: float = T_Q,
    table_height: float = 0.0,
    max_gap: float = 1e-3,
    max_penetration: float = 1e-3,
    normal_uncertainty: ArrayLike | None = None,
    tol_normal: float = TOL_NORMAL,
) -> Verdict:
    """Judge the grasp of ``robot`` at ``q`` on ``obj``'s TRUE surface (module docstring).

    Args:
        robot: the arm-hand system.
        q: its physical configuration.
        obj: the object in the base frame (a primitive, a mesh or a cloud).
        pad_cone: the pad cone ``alpha`` (rad) of rolling pad contacts; ``None``: point contacts.
        mu: friction coefficient (Table 5.1).
        t_q: the quality threshold ``t_Q`` (Table 5.1).
        table_height: z of the table top.
        max_gap: the largest gap a contact may leave (m).
        max_penetration: the deepest a pad may sink into the surface (m).
        normal_uncertainty: ``sigma`` (rad): a scalar, or one per cloud point.
        tol_normal: the angle tolerance beyond the cone (rad; the IK's, 5 degrees).
    """
    t0 = time.perf_counter()
    values = {"max_gap": max_gap, "max_penetration": max_penetration, "tol_normal": tol_normal,
              "mu": mu, "t_q": t_q, "table_height": table_height}  # fmt: skip
    qq, radii, cone = _check_inputs(robot, q, pad_cone, values)
    unc = _uncertainty(obj, normal_uncertainty)
    from robots.configuration import Configuration

    c = Configuration(robot, qq)
    axes = np.asarray(c.normals, dtype=float)
    surf = nearest_surface(obj, np.asarray(c.positions, dtype=float) - radii[:, None] * axes)
    sigma = unc[surf.index] if isinstance(unc, np.ndarray) else np.full(len(radii), unc)
    gaps = surf.signed_distances - radii
    angles = _angles(axes, surf.normals)
    limits = np.maximum(0.0, cone + values["tol_normal"] - sigma)
    fingers, reasons = [], []
    for i, f in enumerate(robot.fingers):
        args = (float(gaps[i]), float(angles[i]), float(limits[i]), values["max_gap"],
                values["max_penetration"])  # fmt: skip
        test = _finger_test(*args)
        reasons.append((test, "" if test is None else _finger_reason(f.name, test, *args)))
        fingers.append(FingerVerdict(f.name, surf.points[i].copy(), surf.normals[i].copy(),
                                     args[0], args[1], test is None, test))  # fmt: skip
    q_exact, q_ok = _quality(obj, surf, sigma, values["mu"], values["t_q"])
    rest = _rest_of_robot(c, obj, values["table_height"], values["max_penetration"])
    failed, reason = _first_failure(reasons, q_exact, q_ok, values["t_q"], rest)
    return Verdict(failed is None, failed, reason, tuple(fingers), float(q_exact),
                   float(rest["link"][0]), float(rest["table"][0]), float(rest["self"][0]),
                   time.perf_counter() - t0)  # fmt: skip


def _first_failure(reasons: list[tuple[str | None, str]], q_exact: float, q_ok: bool,
                   t_q: float, rest: dict[str, Any]) -> tuple[str | None, str]:  # fmt: skip
    """The first failing test of :data:`VERDICT_TESTS` and its sentence."""
    for test in ("gap", "penetration", "angle"):
        for t, why in reasons:
            if t == test:
                return test, why
    if not q_ok:
        if q_exact <= 0.0:
            return "quality", "the grasp is not force closure at the true contacts"
        return "quality", f"the exact Q at the true contacts is {q_exact:.3g} (min {t_q:g})"
    link, name = rest["link"]
    if not link > 0.0:
        return "link_contact", f"{name} touches the true surface ({link * 1e3:.1f} mm)"
    table, name = rest["table"]
    if table < 0.0:
        return "table", f"{name} is {-table * 1e3:.1f} mm below the table top"
    sd, why = rest["self"]
    if not sd > 0.0:
        return "self", why
    return None, ""
