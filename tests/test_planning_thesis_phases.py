"""The IK phases of the thesis' planner (Chapter 5, planning.thesis_phases) and the scaled
quality (5.3): hand computations, forward-kinematics targets checked by an independent forward
kinematics, the virtual finger's symmetry, the thumb contact kept by the closed chain."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import robots
from armhand.core.errors import InputError
from armhand.ik import GraspTarget
from planning.qualification import EPS_O_Q, EPS_P_Q, scaled_quality
from planning.thesis_phases import (
    initial_grasp_phase,
    reachability_phase,
    thumb_reaching_phase,
    virtual_finger_ik,
    virtual_finger_joints,
)
from robots.configuration import Configuration

TOL2 = (0.005, np.deg2rad(5.0))
TOL3 = (0.010, np.deg2rad(10.0))
F2, F3 = (10, 11), (12, 13)  # (proximal, distal) columns of fingers 2 and 3; ab is 9
MIRROR = np.diag([-1.0, 1.0, 1.0])  # the palm's yz-plane


@pytest.fixture(scope="module")
def kuka():
    return robots.load("kuka_barrett")


def _angle(a, b):
    a, b = np.asarray(a) / np.linalg.norm(a), np.asarray(b) / np.linalg.norm(b)
    return float(np.arctan2(np.linalg.norm(np.cross(a, b)), a @ b))


def _vf_configurations(robot, n, seed):
    """Configurations near q_home (arm moved by up to 0.3 rad) with fingers 2 and 3 equal."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = robot.q_home.copy()
        q[:7] += rng.uniform(-0.3, 0.3, 7)
        q[9] = rng.uniform(0.0, 0.6)
        q[F2[0]] = q[F3[0]] = rng.uniform(0.5, 1.2)
        q[F2[1]] = q[F3[1]] = rng.uniform(0.2, 0.6)
        out.append(q)
    return out


def _vf_target(robot, q):
    """The VF contact at ``q`` from the robot's own forward kinematics (midpoint, mean normal)."""
    fk = robot.forward_kinematics(q)
    n = fk.normals[1] + fk.normals[2]
    return 0.5 * (fk.positions[1] + fk.positions[2]), n / np.linalg.norm(n)


def _phases_2_3(robot, q_true):
    """Phases 2 and 3 (Alg. 5.3, then 5.4 from its q) onto the forward-kinematics contacts at
    ``q_true``: the forward kinematics there, the VF target and Phase 3's result."""
    fk = robot.forward_kinematics(q_true)
    m = fk.palm[:3, :3] @ np.array([1.0, 0.0, 0.0])
    tr = thumb_reaching_phase(robot, robot.q_home, fk.positions[0], fk.normals[0], m)
    p_v, n_v = _vf_target(robot, q_true)
    ig = initial_grasp_phase(robot, tr.q, fk.positions[0], fk.normals[0], p_v, n_v)
    return fk, p_v, n_v, ig


# ------------------------------------------------------------------------------- (5.3)
def test_scaled_quality_by_hand():
    """(5.3) on three contacts: weights 1, 1/2, -1/2 (position) and 1, 1/2, -1 (normal) sum to
    1.5, divided by 2 n_c = 6: a quarter of Q; every error at twice its threshold gives -Q."""
    e_p = [0.0, 0.010, 0.030]
    e_o = [0.0, np.deg2rad(26.5) / 2, np.deg2rad(53.0)]
    assert scaled_quality(0.02, e_p, e_o) == pytest.approx(0.005, rel=1e-12)
    assert scaled_quality(0.02, [0.04] * 3, [np.deg2rad(53.0)] * 3) == pytest.approx(-0.02)
    assert scaled_quality(0.02, [0.0] * 3, [0.0] * 3) == pytest.approx(0.02)
    assert (EPS_P_Q, EPS_O_Q) == (0.020, pytest.approx(0.46251225))


