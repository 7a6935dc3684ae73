"""Our planner (planning.planner): its grasps re-checked independently of it.

The checks do not use the planner's code: the contacts against the can's closed-form surface,
the fingertips by the robot's forward kinematics, the exact Q recomputed from the grasp, and
the collisions by coal queries built here from Pinocchio's placements.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from armhand.core.errors import InputError
from armhand.core.objects.catalogue import builtin_object
from planning.planner import PlannerSettings, plan_grasp, plan_ours
from quality.exact import exact_quality
from quality.grasp import Grasp

X, Y = 0.6, 0.0


@pytest.fixture(scope="module")
def can_plan(kb):  # type: ignore[no-untyped-def]
    can = builtin_object("can").placed(X, Y, 0.0)
    return can, plan_ours(kb, can, seed=0, time_budget_s=30.0, approach=False)


def _can_surface_distance(can, p: np.ndarray) -> float:  # type: ignore[no-untyped-def]
    """Distance of p to the can's surface (closed form of a cylinder of radius r, height 2h)."""
    local = np.linalg.inv(can.object_in_base) @ np.append(p, 1.0)
    x, y, z = local[:3]
    rho = np.hypot(x, y)
    dr, dz = rho - can.r, abs(z) - can.h
    if dr <= 0 and dz <= 0:
        return float(-min(-dr, -dz))
    return float(np.hypot(max(dr, 0.0), max(dz, 0.0)))


def test_the_planned_grasp_holds_up_to_independent_checks(kb, can_plan) -> None:  # type: ignore[no-untyped-def]
    can, plan = can_plan
    assert plan.success, plan.reason
    g = plan.grasp
    assert g is not None and plan.q is not None
    # contacts on the can's surface (sampled from its exact surface: < 1 mm)
    for p in g.points:
        assert abs(_can_surface_distance(can, p)) < 1e-3
    # fingertips where the grasp says, by forward kinematics: each pad sphere (radius r,
    # centred r behind the tip point along the tip normal) touches its contact, the pad's
    # point with the contact normal as outward normal within 5 mm of it, inside the pad cone
    assert plan.pad_cone_rad is not None and plan.pad_radii_m is not None
    r = np.array([f.pad_radius for f in kb.fingers])
    np.testing.assert_array_equal(plan.pad_radii_m, r)
    P = kb.fingertip_positions(plan.q)
    N = kb.fingertip_normals(plan.q)
    centres = P - r[:, None] * N
    touch = centres + r[:, None] * g.normals
    assert np.max(np.linalg.norm(touch - g.points, axis=1)) <= 0.005 + 1e-9
    ang = np.arccos(np.clip(np.sum(N * g.normals, axis=1), -1, 1))
    assert np.max(ang) <= plan.pad_cone_rad + np.deg2rad(5.0) + 1e-9
    # and the pads are on the can's exact surface (within 5 mm, at most 1 mm deep)
    for c, rr in zip(centres, r):
        gap = _can_surface_distance(can, c) - rr
        assert -0.001 - 1e-9 <= gap <= 0.005, gap
    assert kb.within_limits(plan.q)
    # force closure by the exact Q, recomputed about the can's centre
    centre = can.object_in_base[:3, 3] + can.object_in_base[:3, :3] @ np.zeros(3)
    q = exact_quality(Grasp.create(g.points, g.normals, mu=0.5, center=centre))
    assert q.lower >= 2.5e-4
    assert plan.q_unscaled is not None and plan.q_scaled is not None
    assert plan.q_scaled <= plan.q_unscaled


