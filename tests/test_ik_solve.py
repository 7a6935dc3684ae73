"""armhand.ik.solve_ik with the default ``qp`` method: forward-kinematics targets are reached
within 5 mm / 3 degrees with q inside every limit, the closed-chain phase holds the thumb,
unreachable targets fail with a status, panda_allegro works, and with a table and a box every
robot geometry but the pads stays >= d_min away (re-checked by coal directly)."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from armhand.core.errors import InputError
from armhand.ik import GraspTarget
from armhand.ik.solve import available_methods, solve_ik

TOL_P, TOL_N = 0.005, np.deg2rad(3.0)


@pytest.fixture(scope="module")
def kuka():
    return robots.load("kuka_barrett")


@pytest.fixture(scope="module")
def allegro():
    return robots.load("panda_allegro")


def _fk_targets(robot, n, seed):
    rng = np.random.default_rng(seed)
    return [GraspTarget.from_configuration(robot, robot.random_configuration(rng))
            for _ in range(n)]  # fmt: skip


def _check_solution(robot, target, res):
    """The result's own claims, re-measured from q by forward kinematics."""
    fk = robot.forward_kinematics(res.q)
    pos = np.linalg.norm(fk.positions - target.points, axis=1)
    cosines = np.clip(np.sum(fk.normals * target.normals, axis=1), -1, 1)
    ang = np.arccos(cosines)
    np.testing.assert_allclose(res.position_errors_m, pos, atol=1e-12)
    np.testing.assert_allclose(res.normal_errors_rad, ang, atol=1e-6)
    if res.success:
        assert np.all(pos <= TOL_P) and np.all(ang <= TOL_N + 1e-9)
        assert np.all(res.q >= robot.lower) and np.all(res.q <= robot.upper)


def test_qp_reaches_forward_kinematics_targets(kuka):
    """50 random reachable targets (the Table 4.2 protocol's kind): >= 96 % with restarts."""
    targets = _fk_targets(kuka, 50, seed=2024)
    results = [solve_ik(kuka, t) for t in targets]
    for t, r in zip(targets, results):
        _check_solution(kuka, t, r)
    rate = np.mean([r.success for r in results])
    print(f"qp with restarts: {rate:.0%} of 50 FK targets")
    assert rate >= 0.96
    assert all(r.status == "converged" for r in results if r.success)


def test_qp_from_the_fixed_start_alone(kuka):
    """No restarts: the rate from q_home alone (reported; the thesis' IK-TFCC: 94.5-97.1 %
    without joint limits)."""
    targets = _fk_targets(kuka, 30, seed=7)
    results = [solve_ik(kuka, t, max_restarts=0) for t in targets]
    rate = np.mean([r.success for r in results])
    print(f"qp from q_home alone: {rate:.0%} of 30 FK targets")
    assert rate >= 0.7
    assert all(r.restarts == 0 for r in results)
    for r in results:
        assert r.status in ("converged", "local_minimum", "max_iterations", "max_time")


def test_closed_chain_phase_holds_the_thumb(kuka):
    """Once the thumb is within the hold tolerance (half of the tolerances: where phase 1
    leaves it, or where phase 2's first steps bring it when phase 1 stalled short), every later
    iterate of phase 2 keeps it there, while the other fingers move onto their targets."""
    for t in _fk_targets(kuka, 6, seed=11):
        res = solve_ik(kuka, t, trace=True)
        assert res.success
        phases = {(tr.attempt, tr.name): tr for tr in res.trace}
        last = max(a for a, _ in phases)
        p1, p2 = phases[(last, "thumb_first")], phases[(last, "closed_chain")]
        np.testing.assert_array_equal(p2.configurations[0], p1.configurations[-1])
        assert p2.virtual_angles[0] == 0.0
        inside = []
        for q in p2.configurations:
            fk = kuka.forward_kinematics(q)
            pos = np.linalg.norm(fk.positions[0] - t.points[0])
            ang = np.arccos(np.clip(fk.normals[0] @ t.normals[0], -1, 1))
            inside.append(pos <= 0.5 * TOL_P + 1e-9 and ang <= 0.5 * TOL_N + 1e-6)
        first = inside.index(True)
        assert first <= 2 and all(inside[first:])
        assert len(p2.configurations) > first + 1  # the other fingers did move in phase 2


