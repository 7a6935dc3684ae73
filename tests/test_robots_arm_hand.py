"""Both arm-hand systems: loading, limits, home, Jacobians against finite differences, and the
Panda-Allegro composition (appendModel) against its merged URDF loaded independently."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robots
from armhand.core.differences import central_jacobian as _fd
from armhand.core.errors import InputError

NAMES = robots.available()


@pytest.fixture(scope="module", params=NAMES)
def robot(request):
    return robots.load(request.param)


def test_registry_lists_both_systems():
    assert {"kuka_barrett", "panda_allegro"} <= set(NAMES)
    with pytest.raises(InputError, match="robot: unknown robot 'nope'"):
        robots.load("nope")


def test_home_within_limits_and_collision_free(robot):
    assert robot.within_limits(robot.q_home)
    assert robot.self_collisions(robot.q_home) == []
    assert robot.min_self_distance(robot.q_home) > 0


def test_fingers_thumb_first_with_unit_normals(robot):
    assert robot.fingers[0].name == "thumb"
    n = robot.fingertip_normals(robot.q_home)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-12)
    for f in robot.fingers:
        assert set(f.joints) <= set(robot.joint_names)


def test_thumb_opposes_the_other_fingers_when_closing(robot):
    """At home the thumb's push direction points towards the other fingertips (a pinch)."""
    fk = robot.forward_kinematics(robot.q_home)
    for i in range(1, len(robot.fingers)):
        to_finger = fk.positions[i] - fk.positions[0]
        assert np.dot(fk.normals[0], to_finger) > 0
        assert np.dot(fk.normals[i], -to_finger) > 0


def _q_in_limits(robot, u):
    return robot.lower + np.asarray(u) * (robot.upper - robot.lower)


unit_q = st.lists(st.floats(0.02, 0.98), min_size=23, max_size=23)


@settings(max_examples=15)
@given(u=unit_q)
def test_fingertip_and_normal_jacobians_match_finite_differences(robot, u):
    q = _q_in_limits(robot, u[: robot.nq])
    Jp = robot.fingertip_jacobians(q)
    Jn = robot.normal_jacobians(q)
    np.testing.assert_allclose(Jp, _fd(robot.fingertip_positions, q), atol=1e-8)
    np.testing.assert_allclose(Jn, _fd(robot.fingertip_normals, q), atol=1e-8)


@settings(max_examples=10)
@given(u=unit_q)
def test_palm_jacobian_matches_finite_differences(robot, u):
    from armhand.core.frames import so3_log

    q = _q_in_limits(robot, u[: robot.nq])
    J = robot.palm_jacobian(q)
    T0 = robot.palm_pose(q)
    np.testing.assert_allclose(J[:3], _fd(lambda x: robot.palm_pose(x)[:3, 3], q), atol=1e-8)

    def rotvec(x):  # world-frame angular displacement log(R(x) R0^T)
        return so3_log(robot.palm_pose(x)[:3, :3] @ T0[:3, :3].T)

    np.testing.assert_allclose(J[3:], _fd(rotvec, q), atol=1e-7)


def test_mimic_spread_column_moves_both_fingers():
    kb = robots.load("kuka_barrett")
    J = kb.fingertip_jacobians(kb.q_home)
    k = kb.joint_names.index("ab")
    assert np.linalg.norm(J[1][:, k]) > 1e-3 and np.linalg.norm(J[2][:, k]) > 1e-3
    assert np.linalg.norm(J[0][:, k]) == 0.0


def test_bad_configurations_are_rejected_with_the_field_named(robot):
    with pytest.raises(
        InputError, match=rf"q: expected shape \({robot.nq},\), the {robot.nq} joint"
    ):
        robot.forward_kinematics(np.zeros(3))
    bad = robot.q_home.copy()
    bad[2] = np.nan
    with pytest.raises(InputError, match="q: contains NaN"):
        robot.fingertip_jacobians(bad)
    with pytest.raises(InputError, match="q: expected numbers"):
        robot.forward_kinematics(["a"] * robot.nq)


