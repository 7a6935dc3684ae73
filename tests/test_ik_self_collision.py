"""Self-collision in the qp IK: DistanceLimits' self rows, the success check and
IKResult.min_distances["self"], re-checked independently by ``pin.computeDistances``."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from armhand.ik.evaluate import fk_targets
from armhand.ik.limits import DistanceLimits
from armhand.ik.solve import solve_ik
from robots.configuration import Configuration
from robots.environment import Environment

D_MIN = 0.005


@pytest.fixture(scope="module")
def kuka():
    return robots.load("kuka_barrett")


def _pin_self_distances(robot, q):
    """Every active self pair's distance at ``q`` by Pinocchio + coal (the reference)."""
    import pinocchio as pin

    gm = robot.collision_model
    data, gdata = robot.model.createData(), pin.GeometryData(gm)
    pin.computeDistances(robot.model, data, gm, gdata, robot.check_q(q))
    return np.array([r.min_distance for r in gdata.distanceResults])


def test_distance_limits_self_rows_fixed_count_and_min_distance(kuka):
    env = Environment()
    with_self = DistanceLimits(env, D_MIN, 0.002, 0.05, self_collision=True)
    without = DistanceLimits(env, D_MIN, 0.002, 0.05)
    n_self = len(kuka.collision_model.collisionPairs)
    rng = np.random.default_rng(2)
    for _ in range(3):
        c = Configuration(kuka, kuka.random_configuration(rng))
        rows = with_self.rows(c)
        assert with_self.n_rows(c) == without.n_rows(c) + n_self == rows.C.shape[0]
        ref = _pin_self_distances(kuka, c.q)
        self_rows = slice(without.n_rows(c), None)
        active = rows.active[self_rows]
        # exactly the pairs within the activation distance constrain (1e-5: pinocchio's GJK)
        assert np.all(ref[active] <= 0.05 + 1e-5) and np.all(ref[~active] >= 0.05 - 1e-5)
        np.testing.assert_allclose(rows.distances[self_rows][active], ref[active], atol=1e-5)
        assert with_self.min_distances(c)["self"] == pytest.approx(ref.min(), abs=1e-5)
        assert (
            with_self.satisfied(c) == (ref.min() >= D_MIN and without.satisfied(c))
            or abs(ref.min() - D_MIN) < 1e-5
        )


def test_unconstrained_solve_self_collides_constrained_does_not_or_fails(kuka):
    target = fk_targets(kuka, 12, 7)[1]  # its FK configuration's fingers nearly touch
    free = solve_ik(kuka, target, max_restarts=0)
    assert free.success  # no environment: nothing checks the robot against itself
    assert _pin_self_distances(kuka, free.q).min() < D_MIN
    env = Environment(table=None)  # no obstacle: only the robot's own pairs
    rows = solve_ik(kuka, target, environment=env, max_restarts=0, d_min=D_MIN,
                    options={"self_collision": True})  # fmt: skip
    ref = _pin_self_distances(kuka, rows.q).min()
    assert rows.min_distances["self"] == pytest.approx(ref, abs=1e-5)
    # from the home start (>= d_min) the rows keep every pair >= d_min throughout
    assert ref >= D_MIN - 1e-4
    checked = solve_ik(kuka, target, environment=env, d_min=D_MIN, time_budget_s=0.5)
    for r in (rows, checked):
        ref = _pin_self_distances(kuka, r.q).min()
        assert r.success == (r.status == "converged")
        if r.success:
            assert ref >= D_MIN - 1e-5
        else:
            assert r.status != "converged"
        if ref < D_MIN - 1e-5:
            assert not r.success


@pytest.mark.parametrize("self_collision", [False, True])
def test_successful_solves_keep_every_self_pair_apart(kuka, self_collision):
    env = Environment()
    solved = 0
    for target in fk_targets(kuka, 6, 12345):
        r = solve_ik(kuka, target, environment=env, d_min=D_MIN,
                     options={"self_collision": self_collision})  # fmt: skip
        assert "self" in r.min_distances
        if r.success:
            solved += 1
            assert _pin_self_distances(kuka, r.q).min() >= D_MIN - 1e-5
    assert solved >= 1
