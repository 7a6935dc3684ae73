"""armhand.ik.tasks: every task's Jacobian is the derivative of its own error (central
differences on both robots, physical and virtual model), the errors match their closed forms,
and the targets are validated."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import robots
from armhand.core.differences import central_jacobian
from armhand.core.errors import InputError
from armhand.core.frames import random_rotation, rotation_about
from armhand.ik.targets import GraspTarget
from armhand.ik.tasks import (
    ClosedChainContactTask,
    ContactNormalTask,
    FingertipPositionTask,
    PalmOrientationTask,
    PostureTask,
    estimate_palm_rotation,
    normal_angle,
    sphere_log,
    thesis_normal_error,
)
from robots.configuration import Configuration

NAMES = ["kuka_barrett", "panda_allegro"]
H = 1e-6


@pytest.fixture(scope="module", params=NAMES)
def robot(request):
    return robots.load(request.param)


def _q(robot, u, virtual=False):
    q = robot.lower + np.asarray(u[: robot.nq]) * (robot.upper - robot.lower)
    if virtual:
        return robot.to_virtual(q, -np.pi + 2 * np.pi * u[robot.nq])
    return q


def _fd_jacobian(task, robot, x, virtual):
    """Central differences of ``task.error`` in each coordinate (all joints are revolute)."""
    return central_jacobian(lambda y: task.error(Configuration(robot, y, virtual)), x, H)


def _check(task, robot, x, virtual, atol=2e-6):
    c = Configuration(robot, x, virtual)
    J = task.jacobian(c)
    assert J.shape == (task.dimension, c.nv)
    np.testing.assert_allclose(J, _fd_jacobian(task, robot, x, virtual), atol=atol, rtol=1e-5)
    level = task.level(c)
    np.testing.assert_allclose(level.A, task.weight[:, None] * J)
    np.testing.assert_allclose(level.b, -task.gain * task.weight * task.error(c))


unit = st.floats(0.05, 0.95)
qs = st.lists(unit, min_size=25, max_size=25)


@settings(max_examples=4)
@given(u=qs, v=qs, virtual=st.booleans())
def test_fingertip_position_jacobian(robot, u, v, virtual):
    x = _q(robot, u, virtual)
    target = robot.fingertip_positions(_q(robot, v))
    for i in range(len(robot.fingers)):
        task = FingertipPositionTask(i, target[i], weight=2.0)
        c = Configuration(robot, x, virtual)
        np.testing.assert_allclose(task.error(c), c.positions[i] - target[i])
        _check(task, robot, x, virtual)


@settings(max_examples=4)
@given(u=qs, v=qs, virtual=st.booleans())
def test_contact_normal_jacobian(robot, u, v, virtual):
    x = _q(robot, u, virtual)
    target = robot.fingertip_normals(_q(robot, v))
    for i in range(len(robot.fingers)):
        task = ContactNormalTask(i, target[i] / np.linalg.norm(target[i]))
        _check(task, robot, x, virtual)


def test_contact_normal_jacobian_near_alignment_and_at_right_angle(robot):
    """Both ends of the log map's range that the 3-row forms get wrong: ~0 and 90 degrees."""
    rng = np.random.default_rng(3)
    q = robot.lower + rng.uniform(0.2, 0.8, robot.nq) * (robot.upper - robot.lower)
    c = Configuration(robot, q)
    n = c.normals[0]
    axis = np.cross(n, [0.3, 0.1, 0.9])
    for angle in (1e-4, np.pi / 2, 2.5):
        target = rotation_about(axis, angle) @ n
        task = ContactNormalTask(0, target)
        assert np.linalg.norm(task.error(c)) == pytest.approx(angle, abs=1e-9)
        assert task.angle(c) == pytest.approx(angle, abs=1e-9)
        _check(task, robot, q, False)
        # full rank 2 everywhere below pi (the n_c x n_d form drops to rank 1 at 90 degrees)
        assert np.linalg.matrix_rank(task.jacobian(c), tol=1e-8) == 2


@settings(max_examples=30)
@given(a=st.lists(st.floats(-1, 1), min_size=3, max_size=3),
       b=st.lists(st.floats(-1, 1), min_size=3, max_size=3))  # fmt: skip