def test_the_planned_configuration_is_collision_free_by_coal(kb, can_plan) -> None:  # type: ignore[no-untyped-def]
    import coal

    can, plan = can_plan
    model, gm = kb.model, kb.collision_model
    data, gd = model.createData(), pin.GeometryData(gm)
    pin.framesForwardKinematics(model, data, plan.q)
    pin.updateGeometryPlacements(model, data, gm, gd)
    T = can.object_in_base
    can_geo = coal.Cylinder(can.r, 2 * can.h)
    can_tf = coal.Transform3s(T[:3, :3], T[:3, 3])
    table = coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)
    tips = {int(g.parentJoint) for g in gm.geometryObjects if g.name in kb.fingertip_geometries}
    for k, g in enumerate(gm.geometryObjects):
        M = gd.oMg[k]
        tf = coal.Transform3s(M.rotation, M.translation)
        req, res = coal.DistanceRequest(), coal.DistanceResult()
        d_obj = coal.distance(g.geometry, tf, can_geo, can_tf, req, res)
        if int(g.parentJoint) in tips:
            assert d_obj >= -0.001 - 1e-6, g.name  # fingertips: touching, <= 1 mm deep
        else:
            assert d_obj > 0.0, g.name
        if g.parentJoint != 0:  # the base stands on the table
            res = coal.DistanceResult()
            assert coal.distance(g.geometry, tf, table, coal.Transform3s(), req, res) >= -1e-9
    # no self-collision among the active pairs
    pin.computeCollisions(model, data, gm, gd, plan.q, False)
    assert not any(r.isCollision() for r in gd.collisionResults)


def test_point_contacts_reach_the_tip_points(kb) -> None:  # type: ignore[no-untyped-def]
    """With the thesis' point contacts (``pad_cone=None``) the tip points themselves lie on the
    contacts and the tip normals along the contact normals, by forward kinematics."""
    can = builtin_object("can").placed(X, Y, 0.0)
    plan = plan_ours(kb, can, seed=0, time_budget_s=30.0, approach=False,
                     settings=PlannerSettings(pad_cone=None))  # fmt: skip
    assert plan.success, plan.reason
    assert plan.pad_cone_rad is None and plan.to_json()["contact_model"] == {"model": "point"}
    P = kb.fingertip_positions(plan.q)
    N = kb.fingertip_normals(plan.q)
    assert np.max(np.linalg.norm(P - plan.grasp.points, axis=1)) <= 0.005 + 1e-9
    ang = np.arccos(np.clip(np.sum(N * plan.grasp.normals, axis=1), -1, 1))
    assert np.max(ang) <= np.deg2rad(5.0) + 1e-9


@pytest.mark.slow
def test_the_same_seed_gives_the_same_plan(kb, can_plan) -> None:  # type: ignore[no-untyped-def]
    """Whatever ran before in the process: another plan in between once changed the can's plan
    (ProxSuite's stopping depended on the heap's alignment; armhand.ik.hierarchy)."""
    can, plan = can_plan
    plan_ours(kb, builtin_object("box").placed(X, Y + 0.1, 0.0), seed=1, time_budget_s=10.0,
              approach=False)  # fmt: skip
    again = plan_ours(kb, can, seed=0, time_budget_s=30.0, approach=False)
    assert again.success == plan.success
    np.testing.assert_array_equal(again.grasp.points, plan.grasp.points)
    np.testing.assert_array_equal(again.grasp.normals, plan.grasp.normals)
    np.testing.assert_array_equal(again.q, plan.q)


def test_an_unreachable_placement_fails_with_a_reason(kb) -> None:  # type: ignore[no-untyped-def]
    far = builtin_object("can").placed(2.5, 0.0, 0.0)
    s = PlannerSettings(thumbs=3, restarts=1)
    plan = plan_ours(kb, far, time_budget_s=10.0, approach=False, settings=s)
    assert not plan.success and plan.reason
    assert plan.status in ("infeasible", "max_time")
    assert plan.rejections.get("thumb_unreachable", 0) >= 1


def test_bad_input_names_the_field(kb) -> None:  # type: ignore[no-untyped-def]
    can = builtin_object("can").placed(X, Y, 0.0)
    with pytest.raises(InputError, match="method"):
        plan_grasp(kb, can, method="fastest")
    with pytest.raises(InputError, match="time_budget_s"):
        plan_grasp(kb, can, time_budget_s=-1.0)
    with pytest.raises(InputError, match="q0"):
        plan_grasp(kb, can, q0=np.full(14, np.nan))
    with pytest.raises(InputError, match="settings.relaxed_pad_cone"):
        plan_grasp(kb, can, settings=PlannerSettings(relaxed_pad_cone=2.0))
    with pytest.raises(InputError, match="settings.relaxed_fingertip_size"):
        plan_grasp(kb, can, settings=PlannerSettings(relaxed_fingertip_size=0.0))
    with pytest.raises(InputError, match="settings.table_screen"):
        plan_grasp(kb, can, settings=PlannerSettings(table_screen="floor"))