def _accessors(robot):
    names = {"forward_kinematics": robot.forward_kinematics,
             "fingertip_positions": robot.fingertip_positions,
             "fingertip_normals": robot.fingertip_normals,
             "fingertip_jacobians": robot.fingertip_jacobians,
             "normal_jacobians": robot.normal_jacobians, "palm_pose": robot.palm_pose,
             "palm_jacobian": robot.palm_jacobian, "within_limits": robot.within_limits,
             "limit_violations": robot.limit_violations, "to_virtual": robot.to_virtual,
             "self_collisions": robot.self_collisions,
             "min_self_distance": robot.min_self_distance,
             "geometry_placements": robot.geometry_placements,
             "frame_pose": lambda q: robot.frame_pose(q, robot.palm_frame),
             "frame_jacobian": lambda q: robot.frame_jacobian(q, robot.palm_frame)}  # fmt: skip
    return names


def test_a_matrix_of_the_right_size_is_refused_naming_both_shapes(robot):
    """Issue 9 item 7: (2, 7) zeros for a 14-DoF robot said "expected 14 ... got 14"."""
    n = robot.nq
    rows = 2 if n % 2 == 0 else 1
    wrong = np.zeros((rows, n // rows))  # as many values as joints, in the wrong shape
    for name, f in _accessors(robot).items():
        with pytest.raises(InputError) as err:
            f(wrong)
        msg = str(err.value)
        assert msg.startswith("q: ") and f"expected shape ({n},)" in msg, name
        assert f"got shape {wrong.shape}" in msg, (name, msg)
    m = robot.virtual_model.nq
    virtual = {
        "from_virtual": robot.from_virtual,
        "virtual_frame_pose": lambda x: robot.virtual_frame_pose(x, "thumb_contact"),
        "virtual_frame_jacobian": lambda x: robot.virtual_frame_jacobian(x, "thumb_contact"),
    }
    for name, f in virtual.items():
        with pytest.raises(InputError, match=rf"q_virtual: expected shape \({m},\)") as err:
            f(np.zeros((1, m)))
        assert "got shape (1, " in str(err.value), name


def test_limit_violations_name_each_joint_its_value_and_limits(robot):
    q = robot.q_home.copy()
    k = robot.nq - 1
    q[0] = robot.upper[0] + 0.5
    q[k] = robot.lower[k] - 0.25
    v = robot.limit_violations(q)
    assert [x.joint for x in v] == [robot.joint_names[0], robot.joint_names[k]]
    assert v[0].value == q[0] and (v[0].lower, v[0].upper) == (robot.lower[0], robot.upper[0])
    assert str(v[1]).startswith(f"{robot.joint_names[k]} = {q[k]:.4g} is outside [")
    assert not robot.within_limits(q) and robot.limit_violations(robot.q_home) == []


def _sphere_pads(robot, q):
    """Every collision sphere at ``q``: name, parent joint, world centre, radius (coal model)."""
    import coal

    out = []
    for obj, M in zip(robot.collision_model.geometryObjects, robot.geometry_placements(q)):
        if isinstance(obj.geometry, coal.Sphere):
            out.append((obj.name, obj.parentJoint, M[:3, 3], obj.geometry.radius))
    return out


def _point_triangle_distances(p, tris):
    """Distances from ``p`` to each triangle ``tris`` (T, 3, 3) (brute force) and the nearest's
    index: the plane distance where the projection falls inside, else the nearest edge."""
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    nrm = np.cross(b - a, c - a)
    area2 = np.linalg.norm(nrm, axis=1)
    ok = area2 > 1e-15
    a, b, c, nrm, area2 = a[ok], b[ok], c[ok], nrm[ok], area2[ok]
    u = nrm / area2[:, None]
    h = np.einsum("ij,ij->i", p - a, u)
    x = p - h[:, None] * u  # projection onto each plane
    inside = np.ones(len(a), dtype=bool)
    for s0, s1 in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ij,ij->i", np.cross(s1 - s0, x - s0), u) >= 0

    def seg(s0, s1):
        d = s1 - s0
        t = np.clip(np.einsum("ij,ij->i", p - s0, d) / np.einsum("ij,ij->i", d, d), 0, 1)
        return np.linalg.norm(p - (s0 + t[:, None] * d), axis=1)

    edge = np.minimum(np.minimum(seg(a, b), seg(b, c)), seg(c, a))
    dist = np.full(len(ok), np.inf)
    dist[ok] = np.where(inside, np.abs(h), edge)
    return dist, int(np.argmin(dist))


def _visual_distance_and_normal(robot, q, finger_index, p):
    """Distance from ``p`` to the visual surface (meshes via trimesh, spheres) of the fingertip
    link, and that surface's outward normal at its closest point."""
    import coal
    import pinocchio as pin
    import trimesh

    tip = robot.model.frames[robot.model.getFrameId(robot.fingers[finger_index].tip_frame)]
    data, vdata = robot.model.createData(), pin.GeometryData(robot.visual_model)
    pin.forwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, robot.visual_model, vdata)
    best = (np.inf, np.zeros(3))
    for k, obj in enumerate(robot.visual_model.geometryObjects):
        if obj.parentJoint != tip.parentJoint:
            continue
        M = vdata.oMg[k].homogeneous
        local = M[:3, :3].T @ (p - M[:3, 3])
        if obj.meshPath.lower().endswith(".stl"):
            mesh = trimesh.load(obj.meshPath)
            mesh.apply_scale(np.asarray(obj.meshScale))
            dist, tri = _point_triangle_distances(local, mesh.vertices[mesh.faces])
            cand = (float(dist[tri]), M[:3, :3] @ mesh.face_normals[tri])
        elif isinstance(obj.geometry, coal.Sphere):
            r = obj.geometry.radius
            cand = (abs(np.linalg.norm(local) - r), M[:3, :3] @ (local / np.linalg.norm(local)))
        else:
            continue
        best = min(best, cand, key=lambda c: c[0])
    return best


@pytest.mark.parametrize("seed", [None, 0, 1, 2])
def test_contact_points_lie_on_the_fingertip_pads(robot, seed):
    """Issue 9 item 1: each contact point lies on its fingertip's pad and its normal is the pad's
    outward surface normal there (the object's inward normal), checked against the collision
    model's spheres and the visual geometry (the Allegro's tip meshes), not the finger specs."""
    q = robot.q_home if seed is None else robot.random_configuration(np.random.default_rng(seed))
    fk = robot.forward_kinematics(q)
    pads = _sphere_pads(robot, q)
    for i, (p, n) in enumerate(zip(fk.positions, fk.normals)):
        # the collision sphere whose surface is nearest the contact point
        name, joint, c, r = min(pads, key=lambda s: abs(np.linalg.norm(p - s[2]) - s[3]))
        assert abs(np.linalg.norm(p - c) - r) < 1e-9, (robot.fingers[i].name, np.linalg.norm(p - c))
        tip = robot.model.frames[robot.model.getFrameId(robot.fingers[i].tip_frame)]
        assert joint == tip.parentJoint  # a sphere of the fingertip's own link
        assert name == robot.fingertip_geometries[i]  # the pad the object checks exclude
        np.testing.assert_allclose(n, (p - c) / r, atol=1e-9)  # along the radius, outward
        d, normal = _visual_distance_and_normal(robot, q, i, p)
        # on the drawn fingertip too (the Allegro's is a triangulated sphere: its tilted
        # contact lies between vertices, 15 um inside the true sphere's chord error)
        assert d < 5e-5, (robot.fingers[i].name, d)
        assert np.dot(normal, n) > 0.99


def test_panda_allegro_composition_matches_its_merged_urdf():
    """appendModel's model and the merged URDF (loaded by Pinocchio's parser) agree on FK."""
    import pinocchio as pin

    from robots.panda_allegro import urdf

    pa = robots.load("panda_allegro")
    m = pin.buildModelFromXML(urdf())
    d = m.createData()
    vd = pa.virtual_model.createData()
    rng = np.random.default_rng(3)
    for _ in range(10):
        qv = pa.to_virtual(pa.random_configuration(rng), rng.uniform(-1, 1))
        # map by joint name: the two models may order joints differently
        vm = pa.virtual_model
        q_urdf = np.zeros(m.nq)
        for j in range(1, vm.njoints):
            name = vm.names[j]
            q_urdf[m.joints[m.getJointId(name)].idx_q] = qv[vm.joints[j].idx_q]
        pin.framesForwardKinematics(m, d, q_urdf)
        pin.framesForwardKinematics(vm, vd, qv)
        for frame in ("palm_link", "thumb_tip", "index_tip", "ring_tip", "thumb_contact"):
            A = vd.oMf[vm.getFrameId(frame)].homogeneous
            B = d.oMf[m.getFrameId(frame)].homogeneous
            np.testing.assert_allclose(A, B, atol=1e-12)


def test_panda_allegro_has_no_panda_gripper_and_a_virtual_thumb_joint():
    pa = robots.load("panda_allegro")
    assert pa.nq == 23 and pa.virtual_model.nq == 24
    names = {o.name for o in pa.collision_model.geometryObjects}
    assert not any(n.startswith(("panda_hand", "panda_leftfinger", "panda_rightfinger"))
                   for n in names)  # fmt: skip
    assert set(pa.fingertip_geometries) <= names


def test_panda_allegro_joints_are_named_after_the_fingers():
    """Issue 10 item 11: finger + role names; each maps to the Allegro URDF joint of the same
    limits, and a finger's tip moves with exactly the arm's joints and its own four."""
    import xml.etree.ElementTree as ET

    from robots.composed import erd_urdf_path
    from robots.panda_allegro import JOINT_NAMES

    pa = robots.load("panda_allegro")
    hand = ET.parse(erd_urdf_path("allegro_right_hand")).getroot()
    limits = {
        j.get("name"): j.find("limit") for j in hand.iter("joint") if j.get("type") != "fixed"
    }
    assert set(JOINT_NAMES) == set(limits)
    hand_names = pa.joint_names[7:]
    assert not any(n.startswith("joint_") for n in pa.joint_names)
    assert {n.split("_")[0] for n in hand_names} == {"thumb", "index", "middle", "ring"}
    for old, new in JOINT_NAMES.items():
        k = pa.joint_names.index(new)
        assert pa.lower[k] == float(limits[old].get("lower"))
        assert pa.upper[k] == float(limits[old].get("upper"))
    J = pa.fingertip_jacobians(pa.q_home)
    for f, Jf in zip(pa.fingers, J):
        moving = {pa.joint_names[k] for k in np.flatnonzero(np.linalg.norm(Jf, axis=0) > 1e-12)}
        assert moving - set(pa.arm_joints) == set(f.joints)
        assert all(j.startswith(f.name + "_") for j in f.joints)


def test_object_distances_match_sphere_geometry(robot):
    """A sphere object: the pad distance is |p_tip - c| - r_pad - r; excluded pads are skipped."""
    import coal

    fk = robot.forward_kinematics(robot.q_home)
    c = fk.positions[0] + 0.05 * fk.normals[0]  # 5 cm in front of the thumb pad
    ball = coal.Sphere(0.02)
    T = np.eye(4)
    T[:3, 3] = c
    all_d = {d.geometry: d for d in robot.object_distances(robot.q_home, ball, T, False)}
    pad = robot.fingertip_geometries[0]
    gobj = next(o for o in robot.collision_model.geometryObjects if o.name == pad)
    centre = robot.geometry_placements(robot.q_home)[
        [o.name for o in robot.collision_model.geometryObjects].index(pad)
    ][:3, 3]
    expected = np.linalg.norm(centre - c) - gobj.geometry.radius - 0.02
    assert all_d[pad].distance == pytest.approx(expected, abs=1e-9)
    np.testing.assert_allclose(np.linalg.norm(all_d[pad].point_object - c), 0.02, atol=1e-9)
    kept = {d.geometry for d in robot.object_distances(robot.q_home, ball, T)}
    assert pad not in kept and len(kept) == len(all_d) - len(robot.fingertip_geometries)


def test_object_mesh_to_coal_distance(tmp_path):
    import trimesh

    from armhand.core.objects import load_object

    kb = robots.load("kuka_barrett")
    trimesh.creation.box(extents=[0.1, 0.1, 0.1]).export(tmp_path / "b.stl")
    obj = load_object(tmp_path / "b.stl")
    fk = kb.forward_kinematics(kb.q_home)
    moved = obj.translated(fk.palm[:3, 3] + [0, 0, -0.5])  # well below the palm
    ds = kb.object_distances(kb.q_home, moved.to_coal())
    assert min(d.distance for d in ds) > 0.1
    pts = load_object(tmp_path / "b.stl")  # point-cloud path: convex hull of the vertices
    pts.faces = None
    hull = pts.translated(fk.palm[:3, 3] + [0, 0, -0.5]).to_coal()
    d2 = kb.object_distances(kb.q_home, hull)
    np.testing.assert_allclose([d.distance for d in d2], [d.distance for d in ds], atol=1e-6)


def test_virtual_contact_jacobian_matches_finite_differences(robot):
    from armhand.core.frames import so3_log

    rng = np.random.default_rng(5)
    x = robot.to_virtual(robot.random_configuration(rng), 0.4)
    f = robot.contact_frame
    J = robot.virtual_frame_jacobian(x, f)
    T0 = robot.virtual_frame_pose(x, f)
    np.testing.assert_allclose(J[:3], _fd(lambda y: robot.virtual_frame_pose(y, f)[:3, 3], x),
                               atol=1e-8)  # fmt: skip
    rot = _fd(lambda y: so3_log(robot.virtual_frame_pose(y, f)[:3, :3] @ T0[:3, :3].T), x)
    np.testing.assert_allclose(J[3:], rot, atol=1e-7)
    k = robot.virtual_model.joints[robot.virtual_joint_id].idx_v
    n = robot.fingertip_normals(robot.from_virtual(x)[0])[0]
    np.testing.assert_allclose(J[3:, k], n, atol=1e-12)  # virtual joint turns about the normal
    np.testing.assert_allclose(J[:3, k], 0.0, atol=1e-12)  # and does not move the contact


def _pair_names(geom_model):
    objs = geom_model.geometryObjects
    return {frozenset((objs[p.first].name, objs[p.second].name)) for p in geom_model.collisionPairs}


def test_the_virtual_model_checks_the_physical_models_collision_pairs(robot):
    """Pairs are configured at construction; the virtual model gets the same ones by name, and
    both models then report the same self-collision distances at the same physical pose."""
    import pinocchio as pin

    phys, virt = _pair_names(robot.collision_model), _pair_names(robot.virtual_collision_model)
    assert phys and phys == virt
    disabled = {frozenset(p[:2]) for p in robot.disabled_collision_pairs}
    assert not (disabled & phys)
    q = robot.q_home
    dists = []
    for model, gm, qq in (
        (robot.model, robot.collision_model, q),
        (robot.virtual_model, robot.virtual_collision_model, robot.to_virtual(q, 0.7)),
    ):
        data, gdata = model.createData(), pin.GeometryData(gm)
        pin.computeDistances(model, data, gm, gdata, qq)
        objs = gm.geometryObjects
        dists.append(
            {
                frozenset((objs[p.first].name, objs[p.second].name)): r.min_distance
                for p, r in zip(gm.collisionPairs, gdata.distanceResults)
            }
        )
    assert dists[0].keys() == dists[1].keys()
    for k, d in dists[0].items():
        assert dists[1][k] == pytest.approx(d, abs=1e-9), sorted(k)