@given(
    q=st.floats(0.0, 1.0),
    errs=st.lists(st.tuples(st.floats(0, 0.1), st.floats(0, 3.0)), min_size=1, max_size=5),
)
def test_scaled_quality_never_exceeds_unscaled(q, errs):
    """Every weight of (5.3b) is at most 1, so Q_scaled <= Q_unscaled for Q >= 0 (QT.4's
    premise); it is linear in Q."""
    e_p, e_o = zip(*errs)
    s = scaled_quality(q, e_p, e_o)
    assert s <= q + 1e-15
    assert scaled_quality(2 * q, e_p, e_o) == pytest.approx(2 * s, abs=1e-15)


@pytest.mark.parametrize(
    ("args", "field"),
    [
        ((0.1, [0.0, 0.0], [0.0]), "normal_errors"),
        ((0.1, [], []), "position_errors"),
        ((0.1, [-0.001], [0.0]), "position_errors"),
        ((float("nan"), [0.0], [0.0]), "q_unscaled"),
        ((0.1, [float("nan")], [0.0]), "position_errors"),
    ],
)
def test_scaled_quality_bad_input_names_the_field(args, field):
    """No silent NaN: an empty error list or a NaN Q used to give NaN with a RuntimeWarning."""
    with pytest.raises(InputError, match=field):
        scaled_quality(*args)


# ------------------------------------------------------------------------ robot check
def test_other_robots_are_refused():
    pa = robots.load("panda_allegro")
    z = np.array([0.0, 0.0, 1.0])
    with pytest.raises(InputError, match="kuka_barrett"):
        thumb_reaching_phase(pa, pa.q_home, [0.5, 0, 0.3], z, [1.0, 0, 0])
    with pytest.raises(InputError, match="kuka_barrett"):
        initial_grasp_phase(pa, pa.q_home, [0.5, 0, 0.3], z, [0.5, 0.1, 0.3], -z)


# ----------------------------------------------------------------------------- Phase 2
def test_thumb_reaching_reaches_fk_targets(kuka):
    """Alg. 5.3 from q_home onto the thumb's contact of a nearby configuration (the major axis
    its palm's x-axis): within 5 mm / 5 deg by an independent forward kinematics, only the
    arm and the thumb moved, the palm turned towards the axis."""
    for q_true in _vf_configurations(kuka, 4, seed=1):
        fk = kuka.forward_kinematics(q_true)
        m = fk.palm[:3, :3] @ np.array([1.0, 0.0, 0.0])
        res = thumb_reaching_phase(kuka, kuka.q_home, fk.positions[0], fk.normals[0], -m)
        assert res.success, (res.status, res.position_errors_m, res.normal_errors_rad)
        got = kuka.forward_kinematics(res.q)
        assert np.linalg.norm(got.positions[0] - fk.positions[0]) <= TOL2[0]
        assert _angle(got.normals[0], fk.normals[0]) <= TOL2[1]
        np.testing.assert_array_equal(res.q[9:], kuka.q_home[9:])  # fingers 2, 3 untouched
        start = kuka.forward_kinematics(kuka.q_home).palm[:3, 0]
        # m is an axis: -m and m are the same alignment
        before = min(_angle(start, m), _angle(start, -m))
        after = min(_angle(got.palm[:3, 0], m), _angle(got.palm[:3, 0], -m))
        assert after < before
        assert 1 <= res.iterations <= 100


def test_thumb_reaching_ends_within_its_cap(kuka):
    """An unreachable contact (2 m away) ends at k_max = 100 with success false."""
    res = thumb_reaching_phase(kuka, kuka.q_home, [2.0, 0.0, 0.3], [0, 0, -1.0], [1.0, 0, 0])
    assert not res.success and res.status == "max_iterations" and res.iterations == 100


# ------------------------------------------------------------------ the virtual finger
@given(st.integers(0, 2**31 - 1))
def test_virtual_finger_joints_are_the_means(seed):
    robot = _KUKA
    q = robot.random_configuration(np.random.default_rng(seed))
    v = virtual_finger_joints(robot, q)
    assert v[F2[0]] == v[F3[0]] == pytest.approx(0.5 * (q[F2[0]] + q[F3[0]]))
    assert v[F2[1]] == v[F3[1]] == pytest.approx(0.5 * (q[F2[1]] + q[F3[1]]))
    keep = [k for k in range(14) if k not in (*F2, *F3)]
    np.testing.assert_array_equal(v[keep], q[keep])