def test_the_passes_of_the_search() -> None:
    """Coarse to fine, then the relaxed pass with its wider cone, its grid and the pad screen
    (a cone already wider kept there); none for point contacts."""
    s = PlannerSettings()
    p = s.passes()
    assert [x.fingertip_size for x in p] == [0.020, 0.010, 0.005]
    assert [x.pad_cone for x in p] == [s.pad_cone, s.pad_cone, s.relaxed_pad_cone]
    assert [x.table_screen for x in p] == ["height", "height", "pad"]
    assert len(PlannerSettings(pad_cone=None).passes()) == 2
    wide = PlannerSettings(pad_cone=np.deg2rad(50.0)).passes()
    assert [x.pad_cone for x in wide] == [np.deg2rad(50.0)] * 3 and wide[2].table_screen == "pad"
    assert len(PlannerSettings(fine_fingertip_size=None, relaxed_pad_cone=None).passes()) == 1


def test_a_robot_with_its_own_pad_cone_plans_with_it_in_every_pass(kb) -> None:  # type: ignore[no-untyped-def]
    import robots
    from armhand.ik.contact import PAD_CONE

    pa = robots.load("panda_allegro")
    own = PlannerSettings.for_robot(pa).passes()
    assert [x.pad_cone for x in own] == [pa.pad_cone] * 3
    assert PlannerSettings.for_robot(kb) == PlannerSettings() and kb.pad_cone is None
    assert PlannerSettings().pad_cone == PAD_CONE
    assert PlannerSettings.for_robot(pa, seats=0).seats == 0


def test_a_plan_with_its_approach_serialises_and_ends_in_the_grasp(kb) -> None:  # type: ignore[no-untyped-def]
    import json

    can = builtin_object("can").placed(X, Y, 0.0)
    plan = plan_ours(kb, can, seed=0, time_budget_s=30.0, approach=True)
    assert plan.success and plan.approach is not None and plan.approach.success
    path = np.asarray(plan.approach.path)
    np.testing.assert_allclose(path[0], kb.q_home, atol=1e-9)
    np.testing.assert_allclose(path[-1], plan.q, atol=1e-9)
    assert np.max(np.abs(np.diff(path, axis=0))) <= plan.approach.resolution_rad + 1e-9
    record = json.loads(json.dumps(plan.to_json()))
    assert record["approach"]["success"] and len(record["approach"]["path"]) == len(path)


@pytest.mark.slow
@pytest.mark.shared
@pytest.mark.parametrize("name, x, y", [("mustard_bottle", 0.6, 0.0), ("power_drill", 0.55, -0.15)])
def test_a_real_ycb_scan_is_grasped(kb, shared_data, name, x, y) -> None:  # type: ignore[no-untyped-def]
    """A real scan (as scanned, upright: the YCB mustard bottle ahead; the power drill, whose
    handle lies in its hull's concavity, to the right; at (0.55, 0.15) it has no grasp since the
    true-surface verdict, docs/benchmarks.md) at a benchmark placement: a grasp whose
    pads touch the scan's own triangles (coal distance of each pad sphere to the mesh, not the
    hull the planner's check uses: at most 1 mm deep, within 5 mm of the surface), force closure
    by the exact Q recomputed here, and nothing below the table."""
    import coal

    from armhand.core.objects.catalogue import resolve_object

    obj = resolve_object(f"ycb:{name}", shared_dir=shared_data.parent).placed(x, y)
    plan = plan_ours(kb, obj, seed=0, time_budget_s=30.0, approach=False)
    assert plan.success and plan.collision_free, plan.reason
    r = np.array([f.pad_radius for f in kb.fingers])
    centres = kb.fingertip_positions(plan.q) - r[:, None] * kb.fingertip_normals(plan.q)
    mesh = coal.BVHModelOBBRSS()
    mesh.beginModel(len(obj.faces), len(obj.points))
    mesh.addVertices(np.asarray(obj.points, dtype=float))
    mesh.addTriangles(np.asarray(obj.faces, dtype=np.int64))
    mesh.endModel()
    for c, rr in zip(centres, r):
        req, res = coal.DistanceRequest(), coal.DistanceResult()
        d = coal.distance(coal.Sphere(rr), coal.Transform3s(np.eye(3), c), mesh,
                          coal.Transform3s(), req, res)  # fmt: skip
        assert -0.001 - 1e-6 <= d <= 0.005, d
    g = plan.grasp
    q = exact_quality(Grasp.create(g.points, g.normals, mu=0.5, center=np.mean(obj.points, 0)))
    assert q.lower > 0.0
    assert plan.min_distances["table"] >= 0.0


