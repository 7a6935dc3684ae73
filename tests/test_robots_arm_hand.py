"""Both arm-hand systems: loading, limits, home, Jacobians against finite differences, and the
Panda-Allegro composition (appendModel) against its merged URDF loaded independently."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robots
from armhand.errors import InputError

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


def _fd(f, q, h=1e-6):
    cols = []
    for k in range(len(q)):
        dq = np.zeros_like(q)
        dq[k] = h
        cols.append((f(q + dq) - f(q - dq)) / (2 * h))
    return np.stack(cols, axis=-1)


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
    from armhand.frames import so3_log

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
    with pytest.raises(InputError, match=r"q: expected \d+ joint values"):
        robot.forward_kinematics(np.zeros(3))
    bad = robot.q_home.copy()
    bad[2] = np.nan
    with pytest.raises(InputError, match="q: contains NaN"):
        robot.fingertip_jacobians(bad)


def test_panda_allegro_composition_matches_its_merged_urdf():
    """appendModel's model and the merged URDF (loaded by Pinocchio's parser) agree on FK."""
    import pinocchio as pin

    from robots.panda_allegro import urdf

    pa = robots.load("panda_allegro")
    m = pin.buildModelFromXML(urdf())
    d = m.createData()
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
        pin.framesForwardKinematics(vm, pa.virtual_data, qv)
        for frame in ("palm_link", "thumb_tip", "index_tip", "ring_tip", "thumb_contact"):
            A = pa.virtual_data.oMf[vm.getFrameId(frame)].homogeneous
            B = d.oMf[m.getFrameId(frame)].homogeneous
            np.testing.assert_allclose(A, B, atol=1e-12)


def test_panda_allegro_has_no_panda_gripper_and_a_virtual_thumb_joint():
    pa = robots.load("panda_allegro")
    assert pa.nq == 23 and pa.virtual_model.nq == 24
    names = {o.name for o in pa.collision_model.geometryObjects}
    assert not any(n.startswith(("panda_hand", "panda_leftfinger", "panda_rightfinger"))
                   for n in names)  # fmt: skip
    assert set(pa.fingertip_geometries) <= names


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

    from armhand.objects import load_object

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
    from armhand.frames import so3_log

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