def test_normal_errors_against_closed_forms(a, b):
    a, b = np.array(a), np.array(b)
    if np.linalg.norm(a) < 1e-3 or np.linalg.norm(b) < 1e-3:
        return
    na, nb = a / np.linalg.norm(a), b / np.linalg.norm(b)
    phi = np.arccos(np.clip(na @ nb, -1, 1))
    assert normal_angle(a, b) == pytest.approx(phi, abs=1e-7)
    e = thesis_normal_error(na, nb)
    assert np.linalg.norm(e) == pytest.approx(phi, abs=1e-7)
    if 1e-3 < phi < np.pi - 1e-3:
        # the rotation vector turns n_c onto n_d (Rodrigues)
        np.testing.assert_allclose(rotation_about(e, phi) @ na, nb, atol=1e-9)
        # the sphere log is that rotation vector turned by 90 degrees about n_d
        from armhand.core.frames import orthonormal_frame

        B = orthonormal_frame(nb)[:, :2]
        np.testing.assert_allclose(B @ sphere_log(na, nb), np.cross(nb, e), atol=1e-9)


@settings(max_examples=30)
@given(seed=st.integers(0, 10_000), k=st.integers(1, 5))
def test_row_wise_normal_angles_against_arccos(seed, k):
    """normal_angles (compiled, (4.17) row by row) against arccos of the unit vectors' dot
    product, away from 0 and pi where arccos is accurate."""
    from armhand.ik.tasks import normal_angles

    rng = np.random.default_rng(seed)
    A, B = rng.normal(size=(k, 3)), rng.normal(size=(k, 3)) * rng.uniform(0.1, 10, (k, 1))
    ua = A / np.linalg.norm(A, axis=1, keepdims=True)
    ub = B / np.linalg.norm(B, axis=1, keepdims=True)
    ref = np.arccos(np.clip(np.sum(ua * ub, axis=1), -1, 1))
    got = normal_angles(A, B)
    far = (ref > 1e-3) & (ref < np.pi - 1e-3)
    np.testing.assert_allclose(got[far], ref[far], atol=1e-9)
    assert [normal_angle(a, b) for a, b in zip(A, B)] == list(got)


@settings(max_examples=4)
@given(u=qs, v=qs, virtual=st.booleans())
def test_palm_orientation_jacobian(robot, u, v, virtual):
    x = _q(robot, u, virtual)
    R_d = robot.palm_pose(_q(robot, v))[:3, :3]
    task = PalmOrientationTask(R_d, weight=[1.0, 2.0, 3.0])
    c = Configuration(robot, x, virtual)
    R = c.palm_pose[:3, :3]
    angle = np.arccos(np.clip((np.trace(R_d.T @ R) - 1) / 2, -1, 1))
    assert np.linalg.norm(task.error(c)) == pytest.approx(angle, abs=1e-7)
    _check(task, robot, x, virtual)


def test_palm_estimate_follows_4_13_and_4_14():
    rng = np.random.default_rng(0)
    P = rng.normal(size=(3, 3))
    R = estimate_palm_rotation(P)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    # Y along p1 - (p2 + p3)/2, Z normal to the triangle, X in the plane (4.14)
    Y = P[0] - (P[1] + P[2]) / 2
    np.testing.assert_allclose(R[:, 1], Y / np.linalg.norm(Y), atol=1e-12)
    Z = np.cross(P[1] - P[2], Y)
    np.testing.assert_allclose(R[:, 2], Z / np.linalg.norm(Z), atol=1e-12)
    # it turns with the points: R_est(Q P) = Q R_est(P)
    Q = random_rotation(rng)
    np.testing.assert_allclose(estimate_palm_rotation(P @ Q.T), Q @ R, atol=1e-12)
    with pytest.raises(InputError, match="collinear"):
        estimate_palm_rotation([[0, 0, 0], [1, 0, 0], [2, 0, 0]])


def test_palm_from_contacts_recovers_the_palm_when_the_hand_is_unchanged(robot):
    """Same hand joints, another arm pose: the estimate maps onto the true palm exactly."""
    rng = np.random.default_rng(1)
    q_ref = robot.q_home.copy()
    q = q_ref.copy()
    arm = list(Configuration(robot, q_ref).arm_columns)
    q[arm] = rng.uniform(robot.lower[arm], robot.upper[arm])
    task = PalmOrientationTask.from_contacts(
        robot.fingertip_positions(q), Configuration(robot, q_ref)
    )
    np.testing.assert_allclose(task.target, robot.palm_pose(q)[:3, :3], atol=1e-10)


