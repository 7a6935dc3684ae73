"""The thesis' solvers' equations on hand-checked cases, against independent references: the
weighted DLS step vs lstsq on the stacked system, the projector vs scipy's null space, the
closed-chain Jacobian (4.22)-(4.24) vs finite differences of the closed loop (passive joints
solved by Newton), the null-space enlargement (Alg. 4.2) vs finite differences of the thumb
task, the other fingers' IK (4.20)-(4.21) vs exact FK targets and a brute-force grid, and the
palm motion (4.29)-(4.30) on a pure palm translation."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import robots
from armhand.ik import GraspTarget
from armhand.ik.dls_step import damped_step, null_space_projector
from armhand.ik.hik_armhand import enlarged_thumb_jacobian, new_reference_frame
from armhand.ik.problem import IKProblem
from armhand.ik.tasks import normal_angle
from armhand.ik.tfcc import closed_chain_jacobian, other_fingers_ik, palm_motion
from robots.configuration import Configuration


@pytest.fixture(scope="module")
def kuka():
    return robots.load("kuka_barrett")


def _problem(robot, target):
    return IKProblem(robot=robot, targets=target, q0=robot.q_home.copy())


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 8), st.integers(1, 8), st.integers(0, 2**31 - 1))
def test_damped_step_is_the_stacked_least_squares(m, n, seed):
    """argmin (J dq - e)^T W_E (J dq - e) + dq^T (lambda^2 W + X) dq == lstsq of
    [W_E^1/2 J; (lambda^2 W + X)^1/2] dq = [W_E^1/2 e; 0]."""
    rng = np.random.default_rng(seed)
    J, e = rng.normal(size=(m, n)), rng.normal(size=m)
    lam = float(rng.uniform(0.1, 3.0))
    w_e, w_q, x = rng.uniform(0.1, 5, m), rng.uniform(0.1, 5, n), rng.uniform(0, 2, n)
    dq = damped_step(J, e, lam, joint_weights=w_q, error_weights=w_e, extra=x)
    A = np.vstack([np.sqrt(w_e)[:, None] * J, np.diag(np.sqrt(lam**2 * w_q + x))])
    b = np.concatenate([np.sqrt(w_e) * e, np.zeros(n)])
    ref = np.linalg.lstsq(A, b, rcond=None)[0]
    np.testing.assert_allclose(dq, ref, rtol=1e-8, atol=1e-10)
    # the classic DLS closed form J^T (J J^T + lambda^2 I)^-1 e
    np.testing.assert_allclose(
        damped_step(J, e, lam), J.T @ np.linalg.solve(J @ J.T + lam**2 * np.eye(m), e),
        rtol=1e-8, atol=1e-10,
    )  # fmt: skip


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 6), st.integers(2, 9), st.integers(0, 2**31 - 1))
def test_projector_is_onto_scipys_null_space(m, n, seed):
    rng = np.random.default_rng(seed)
    J = rng.normal(size=(m, n))
    if m > 1:
        J[-1] = J[0]  # a dependent row: rank m - 1
    Z = scipy.linalg.null_space(J)
    np.testing.assert_allclose(null_space_projector(J), Z @ Z.T, atol=1e-10)


def _closed_loop_palm(robot, qv0, active, passive, da):
    """Move the active joints by ``da``, solve the passive ones by Newton so the thumb contact
    frame keeps its pose, return the palm pose (the closed chain's kinematics)."""
    c = Configuration(robot, qv0, virtual=True)
    T0 = pin.SE3(c.frame_pose(robot.contact_frame))
    q = qv0.copy()
    q[list(active)] += da
    for _ in range(30):
        c.update(q)
        T = pin.SE3(c.frame_pose(robot.contact_frame))
        err = pin.log6(T0.inverse() * T).vector  # body frame of T0, linear first
        if np.linalg.norm(err) < 1e-14:
            break
        J = c.frame_jacobian(robot.contact_frame)  # world-aligned at the contact
        R = T0.rotation
        Jb = np.vstack([R.T @ J[:3], R.T @ J[3:]])
        q[list(passive)] -= np.linalg.lstsq(Jb[:, list(passive)], err, rcond=None)[0]
    c.update(q)
    return c.palm_pose


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_closed_chain_jacobian_matches_the_closed_loop(kuka, seed):
    """J_cc u (4.22)-(4.24) == central differences of the palm's body twist when the active
    joints move along u and the passive joints keep the loop closed."""
    rng = np.random.default_rng(seed)
    qv0 = kuka.to_virtual(kuka.q_home + rng.uniform(-0.3, 0.3, kuka.nq), float(rng.uniform(-1, 1)))
    c = Configuration(kuka, qv0, virtual=True)
    chain = closed_chain_jacobian(c, scale=1.0)
    assert chain.active == (c.virtual_column, 8, 6, 5)
    assert chain.passive == (7, 0, 1, 2, 3, 4)
    T0 = pin.SE3(c.palm_pose)
    h = 1e-5
    for _ in range(3):
        u = rng.normal(size=4)
        Tp = pin.SE3(_closed_loop_palm(kuka, qv0, chain.active, chain.passive, h * u))
        Tm = pin.SE3(_closed_loop_palm(kuka, qv0, chain.active, chain.passive, -h * u))
        tw = (pin.log6(T0.inverse() * Tp).vector - pin.log6(T0.inverse() * Tm).vector) / (2 * h)
        fd = np.concatenate([tw[3:], tw[:3]])  # thesis order [omega; v]
        np.testing.assert_allclose(chain.J @ u, fd, rtol=1e-5, atol=1e-6)
    # (4.24) as printed leaves out the 7th arm joint: only the q_arm7 column differs, by the
    # palm's turn about its own z-axis (the a7 axis runs through the palm origin)
    printed = closed_chain_jacobian(c, scale=1.0, as_printed=True)
    np.testing.assert_allclose(printed.J[:, [0, 1, 3]], chain.J[:, [0, 1, 3]], atol=1e-12)
    np.testing.assert_allclose(chain.J[:, 2] - printed.J[:, 2], [0, 0, 1, 0, 0, 0], atol=1e-9)


def test_null_space_enlargement_frees_the_turn_about_the_thumb_normal(kuka):
    """Alg. 4.2 + Section 4.5.3: the rotation of the thumb about its normal (a joint motion
    found independently by lstsq on the thumb's 6-D Jacobian) lies in the enlarged null space
    and not in the full one; a motion projected into the enlarged null space keeps the thumb's
    point and normal to first order (the change shrinks quadratically with the step)."""
    rng = np.random.default_rng(3)
    q = kuka.q_home + rng.uniform(-0.3, 0.3, kuka.nq)
    c = Configuration(kuka, q)
    n_t = c.normals[0]
    R_new = new_reference_frame(c, n_t)  # the target normal = the current one: R = I
    np.testing.assert_allclose(R_new, c.rotations[0], atol=1e-12)
    Jp, Jw = c.position_jacobians[0], c.angular_jacobians[0]
    J_enl = enlarged_thumb_jacobian(Jw, R_new, np.array(kuka.thumb.normal_axis))
    turn = np.linalg.lstsq(np.vstack([Jp, Jw]), np.concatenate([np.zeros(3), n_t]), rcond=None)[0]
    assert np.allclose(np.vstack([Jp, Jw]) @ turn, np.concatenate([np.zeros(3), n_t]), atol=1e-9)
    N_enl = null_space_projector(np.vstack([Jp, J_enl]))
    N_full = null_space_projector(np.vstack([Jp, Jw]))
    np.testing.assert_allclose(N_enl @ turn, turn, atol=1e-9)
    assert np.linalg.norm(N_full @ turn) < 1e-9 * np.linalg.norm(turn)
    d = N_enl @ rng.normal(size=kuka.nq)
    changes = []
    for eps in (1e-3, 1e-4):
        c2 = Configuration(kuka, q + eps * d)
        changes.append(
            (np.linalg.norm(c2.positions[0] - c.positions[0]), normal_angle(c2.normals[0], n_t))
        )
    for k in range(2):
        assert changes[1][k] < 0.02 * changes[0][k] + 1e-12  # ~ eps^2: a 100x drop
    free = rng.normal(size=kuka.nq)  # an unprojected motion moves the thumb at first order
    c3 = Configuration(kuka, q + 1e-4 * free)
    assert np.linalg.norm(c3.positions[0] - c.positions[0]) > 1e-6


def test_other_fingers_ik_solves_reachable_fingers_exactly(kuka):
    """(4.20)-(4.21): with the arm and thumb as in the target, the other fingers' targets from
    forward kinematics with other finger joints are reached exactly by Step 1 alone."""
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = kuka.random_configuration(rng)
        t = GraspTarget.from_configuration(kuka, q)
        start = q.copy()
        start[9:] = kuka.random_configuration(rng)[9:]  # ab, f22, f23, f32, f33 elsewhere
        c = Configuration(kuka, kuka.to_virtual(start, 0.0), virtual=True)
        c.update(other_fingers_ik(_problem(kuka, t), c))
        pos, ang = t.errors(c.positions, c.normals)
        assert np.all(pos[1:] < 1e-6) and np.all(ang[1:] < 1e-5), (pos, ang)


def test_other_fingers_ik_position_is_the_bounded_minimum(kuka):
    """(4.21) on unreachable points: with the spread and the flexion sum found, no feasible
    split theta_2 + theta_3 (a brute-force grid through the robot's FK) is closer."""
    rng = np.random.default_rng(6)
    lo, hi = kuka.lower, kuka.upper
    for _ in range(4):
        q = kuka.random_configuration(rng)
        t0 = GraspTarget.from_configuration(kuka, q)
        pts = t0.points + np.vstack([np.zeros(3), rng.normal(scale=0.03, size=(2, 3))])
        t = GraspTarget(pts, t0.normals)
        c = Configuration(kuka, kuka.to_virtual(q, 0.0), virtual=True)
        qv = other_fingers_ik(_problem(kuka, t), c)
        qp, _ = kuka.from_virtual(qv)
        for i, (j2, j3) in ((1, (10, 11)), (2, (12, 13))):
            got = np.linalg.norm(kuka.fingertip_positions(qp)[i] - pts[i])
            s = qp[j2] + qp[j3]
            grid = np.linspace(max(lo[j2], s - hi[j3]), min(hi[j2], s - lo[j3]), 2001)
            best = np.inf
            for th2 in grid:
                qq = qp.copy()
                qq[j2], qq[j3] = th2, s - th2
                best = min(best, np.linalg.norm(kuka.fingertip_positions(qq)[i] - pts[i]))
            assert got <= best + 1e-9
            assert lo[j2] - 1e-12 <= qp[j2] <= hi[j2] + 1e-12
            assert lo[j3] - 1e-12 <= qp[j3] <= hi[j3] + 1e-12


def test_palm_motion_of_a_pure_translation(kuka):
    """(4.28)-(4.30): if the other fingers' targets are their current contacts shifted by d
    (normals unchanged), the palm's desired motion is the translation d in the palm frame (mm)
    and no rotation."""
    c = Configuration(kuka, kuka.to_virtual(kuka.q_home, 0.0), virtual=True)
    d = np.array([0.004, -0.002, 0.003])
    pts = c.positions + np.vstack([np.zeros(3), d, d])
    t = GraspTarget(pts, c.normals / np.linalg.norm(c.normals, axis=1, keepdims=True))
    e_o, e_p = palm_motion(_problem(kuka, t), c)
    np.testing.assert_allclose(e_o, 0, atol=1e-7)
    np.testing.assert_allclose(e_p, 1000 * c.palm_pose[:3, :3].T @ d, atol=1e-6)


def _dh_origin(alpha: float, a: float, theta: float, d: float) -> np.ndarray:
    """The origin of the standard DH transform (erratum 3): ``(a cos theta, a sin theta, d)``."""
    return np.array([a * np.cos(theta), a * np.sin(theta), d])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_finger_base_points_are_the_knuckles_of_tables_b2_b4(kuka, seed):
    """Fig. 4.5(a)'s base points are each finger's first joint after the palm: by the first
    rows of Tables B.2-B.4, (0, 50, 0), (25, 0, 0) and (-25, 0, 0) mm in the palm frame at any
    configuration (finger 3's knuckle is its own, not the shared spread joint's)."""
    from armhand.ik.thesis import finger_base_points

    rng = np.random.default_rng(seed)
    q = kuka.random_configuration(rng)
    c = Configuration(kuka, q)
    T = c.palm_pose
    local = (finger_base_points(c) - T[:3, 3]) @ T[:3, :3]
    ref = np.array([
        _dh_origin(np.pi / 2, 0.050, np.pi / 2, 0.0),  # Table B.2 row 1
        _dh_origin(0.0, 0.025, 0.0, 0.0),  # Table B.3 row 1
        _dh_origin(np.pi, -0.025, 0.0, 0.0),  # Table B.4 row 1
    ])  # fmt: skip
    np.testing.assert_allclose(local, ref, atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(
    st.integers(0, 2**31 - 1),
    st.floats(0.0, 3.0),  # at ab = pi fingers 2 and 3 join the thumb's side: Y = 0
    st.floats(0.3, 2.0),
    st.floats(0.0, 0.84),
)
def test_palm_estimate_is_the_true_palm_for_equal_flexions(seed, spread, proximal, distal):
    """(4.13)-(4.14) from the desired contacts, mapped to the model's palm frame through the
    base points (palm_task's thesis reading), is the palm's true orientation (forward
    kinematics) whenever the three fingers are flexed alike: the mirror symmetry about the
    palm's y-z plane keeps the contact triangle parallel to the base triangle, as long as the
    tips have not curled past the palm's centre: with the links of Tables B.2-B.4 (50, 70,
    58 mm), the thumb tip's palm y is 50 + L and finger 2's is -(50 + L) cos(ab), L = 70 cos
    th + 58 cos(th + d), so Y of (4.13), (50 + L)(1 + cos ab) along the palm's y, keeps its
    direction iff L > -50 mm and ab < pi. (Before the base-point fix, palm_task found the base
    points collinear and returned no palm task.)"""
    from armhand.ik.thesis import palm_task

    assume(70 * np.cos(proximal) + 58 * np.cos(proximal + distal) > -50 + 1.0)

    kuka = robots.load("kuka_barrett")
    q = kuka.random_configuration(np.random.default_rng(seed))
    q[7:] = [proximal, distal, spread, proximal, distal, proximal, distal]
    target = GraspTarget.from_configuration(kuka, q)
    task = palm_task(_problem(kuka, target), Configuration(kuka, kuka.q_home))
    assert task is not None
    R_true = kuka.forward_kinematics(q).palm[:3, :3]
    assert np.linalg.norm(scipy.linalg.logm(task.target.T @ R_true)) < 1e-6
