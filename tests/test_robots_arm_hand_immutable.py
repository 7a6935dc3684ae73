"""ArmHand as an immutable description (issue 11 section 1): no mutable state on the robot,
accessors that equal robots.Configuration exactly, and threads that share one robot."""

from __future__ import annotations

import dataclasses
import sys
import threading

import numpy as np
import pytest

import robots

NAMES = robots.available()


@pytest.fixture(scope="module", params=NAMES)
def robot(request):
    return robots.load(request.param)


def _pin_reference(robot, q):
    """Fingertip positions and position Jacobians by Pinocchio on its own fresh data (the
    independent reference: no armhand code)."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    ids = [model.getFrameId(f.tip_frame) for f in robot.fingers]
    P = np.array([data.oMf[i].translation for i in ids])
    pin.computeJointJacobians(model, data, q)
    J = np.array([pin.getFrameJacobian(model, data, i, pin.LOCAL_WORLD_ALIGNED)[:3] for i in ids])
    return P, J


def test_the_robot_holds_no_pinocchio_data_and_cannot_be_changed(robot):
    import pinocchio as pin

    held = [k for k, v in vars(robot).items() if isinstance(v, (pin.Data, pin.GeometryData))]
    assert held == []
    with pytest.raises(dataclasses.FrozenInstanceError):
        robot.name = "other"  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        robot.q_home[0] = 1.0
    assert isinstance(robot.disabled_collision_pairs, tuple)


def test_accessors_equal_a_configuration_exactly(robot):
    """Every kinematic accessor returns exactly (bit for bit) what a Configuration of its own
    computes, as a fresh writable array (the accessors are wrappers, not a second
    implementation)."""
    from robots.configuration import Configuration

    rng = np.random.default_rng(17)
    frame = robot.fingers[1].tip_frame
    for _ in range(5):
        q = robot.random_configuration(rng)
        c = Configuration(robot, q)
        fk = robot.forward_kinematics(q)
        pairs = [
            (fk.positions, c.positions), (fk.normals, c.normals), (fk.palm, c.palm_pose),
            (robot.fingertip_positions(q), c.positions),
            (robot.fingertip_normals(q), c.normals),
            (robot.palm_pose(q), c.palm_pose),
            (robot.fingertip_jacobians(q), c.position_jacobians),
            (robot.normal_jacobians(q), c.normal_jacobians),
            (robot.palm_jacobian(q), c.palm_jacobian),
            (robot.frame_pose(q, frame), c.frame_pose(frame)),
            (robot.frame_jacobian(q, frame), c.frame_jacobian(frame)),
        ]  # fmt: skip
        qv = robot.to_virtual(q, rng.uniform(-1, 1))
        cv = Configuration(robot, qv, virtual=True)
        pairs += [
            (robot.virtual_frame_pose(qv, robot.contact_frame), cv.frame_pose(robot.contact_frame)),
            (robot.virtual_frame_jacobian(qv, robot.contact_frame),
             cv.frame_jacobian(robot.contact_frame)),
        ]  # fmt: skip
        for got, want in pairs:
            assert got.flags.writeable and got is not want
            np.testing.assert_array_equal(got, want)
        P, J = _pin_reference(robot, q)
        np.testing.assert_array_equal(fk.positions, P)
        np.testing.assert_array_equal(robot.fingertip_jacobians(q), J)
        placements = robot.geometry_placements(q)
        for M, oMg in zip(placements, c.geometry_data.oMg):
            np.testing.assert_array_equal(M, oMg.homogeneous)


def test_an_accessor_does_not_move_a_solves_configuration(robot):
    """The accessors' reusable configuration is not the qp solver's (scratch slots)."""
    from robots.configuration import scratch

    solve_c = scratch(robot, False, "qp")
    q = robot.q_home
    solve_c.update(q)
    robot.forward_kinematics(robot.lower)
    np.testing.assert_array_equal(solve_c.q, q)


def test_two_threads_computing_fk_on_one_robot_get_their_own_results(robot):
    """Two threads call forward_kinematics and fingertip_jacobians on the same ArmHand at two
    configurations, with the interpreter switching threads every microsecond; each must get
    exactly its own configuration's values (the Pinocchio reference on fresh data). A robot
    holding one shared Data fails this: one thread reads the other's pass."""
    rng = np.random.default_rng(4)
    qs = [robot.random_configuration(rng) for _ in range(2)]
    refs = [_pin_reference(robot, q) for q in qs]
    wrong: list[tuple[int, int]] = []
    barrier = threading.Barrier(2)

    def work(k: int) -> None:
        barrier.wait()
        for i in range(400):
            fk = robot.forward_kinematics(qs[k])
            J = robot.fingertip_jacobians(qs[k])
            if not (np.array_equal(fk.positions, refs[k][0]) and np.array_equal(J, refs[k][1])):
                wrong.append((k, i))
                return

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(interval)
    assert wrong == []