def _box_surface_distance(box, p: np.ndarray) -> float:  # type: ignore[no-untyped-def]
    """Signed distance of p to an axis-aligned box's surface (closed form)."""
    local = (np.linalg.inv(box.object_in_base) @ np.append(p, 1.0))[:3]
    q = np.abs(local) - box.half
    outside = float(np.linalg.norm(np.maximum(q, 0.0)))
    return outside + min(float(q.max()), 0.0)


def _check_box_grasp(kb, box, plan) -> None:  # type: ignore[no-untyped-def]
    """A box's planned grasp checked independently of the planner: the contacts on the box's
    closed-form surface, the pads (forward kinematics) within 5 mm of them and at most 1 mm
    deep, above the table, the exact Q, and coal distances from every robot geometry to the
    box and the table."""
    import coal

    g = plan.grasp
    for p in g.points:
        assert abs(_box_surface_distance(box, p)) < 1e-9
    r = np.array([f.pad_radius for f in kb.fingers])
    P, N = kb.fingertip_positions(plan.q), kb.fingertip_normals(plan.q)
    centres = P - r[:, None] * N
    assert np.max(np.linalg.norm(centres + r[:, None] * g.normals - g.points, axis=1)) <= 0.005
    for c, rr in zip(centres, r):
        assert -0.001 - 1e-9 <= _box_surface_distance(box, c) - rr <= 0.005
        assert c[2] - rr >= 0.0  # the pad above the table
    centre = box.object_in_base[:3, 3]
    assert exact_quality(Grasp.create(g.points, g.normals, mu=0.5, center=centre)).lower >= 2.5e-4
    model, gm = kb.model, kb.collision_model
    data, gd = model.createData(), pin.GeometryData(gm)
    pin.framesForwardKinematics(model, data, plan.q)
    pin.updateGeometryPlacements(model, data, gm, gd)
    T = box.object_in_base
    box_geo, box_tf = coal.Box(*(2 * box.half)), coal.Transform3s(T[:3, :3], T[:3, 3])
    tips = {int(o.parentJoint) for o in gm.geometryObjects if o.name in kb.fingertip_geometries}
    table = coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)
    for k, o in enumerate(gm.geometryObjects):
        tf = coal.Transform3s(gd.oMg[k].rotation, gd.oMg[k].translation)
        d = coal.distance(o.geometry, tf, box_geo, box_tf, coal.DistanceRequest(),
                          coal.DistanceResult())  # fmt: skip
        assert d >= (-0.001 - 1e-6 if int(o.parentJoint) in tips else 0.0), o.name
        if o.parentJoint != 0:
            d_t = coal.distance(o.geometry, tf, table, coal.Transform3s(), coal.DistanceRequest(),
                                coal.DistanceResult())  # fmt: skip
            assert d_t >= -1e-9, o.name


