"""robots.Configuration: one kinematics pass, checked against ArmHand and finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robots
from armhand.core.differences import central_jacobian
from armhand.core.errors import InputError
from armhand.core.frames import so3_log
from robots.configuration import Configuration

NAMES = ["kuka_barrett", "panda_allegro"]
H = 1e-6


@pytest.fixture(scope="module", params=NAMES)
def robot(request):
    return robots.load(request.param)


@pytest.fixture(scope="module")
def kuka():
    return robots.load("kuka_barrett")


def _q(robot, u):
    return robot.lower + np.asarray(u) * (robot.upper - robot.lower)


def _fd(f, q, h=H):
    """Central differences of ``f`` (any array shape) in each coordinate of ``q``."""
    return central_jacobian(f, q, h)


def _rot_fd(R_of, q, h=H):
    """Angular-velocity Jacobian (world axes) of a rotation by central differences."""
    cols = []
    for k in range(len(q)):
        e = np.zeros(len(q))
        e[k] = h
        cols.append(so3_log(R_of(q + e) @ R_of(q - e).T) / (2 * h))
    return np.stack(cols, axis=-1)


unit = st.floats(0.02, 0.98)


@settings(max_examples=8)
@given(data=st.data())
def test_quantities_equal_the_arm_hand_accessors(robot, data):
    q = _q(robot, data.draw(st.lists(unit, min_size=robot.nq, max_size=robot.nq)))
    c = Configuration(robot, q)
    fk = robot.forward_kinematics(q)
    np.testing.assert_allclose(c.positions, fk.positions, atol=1e-12)
    np.testing.assert_allclose(c.normals, fk.normals, atol=1e-12)
    np.testing.assert_allclose(c.palm_pose, fk.palm, atol=1e-12)
    np.testing.assert_allclose(c.position_jacobians, robot.fingertip_jacobians(q), atol=1e-12)
    np.testing.assert_allclose(c.normal_jacobians, robot.normal_jacobians(q), atol=1e-12)
    np.testing.assert_allclose(c.palm_jacobian, robot.palm_jacobian(q), atol=1e-12)
    frame = robot.fingers[1].tip_frame
    np.testing.assert_allclose(c.frame_pose(frame), robot.frame_pose(q, frame), atol=1e-12)
    np.testing.assert_allclose(c.frame_jacobian(frame), robot.frame_jacobian(q, frame), atol=1e-12)
    placements = robot.geometry_placements(q)
    for M, oMg in zip(placements, c.geometry_data.oMg):
        np.testing.assert_allclose(oMg.homogeneous, M, atol=1e-12)


@settings(max_examples=5)
@given(data=st.data())
def test_jacobians_match_central_finite_differences(robot, data):
    q = _q(robot, data.draw(st.lists(unit, min_size=robot.nq, max_size=robot.nq)))
    c = Configuration(robot, q)
    other = Configuration(robot, q)

    def at(x):
        other.update(x)
        return other

    Jp = _fd(lambda x: at(x).positions, q)
    Jn = _fd(lambda x: at(x).normals, q)
    np.testing.assert_allclose(c.position_jacobians, Jp, atol=1e-6)
    np.testing.assert_allclose(c.normal_jacobians, Jn, atol=1e-6)
    Jpalm_v = _fd(lambda x: at(x).palm_pose[:3, 3], q)
    Jpalm_w = _rot_fd(lambda x: at(x).palm_pose[:3, :3], q)
    np.testing.assert_allclose(c.palm_jacobian, np.vstack([Jpalm_v, Jpalm_w]), atol=1e-6)
    for f in range(len(robot.fingers)):
        Jw = _rot_fd(lambda x, f=f: at(x).rotations[f], q)
        np.testing.assert_allclose(c.angular_jacobians[f], Jw, atol=1e-6)


def test_point_jacobian_of_a_body_fixed_point_matches_finite_differences(robot):
    rng = np.random.default_rng(3)
    q = robot.random_configuration(rng)
    c = Configuration(robot, q)
    other = Configuration(robot, q)
    for joint in (3, c.model.njoints - 1):
        local = rng.normal(scale=0.05, size=3)  # a point in the joint's frame
        world = c.data.oMi[joint].act(local)

        def point(x, joint=joint, local=local):
            other.update(x)
            return other.data.oMi[joint].act(local)

        np.testing.assert_allclose(c.point_jacobian(joint, world), _fd(point, q), atol=1e-6)
    assert not c.point_jacobian(0, np.ones(3)).any()


def test_kuka_barrett_column_maps_share_the_spread(kuka):
    c = Configuration(kuka, kuka.q_home)
    names = list(kuka.joint_names)
    assert c.finger_columns(0) == (names.index("f11"), names.index("f12"))
    assert c.finger_columns(1) == (names.index("ab"), names.index("f22"), names.index("f23"))
    assert c.finger_columns(2) == (names.index("ab"), names.index("f32"), names.index("f33"))
    assert c.arm_columns == tuple(range(7))
    assert c.virtual_column is None


def test_column_maps_are_exactly_the_columns_that_move_each_tip(robot):
    """Independent of the maps: a column moves tip i iff it is an arm or finger-i column."""
    rng = np.random.default_rng(5)
    q = np.clip(robot.random_configuration(rng), robot.lower + 0.1, robot.upper - 0.1)
    c = Configuration(robot, q)
    other = Configuration(robot, q)

    def tips(x):
        other.update(x)
        return np.hstack([other.positions, other.normals])

    J = _fd(tips, q)  # (F, 6, nv)
    for f in range(len(robot.fingers)):
        moving = {k for k in range(c.nv) if np.abs(J[f, :, k]).max() > 1e-7}
        assert moving == set(c.arm_columns) | set(c.finger_columns(f))


def test_virtual_configuration_and_its_virtual_column(robot):
    rng = np.random.default_rng(7)
    q = robot.random_configuration(rng)
    qv = robot.to_virtual(q, 0.4)
    c = Configuration(robot, qv, virtual=True)
    vm = robot.virtual_model
    k = vm.joints[int(vm.getJointId(robot.virtual_joint))].idx_v
    assert c.virtual_column == k
    np.testing.assert_allclose(c.physical_q, q)
    assert c.virtual_angle == pytest.approx(0.4)
    phys = Configuration(robot, q)
    np.testing.assert_allclose(c.positions, phys.positions, atol=1e-12)
    np.testing.assert_allclose(c.normals, phys.normals, atol=1e-12)
    # The virtual column of the contact frame: no linear motion, rotation about the thumb normal.
    Jc = c.frame_jacobian(robot.contact_frame)
    np.testing.assert_allclose(Jc[:3, k], 0.0, atol=1e-12)
    np.testing.assert_allclose(Jc[3:, k], c.normals[0], atol=1e-12)
    np.testing.assert_allclose(
        Jc, robot.virtual_frame_jacobian(qv, robot.contact_frame), atol=1e-12
    )
    # Tip frames before the virtual joint do not depend on it.
    assert not c.position_jacobians[:, :, k].any()
    assert k not in c.arm_columns and all(k not in c.finger_columns(f) for f in range(3))


def test_integrate_adds_the_step_on_revolute_joints(kuka):
    c = Configuration(kuka, kuka.q_home)
    dq = np.linspace(-0.1, 0.1, kuka.nq)
    np.testing.assert_allclose(c.integrate(dq), kuka.q_home + dq)
    np.testing.assert_allclose(c.q, kuka.q_home)  # integrate() leaves the configuration alone
    c.integrate_inplace(dq)
    np.testing.assert_allclose(c.q, kuka.q_home + dq)
    np.testing.assert_allclose(c.positions, kuka.fingertip_positions(kuka.q_home + dq))


def test_bad_input_names_the_field(kuka):
    with pytest.raises(InputError, match="^q:"):
        Configuration(kuka, np.zeros(3))
    with pytest.raises(InputError, match="^q:"):
        Configuration(kuka, np.full(kuka.nq, np.nan))
    with pytest.raises(InputError, match="^q_virtual:"):
        Configuration(kuka, kuka.q_home, virtual=True)
    c = Configuration(kuka, kuka.q_home)
    with pytest.raises(InputError, match="^dq:"):
        c.integrate(np.zeros(2))
    with pytest.raises(InputError, match="^frame:"):
        c.frame_pose("nope")


def test_arrays_are_read_only_snapshots_of_their_pass():
    """Accessors hand out the pass's arrays without copying: read-only, and an update builds
    new ones, so an array taken before the update keeps the old values."""
    robot = robots.load("kuka_barrett")
    c = Configuration(robot, robot.q_home)
    P, J, q = c.positions, c.position_jacobians, c.q
    for a in (P, J, q, c.normals, c.normal_jacobians, c.palm_pose, c.palm_jacobian):
        assert not a.flags.writeable
    with pytest.raises(ValueError):
        P[0, 0] = 1.0
    before = P.copy()
    c.update(robot.q_home + 0.1)
    np.testing.assert_array_equal(P, before)
    assert not np.array_equal(c.positions, before)
    np.testing.assert_allclose(c.positions, robot.forward_kinematics(robot.q_home + 0.1).positions)


def test_a_reused_configuration_equals_a_fresh_pass(robot):
    """Jacobians are computed on first access to a pass (lazily): a configuration moved through
    passes whose Jacobians were never asked for, or were, gives at its last q exactly the
    values of a fresh configuration there, and ArmHand's per-frame accessors."""
    rng = np.random.default_rng(11)
    qs = [robot.random_configuration(rng) for _ in range(4)]
    c = Configuration(robot, qs[0])
    assert c.position_jacobians.shape[0] == len(robot.fingers)  # this pass: Jacobians
    c.update(qs[1])  # this one's never
    c.update(qs[2])
    assert c.palm_pose.shape == (4, 4)
    c.update(qs[3])
    fresh = Configuration(robot, qs[3])
    for name in ("positions", "normals", "position_jacobians", "normal_jacobians",
                 "angular_jacobians", "palm_pose", "palm_jacobian"):  # fmt: skip
        np.testing.assert_array_equal(getattr(c, name), getattr(fresh, name), err_msg=name)
    np.testing.assert_allclose(c.position_jacobians, robot.fingertip_jacobians(qs[3]), atol=1e-12)
    for f in robot.fingers:
        np.testing.assert_allclose(
            c.frame_jacobian(f.tip_frame), robot.frame_jacobian(qs[3], f.tip_frame), atol=1e-12
        )


@settings(max_examples=10)
@given(data=st.data())
def test_geometry_placements_follow_every_update(robot, data):
    """One GeometryData serves a configuration's life: after each update (read or not in
    between) its placements are those of a fresh forward-kinematics pass at the new q."""
    n = robot.nq
    qs = [_q(robot, data.draw(st.lists(unit, min_size=n, max_size=n))) for _ in range(3)]
    c = Configuration(robot, qs[0])
    first = c.geometry_data
    for k, q in enumerate(qs[1:]):
        if k == 0:
            c.update(qs[0] + 0.0)  # an update whose placements are never read
        c.update(q)
        assert c.geometry_data is first
        for M, oMg in zip(robot.geometry_placements(q), c.geometry_data.oMg):
            np.testing.assert_array_equal(oMg.homogeneous, M)
