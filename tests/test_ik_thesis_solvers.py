"""The thesis' solvers (dls, edlm, hik, tfcc) through solve_ik: converged results are within
tolerance by an independent forward-kinematics check, IK-TFCC and HIK-ArmHand reach easy
targets near the fixed start, every run ends with a status of the vocabulary within its caps,
within_limits tells the truth, bad options are named. (Success rates over many targets:
docs/experiments/thesis_ik_rates.py, a measurement script.)"""

from __future__ import annotations

import numpy as np
import pytest

import armhand.ik.dls  # noqa: F401  (registers the methods)
import armhand.ik.edlm  # noqa: F401
import armhand.ik.hik_armhand  # noqa: F401
import armhand.ik.tfcc  # noqa: F401
import robots
from armhand.core.errors import InputError
from armhand.ik import METHODS, STATUSES, GraspTarget
from armhand.ik.solve import solve_ik

THESIS = ("dls", "edlm", "hik", "tfcc")
TOL_P, TOL_N = 0.005, 0.0524


@pytest.fixture(scope="module")
def kuka():
    return robots.load("kuka_barrett")


def _easy_targets(robot, n, seed):
    """Forward kinematics of q_home with the arm moved by up to 0.15 rad (the hand as at the
    start: Table 4.2's fixed hand configuration)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = robot.q_home.copy()
        q[:7] += rng.uniform(-0.15, 0.15, 7)
        out.append(GraspTarget.from_configuration(robot, q))
    return out


def _independent_check(robot, target, res):
    fk = robot.forward_kinematics(res.q)
    pos = np.linalg.norm(fk.positions - target.points, axis=1)
    ang = np.arccos(np.clip(np.sum(fk.normals * target.normals, axis=1), -1, 1))
    np.testing.assert_allclose(res.position_errors_m, pos, atol=1e-12)
    np.testing.assert_allclose(res.normal_errors_rad, ang, atol=1e-6)
    assert res.status in STATUSES
    assert res.within_limits == robot.within_limits(res.q)
    assert res.restarts == 0
    if res.success:
        assert res.status == "converged"
        assert np.all(pos <= TOL_P + 1e-12) and np.all(ang <= TOL_N + 1e-7)


def test_methods_are_registered():
    assert set(THESIS) <= set(METHODS)


@pytest.mark.parametrize("method", ["tfcc", "hik"])
def test_thumb_first_methods_reach_easy_targets(kuka, method):
    """Near the fixed start the thesis' two methods succeed on most targets (all converged
    results re-checked by forward kinematics)."""
    targets = _easy_targets(kuka, 4, seed=1)
    results = [solve_ik(kuka, t, method=method, max_iterations=3000, time_budget_s=20)
               for t in targets]  # fmt: skip
    for t, r in zip(targets, results):
        _independent_check(kuka, t, r)
    assert sum(r.success for r in results) >= 3, [r.status for r in results]


@pytest.mark.parametrize("method", ["dls", "edlm"])
def test_baselines_end_with_a_checked_status(kuka, method):
    for t in _easy_targets(kuka, 2, seed=2):
        res = solve_ik(kuka, t, method=method, max_iterations=2000, time_budget_s=10)
        _independent_check(kuka, t, res)


@pytest.mark.parametrize("method", THESIS)
def test_caps_end_every_run(kuka, method):
    """A far target with a tiny iteration cap, then a tiny time budget: the run stops with
    the cap's status, never hangs."""
    rng = np.random.default_rng(9)
    t = GraspTarget.from_configuration(kuka, kuka.random_configuration(rng))
    res = solve_ik(kuka, t, method=method, max_iterations=3, time_budget_s=30)
    assert res.status == "max_iterations" and res.iterations <= 3 and not res.success
    res = solve_ik(kuka, t, method=method, max_iterations=10_000, time_budget_s=0.05)
    assert res.status == "max_time" and not res.success
    assert res.time_s < 5.0  # one step past the budget at most (generous: a loaded machine)


@pytest.mark.parametrize("method", THESIS)
def test_unknown_option_is_named(kuka, method):
    t = _easy_targets(kuka, 1, seed=3)[0]
    with pytest.raises(InputError, match="options"):
        solve_ik(kuka, t, method=method, options={"dampnig": 2.0})


def test_trace_records_the_phases(kuka):
    t = _easy_targets(kuka, 1, seed=4)[0]
    res = solve_ik(kuka, t, method="tfcc", max_iterations=3000, time_budget_s=20, trace=True)
    names = [p.name for p in res.trace]
    assert names[0] == "thumb_reaching"
    assert all(p.configurations.shape[1] == kuka.nq for p in res.trace)
    np.testing.assert_allclose(res.trace[0].configurations[0], kuka.q_home)


def test_tfcc_thumb_reaching_reaches_the_grasps_palm(kuka):
    """Alg. 4.1 with IK-TFCC's priorities puts the palm orientation first; on Table 4.2's
    grasps its target (4.13)-(4.14) is the palm of the configuration that made the contacts,
    so the Thumb-Reaching phase ends with that palm (forward kinematics, independent of the
    estimate). Before the base-point fix there was no palm task and the palm ended 1-3 rad
    away."""
    from armhand.core.frames import so3_log
    from armhand.ik.thesis import thesis_protocol_configurations

    qs = thesis_protocol_configurations(kuka, n_hands=3, n_arms=1, seed=5)
    for q in qs:
        t = GraspTarget.from_configuration(kuka, q)
        res = solve_ik(kuka, t, method="tfcc", max_iterations=400, time_budget_s=20, trace=True)
        assert res.trace[0].name == "thumb_reaching"
        q1 = res.trace[0].configurations[-1]
        R1 = kuka.forward_kinematics(q1).palm[:3, :3]
        R = kuka.forward_kinematics(q).palm[:3, :3]
        assert np.linalg.norm(so3_log(R.T @ R1)) < 0.02