@pytest.mark.slow
def test_coarse_to_fine_grasps_a_flat_box(kb) -> None:  # type: ignore[no-untyped-def]
    """A box 30 mm high: the 20 mm grid of Table 5.1 leaves no force-closure grasp among the
    candidates a pad can touch; the second, 10 mm grid finds one, checked here by the box's
    closed-form surface, forward kinematics, the exact Q and coal."""
    from armhand.core.objects.shapes import Box

    box = Box(0.015, 0.05, 0.015).placed(X, Y, 0.0)
    coarse = plan_ours(kb, box, time_budget_s=30.0, approach=False,
                       settings=PlannerSettings(fine_fingertip_size=None,
                                                relaxed_pad_cone=None))  # fmt: skip
    assert not coarse.success and coarse.reason and coarse.candidates["grids"] == 1
    plan = plan_ours(kb, box, time_budget_s=30.0, approach=False)
    assert plan.success, plan.reason
    assert (
        plan.candidates["grids"] == 2
        and plan.candidates["contacts"] > coarse.candidates["contacts"]
    )
    _check_box_grasp(kb, box, plan)


def test_the_relaxed_pass_grasps_a_box_lying_low(kb) -> None:  # type: ignore[no-untyped-def]
    """A box 18 mm high and 20 mm wide: its sides below 1.5 pad radii but for their top 3 mm, and
    narrower than the 30 deg pad cone's narrowest thumb-finger grip (``armhand aperture``:
    36.9 mm); neither grid finds a grasp, the relaxed pass (5 mm grid, 45 deg cone, the
    pad-clearance table screen) does, checked as the flat box's is."""
    from armhand.core.objects.shapes import Box

    box = Box(0.010, 0.04, 0.009).placed(X, Y, 0.0)
    strict = plan_ours(kb, box, time_budget_s=30.0, approach=False,
                       settings=PlannerSettings(relaxed_pad_cone=None))  # fmt: skip
    assert not strict.success and strict.candidates["grids"] == 2
    plan = plan_ours(kb, box, time_budget_s=30.0, approach=False)
    assert plan.success, plan.reason
    assert plan.candidates["grids"] == 3
    assert plan.pad_cone_rad == pytest.approx(np.deg2rad(45.0))
    N = kb.fingertip_normals(plan.q)
    angles = np.degrees(np.arccos(np.clip(np.sum(N * plan.grasp.normals, axis=1), -1.0, 1.0)))
    assert angles.max() <= 45.0 + 5.0 + 1e-6  # the cone and the normal tolerance
    _check_box_grasp(kb, box, plan)


@pytest.mark.slow
def test_contacts_deep_in_a_concavity_are_screened_out(kb) -> None:  # type: ignore[no-untyped-def]
    """An L-shaped prism seen by the IK as its convex hull (``object_model="hull"``): a pad
    cannot come nearer than the hull to a point in the notch; the candidates deeper inside the
    hull than the pad's 1 mm plus ``tol_position`` (by the hull written out by hand, not the
    planner's) are rejected as "concave" before any solve, and the plan's grasp lies within that
    reach. Seen as its convex parts (the default), the notch's faces are reachable: none of those
    candidates is screened out as concave."""
    from test_core_objects import _l_hull_depth, _l_prism

    from armhand.ik.limits import CONTACT_D_MIN
    from planning.candidates import contact_point_analysis
    from planning.screens import pad_radius as _pad_radius
    from planning.screens import screen_contacts as _screen

    obj = _l_prism().placed(X, Y, 0.3)
    to_model = np.linalg.inv(obj.object_in_base)
    reach = PlannerSettings().tol_position - CONTACT_D_MIN

    def depth(p: np.ndarray) -> np.ndarray:
        return _l_hull_depth(p @ to_model[:3, :3].T + to_model[:3, 3])

    hull = PlannerSettings(object_model="hull")
    plan = plan_ours(kb, obj, seed=0, time_budget_s=30.0, approach=False, settings=hull)
    assert plan.success, plan.reason
    assert plan.candidates["grids"] == 1
    assert depth(plan.grasp.points).max() <= reach
    contacts = contact_point_analysis(obj, fingertip_size=PlannerSettings().fingertip_size, seed=0)
    deep = _screen(contacts, _pad_radius(kb), 0.0) & (depth(contacts.points) > reach)
    assert deep.sum() > 0 and plan.rejections["concave"] == deep.sum()
    assert (obj.model_depths(contacts.points[deep]) <= reach).all()  # the parts reach them