_KUKA = robots.load("kuka_barrett")


def test_virtual_finger_ik_is_exact_for_a_reachable_vf(kuka):
    """Step 1 for the VF with the palm as in the target: a VF contact from forward kinematics
    with other (equal) finger joints is reached exactly, fingers 2 and 3 kept equal."""
    rng = np.random.default_rng(7)
    for q_true in _vf_configurations(kuka, 5, seed=2):
        p, n = _vf_target(kuka, q_true)
        start = q_true.copy()
        start[F2[0]] = start[F3[0]] = rng.uniform(0.3, 1.5)
        start[F2[1]] = start[F3[1]] = rng.uniform(0.0, 0.8)
        c = Configuration(kuka, kuka.to_virtual(start, 0.0), virtual=True)
        q, _ = kuka.from_virtual(virtual_finger_ik(c, p, n))
        got_p, got_n = _vf_target(kuka, q)
        assert np.linalg.norm(got_p - p) < 1e-5 and _angle(got_n, n) < 1e-4
        assert q[F2[0]] == q[F3[0]] and q[F2[1]] == q[F3[1]]


# ----------------------------------------------------------------------------- Phase 3
def test_initial_grasp_reaches_fk_targets_with_identical_fingers(kuka):
    """Alg. 5.4 after Alg. 5.3 on forward-kinematics targets: thumb and VF within 10 mm /
    10 deg (independent forward kinematics), fingers 2 and 3 with equal joints and mirror
    images of each other through the palm's yz-plane (Fig. 5.5's virtual finger)."""
    for q_true in _vf_configurations(kuka, 4, seed=3):
        fk, p_v, n_v, res = _phases_2_3(kuka, q_true)
        assert res.success, (res.status, res.position_errors_m, res.normal_errors_rad)
        assert res.q[F2[0]] == res.q[F3[0]] and res.q[F2[1]] == res.q[F3[1]]
        got = kuka.forward_kinematics(res.q)
        R, o = got.palm[:3, :3], got.palm[:3, 3]
        np.testing.assert_allclose(MIRROR @ (R.T @ (got.positions[1] - o)),
                                   R.T @ (got.positions[2] - o), atol=1e-9)  # fmt: skip
        np.testing.assert_allclose(MIRROR @ (R.T @ got.normals[1]), R.T @ got.normals[2],
                                   atol=1e-9)  # fmt: skip
        g_p, g_n = _vf_target(kuka, res.q)
        assert np.linalg.norm(g_p - p_v) <= TOL3[0] and _angle(g_n, n_v) <= TOL3[1]
        assert np.linalg.norm(got.positions[0] - fk.positions[0]) <= TOL3[0]
        assert _angle(got.normals[0], fk.normals[0]) <= TOL3[1]
        assert res.iterations <= 300


# ----------------------------------------------------------------------------- Phase 4
def test_reachability_keeps_the_thumb_contact(kuka):
    """Alg. 5.5 line 11 from Phase 3's q_IG onto forward-kinematics targets: whether or not the
    fingers get there in 300 iterations, the thumb ends within 5 mm / 5 deg of its contact
    (independent forward kinematics); converged runs have every finger within tolerance."""
    converged = 0
    for q_true in _vf_configurations(kuka, 4, seed=4):
        fk, p_v, n_v, ig = _phases_2_3(kuka, q_true)
        target = GraspTarget(fk.positions, fk.normals / np.linalg.norm(fk.normals, axis=1)[:, None])
        res = reachability_phase(kuka, ig.q, target)
        got = kuka.forward_kinematics(res.q)
        assert np.linalg.norm(got.positions[0] - fk.positions[0]) <= TOL2[0]
        assert _angle(got.normals[0], fk.normals[0]) <= TOL2[1] + 1e-9
        assert res.iterations <= 300
        if res.success:
            converged += 1
            pos = np.linalg.norm(got.positions - fk.positions, axis=1)
            assert np.all(pos <= TOL2[0])
    assert converged >= 2