def test_unreachable_target_fails_with_a_status(kuka):
    t = _fk_targets(kuka, 1, seed=3)[0]
    far = GraspTarget(t.points + [3.0, 0.0, 0.0], t.normals)
    res = solve_ik(kuka, far)
    assert not res.success and res.status == "infeasible" and res.iterations == 0
    assert "reach" in res.reason
    # reachable in distance but not in shape (fingers 0.5 m apart): a failure, not a hang
    apart = GraspTarget(t.points + np.array([[0, 0, 0], [0.5, 0, 0], [0, 0.5, 0]]), t.normals)
    res = solve_ik(kuka, apart, time_budget_s=0.3)
    assert not res.success and res.status in ("max_time", "local_minimum", "max_iterations")


def test_seeded_results_are_bit_identical(kuka):
    """A converged result is a function of the input alone: the same target and seed give the
    same q to the last bit (the box-only steps use no ProxSuite, whose dense solver returns
    results differing in the last bits for identical inputs on fresh objects, measured)."""
    for t in _fk_targets(kuka, 4, seed=5):
        a, b = solve_ik(kuka, t, seed=3), solve_ik(kuka, t, seed=3)
        assert a.success and b.success
        assert a.restarts == b.restarts and a.iterations == b.iterations
        np.testing.assert_array_equal(a.q, b.q)
        assert a.virtual_angle == b.virtual_angle


def test_results_do_not_depend_on_earlier_solves(kuka, allegro):
    """The qp method reuses one configuration pair per robot and thread from solve to solve:
    a solve after others (other targets, another robot) equals, to the last bit, the same
    solve in a fresh thread (fresh configurations)."""
    import threading

    t = _fk_targets(kuka, 1, seed=21)[0]
    for other in _fk_targets(kuka, 2, seed=22):
        solve_ik(kuka, other, seed=1)
    solve_ik(allegro, _fk_targets(allegro, 1, seed=23)[0], max_restarts=0)
    after = solve_ik(kuka, t, seed=3)
    out = {}
    th = threading.Thread(target=lambda: out.setdefault("r", solve_ik(kuka, t, seed=3)))
    th.start()
    th.join()
    fresh = out["r"]
    assert after.iterations == fresh.iterations and after.restarts == fresh.restarts
    np.testing.assert_array_equal(after.q, fresh.q)


def test_panda_allegro_four_fingers(allegro):
    targets = _fk_targets(allegro, 8, seed=1)
    results = [solve_ik(allegro, t, time_budget_s=30.0) for t in targets]  # iteration caps bind
    for t, r in zip(targets, results):
        _check_solution(allegro, t, r)
        assert r.position_errors_m.shape == (4,)
    rate = np.mean([r.success for r in results])
    print(f"panda_allegro qp: {rate:.0%} of 8 FK targets")
    assert rate >= 0.75


def _coal_min_distance(robot, q, obstacle, skip):
    """Smallest distance from every robot collision object (but ``skip``) to ``obstacle``,
    computed with coal directly from Pinocchio's geometry placements."""
    import coal
    import pinocchio as pin

    gm = robot.collision_model
    gd = pin.GeometryData(gm)
    data = robot.model.createData()
    pin.updateGeometryPlacements(robot.model, data, gm, gd, q)
    req = coal.DistanceRequest()
    req.gjk_tolerance = 1e-10
    out = np.inf
    for g, obj in enumerate(gm.geometryObjects):
        if obj.name in skip:
            continue
        M = gd.oMg[g]
        res = coal.DistanceResult()
        d = coal.distance(obj.geometry, coal.Transform3s(M.rotation, M.translation),
                          obstacle.geometry, obstacle._transform, req, res)  # fmt: skip
        out = min(out, d)
    return out