@settings(max_examples=4)
@given(u=qs, v=qs)
def test_closed_chain_jacobian_and_free_virtual_column(robot, u, v):
    x = _q(robot, u, True)
    target = robot.virtual_frame_pose(_q(robot, v, True), robot.contact_frame)
    task = ClosedChainContactTask(target)
    # the log map is discontinuous at a half turn and its derivative grows like 1/(pi - angle):
    # central differences there measure rounding, not the Jacobian
    assume(np.linalg.norm(task.error(Configuration(robot, x, True))[3:]) < np.pi - 0.1)
    _check(task, robot, x, True)
    # holding the contact pose leaves the turn about the normal free: at the target itself,
    # turning the virtual joint and the thumb tip together keeps the error zero to first order
    c = Configuration(robot, x, True)
    at = ClosedChainContactTask(c.frame_pose(robot.contact_frame))
    np.testing.assert_allclose(at.error(c), 0.0, atol=1e-12)
    with pytest.raises(InputError, match="virtual"):
        task.error(Configuration(robot, _q(robot, u)))


@settings(max_examples=3)
@given(u=qs, v=qs, virtual=st.booleans())
def test_posture_jacobian(robot, u, v, virtual):
    x = _q(robot, u, virtual)
    ref = _q(robot, v)
    task = PostureTask(ref, columns=[0, 3, robot.nq - 1], weight=0.5)
    c = Configuration(robot, x, virtual)
    q_phys = c.physical_q
    np.testing.assert_allclose(task.error(c), (q_phys - ref)[[0, 3, robot.nq - 1]], atol=1e-12)
    _check(task, robot, x, virtual)
    if virtual:  # the virtual joint is not regulated
        assert np.all(task.jacobian(c)[:, c.virtual_column] == 0)


def test_task_parameters_are_checked():
    with pytest.raises(InputError, match="gain"):
        FingertipPositionTask(0, [0, 0, 0], gain=2.0)
    with pytest.raises(InputError, match="weight"):
        FingertipPositionTask(0, [0, 0, 0], weight=[1.0, 2.0])
    with pytest.raises(InputError, match="target"):
        ContactNormalTask(0, [0, 0, 0])
    with pytest.raises(InputError, match="target"):
        PalmOrientationTask(np.ones((3, 3)))


# ------------------------------------------------------------------------------------ targets
def test_targets_are_validated(robot):
    t = GraspTarget.from_configuration(robot, robot.q_home)
    assert t.check_robot(robot) is t
    F = len(robot.fingers)
    P, N = t.points, t.normals
    with pytest.raises(InputError, match=rf"targets\.points.*expected {F} contacts"):
        GraspTarget(P[:-1], N[:-1]).check_robot(robot)
    bad = P.copy()
    bad[1, 2] = np.nan
    with pytest.raises(InputError, match=r"targets\.points"):
        GraspTarget(bad, N)
    zero = N.copy()
    zero[1] = 0
    with pytest.raises(InputError, match=r"targets\.normals\[1\].*zero"):
        GraspTarget(P, zero)
    long = N.copy()
    long[2] *= 1.01
    with pytest.raises(InputError, match=r"targets\.normals\[2\].*norm"):
        GraspTarget(P, long)
    with pytest.raises(InputError, match=rf"targets\.normals: expected {F} normals"):
        GraspTarget(P, N[:-1])
    with pytest.raises(InputError, match=r"targets\[4\]\.normals: is missing"):
        GraspTarget.from_dict({"points": P.tolist()}, "targets[4]")
    with pytest.raises(InputError, match=r"targets\.points"):
        GraspTarget([[0, 0, "x"]], [[0, 0, 1]])
    round_trip = GraspTarget.from_dict(t.to_dict())
    np.testing.assert_array_equal(round_trip.points, P)
    pos, ang = t.errors(P, N)
    np.testing.assert_allclose(pos, 0.0)
    np.testing.assert_allclose(ang, 0.0, atol=1e-7)


# ------------------------------------------------------------------------------------- result
def test_result_json_and_status_vocabulary():
    import json

    from armhand.ik.result import STATUSES, IKResult, PhaseTrace

    tr = PhaseTrace("thumb_first", np.zeros((2, 3)), np.zeros(2))
    r = IKResult(True, "converged", np.arange(3.0), 0.1, np.array([1e-3, 2e-3]),
                 np.array([0.01, 0.02]), 12, 1, 0.004, "qp", {"table": 0.05}, (tr,))  # fmt: skip
    d = json.loads(json.dumps(r.to_json(trace=True)))
    assert d["q"] == [0.0, 1.0, 2.0] and d["status"] == "converged"
    assert d["trace"][0]["name"] == "thumb_first" and r.min_distance == 0.05
    assert "trace" not in r.to_json()
    assert r.max_position_error_m == 2e-3
    assert set(STATUSES) >= {"converged", "max_iterations", "max_time", "infeasible"}
    with pytest.raises(ValueError, match="unknown IK status"):
        IKResult(False, "timeout", np.zeros(3), 0.0, np.zeros(2), np.zeros(2), 0, 0, 0.0, "qp")