@pytest.mark.slow
def test_environment_distances_hold(kuka):
    """A table and a box beside the grasp: the results keep every geometry but the pads >= d_min
    from the box and every geometry but the base above the table."""
    from armhand.core.objects import ObjectModel
    from robots.environment import Environment, Obstacle, Table

    d_min = 0.01
    rng = np.random.default_rng(4)
    solved = 0
    for _ in range(6):
        q = kuka.random_configuration(rng)
        fk = kuka.forward_kinematics(q)
        if np.min(fk.positions[:, 2]) < 0.15:
            continue
        t = GraspTarget.from_configuration(kuka, q)
        centre = fk.positions.mean(axis=0)
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        box = ObjectModel("box", centre + 0.012 * corners)  # between the fingertips
        env = Environment(Table(height=0.0), [Obstacle.from_object(box)])
        if min(d.distance for d in env.distances(__import__("robots.configuration",
               fromlist=["Configuration"]).Configuration(kuka, q))) < d_min:  # fmt: skip
            continue  # the generating configuration itself would violate d_min
        res = solve_ik(kuka, t, environment=env, d_min=d_min, time_budget_s=30.0)
        if not res.success:
            continue
        solved += 1
        obstacles = {o.name: o for o in env.obstacles}
        pads = set(kuka.fingertip_geometries)
        assert _coal_min_distance(kuka, res.q, obstacles["box"], pads) >= d_min - 1e-9
        base = {g.name for g in kuka.collision_model.geometryObjects if g.parentJoint == 0}
        assert _coal_min_distance(kuka, res.q, obstacles["table"], base) >= d_min - 1e-9
        assert res.min_distances["box"] >= d_min - 1e-9
    assert solved >= 2


def test_bad_input_names_the_field(kuka):
    t = _fk_targets(kuka, 1, seed=0)[0]
    with pytest.raises(InputError, match="method"):
        solve_ik(kuka, t, method="nope")
    with pytest.raises(InputError, match=r"targets\.points: expected 3 contacts"):
        solve_ik(kuka, GraspTarget(t.points[:2], t.normals[:2]))
    with pytest.raises(InputError, match="q0"):
        solve_ik(kuka, t, q0=np.zeros(5))
    with pytest.raises(InputError, match="time_budget_s"):
        solve_ik(kuka, t, time_budget_s=0)
    with pytest.raises(InputError, match="options"):
        solve_ik(kuka, t, options={"bogus": 1})
    with pytest.raises(InputError, match=r"targets\.normals\[0\]"):
        solve_ik(kuka, {"points": t.points.tolist(), "normals": [[0, 0, 0]] * 3})
    assert "qp" in available_methods()


def test_evaluate_statistics_match_the_solves(kuka):
    """armhand.ik.evaluate: the figures are those of the per-target solves it reports, on the
    same forward-kinematics targets as a direct solve_ik loop."""
    from armhand.ik.evaluate import evaluate, fk_targets

    stats = evaluate(kuka, n=4, seed=9, max_restarts=0, keep_results=True)
    targets = fk_targets(kuka, 4, 9)
    assert stats.n == 4 and sum(stats.statuses.values()) == 4
    assert stats.success_rate == np.mean([r.success for r in stats.results])
    assert stats.time_median_s == np.median(stats.times_s)
    assert stats.time_p95_s == np.percentile(stats.times_s, 95)
    assert all(r.restarts == 0 for r in stats.results)
    for t, r in zip(targets, stats.results):
        direct = solve_ik(kuka, t, max_restarts=0)
        np.testing.assert_array_equal(direct.q, r.q)  # same targets, deterministic solves
    with pytest.raises(InputError, match="^n:"):
        evaluate(kuka, n=0)
