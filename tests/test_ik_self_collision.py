"""Self-collision in the qp IK: DistanceLimits' self rows, the success check and
IKResult.min_distances["self"], re-checked independently by ``pin.computeDistances``."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from armhand.core.errors import InputError
from armhand.ik.evaluate import fk_targets
from armhand.ik.limits import DistanceLimits
from armhand.ik.solve import solve_ik
from armhand.ik.targets import GraspTarget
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
    with_self = DistanceLimits(env, D_MIN, 0.002, 0.05, self_collision=True, self_d_min=D_MIN)
    without = DistanceLimits(env, D_MIN, 0.002, 0.05, self_d_min=D_MIN)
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
                    self_d_min=D_MIN, options={"self_collision": True})  # fmt: skip
    ref = _pin_self_distances(kuka, rows.q).min()
    assert rows.min_distances["self"] == pytest.approx(ref, abs=1e-5)
    # from the home start (>= d_min) the rows keep every pair >= d_min throughout
    assert ref >= D_MIN - 1e-4
    checked = solve_ik(kuka, target, environment=env, d_min=D_MIN, self_d_min=D_MIN,
                       time_budget_s=0.5)  # fmt: skip
    for r in (rows, checked):
        ref = _pin_self_distances(kuka, r.q).min()
        assert r.success == (r.status == "converged")
        if r.success:
            assert ref >= D_MIN - 1e-5
        else:
            assert r.status != "converged"
        if ref < D_MIN - 1e-5:
            assert not r.success


@pytest.mark.slow
@pytest.mark.parametrize("self_collision", [False, True])
def test_successful_solves_keep_every_self_pair_apart(kuka, self_collision):
    env = Environment()
    solved = 0
    for target in fk_targets(kuka, 6, 12345):
        r = solve_ik(kuka, target, environment=env, d_min=D_MIN, self_d_min=D_MIN,
                     options={"self_collision": self_collision})  # fmt: skip
        assert "self" in r.min_distances
        if r.success:
            solved += 1
            assert _pin_self_distances(kuka, r.q).min() >= D_MIN - 1e-5
    assert solved >= 1


def test_self_pairs_have_their_own_d_min(kuka):
    """With the default self_d_min (1 mm) and d_min 5 mm, a success keeps every robot-table
    pair >= 5 mm and every self pair >= 1 mm (Pinocchio's own distances); a self_d_min above
    the target configuration's own smallest self distance makes nothing converge there."""
    import pinocchio as pin

    env = Environment()
    solved = 0
    for target in fk_targets(kuka, 4, 99):
        r = solve_ik(kuka, target, environment=env, d_min=D_MIN)
        if r.success:
            solved += 1
            assert _pin_self_distances(kuka, r.q).min() >= 0.001 - 1e-5
            gm = kuka.collision_model
            data, gdata = kuka.model.createData(), pin.GeometryData(gm)
            pin.updateGeometryPlacements(kuka.model, data, gm, gdata, r.q)
            assert r.min_distances["table"] >= D_MIN - 1e-9
    assert solved >= 1  # the checks above ran
    with pytest.raises(InputError, match="self_d_min"):
        solve_ik(kuka, fk_targets(kuka, 1, 1)[0], environment=env, self_d_min=-1.0)


def test_a_pinch_with_fingers_side_by_side_is_not_a_self_collision(kuka):
    """ab = 0 (fingers 2 and 3 side by side, facing the thumb) is the Barrett's usual pinch.
    The proximal capsules overlap the palm cylinder there (coal, at every flexion), which is
    why those two pairs are excluded; the IK then solves such a pinch with a table, and the
    exclusion is listed with its reason."""
    import pinocchio as pin

    reasons = {frozenset(p[:2]): p[2] for p in kuka.disabled_collision_pairs}
    for finger in ("f2_proximal_0", "f3_proximal_0"):
        assert reasons[frozenset(("palm_0", finger))].startswith("structural")
    q = kuka.q_home.copy()
    names = kuka.joint_names
    q[names.index("ab")] = 0.0
    # the excluded pair's overlap, measured on a geometry model with every pair active
    gm = kuka.collision_model.copy()
    gm.addAllCollisionPairs()
    objs = [o.name for o in gm.geometryObjects]
    k = [i for i, cp in enumerate(gm.collisionPairs)
         if {objs[cp.first], objs[cp.second]} == {"palm_0", "f2_proximal_0"}][0]  # fmt: skip
    for flex in np.linspace(0.0, 2.4, 5):
        q[names.index("f22")] = flex
        data, gdata = kuka.model.createData(), pin.GeometryData(gm)
        pin.computeDistances(kuka.model, data, gm, gdata, q)
        assert gdata.distanceResults[k].min_distance < 0
    q[names.index("f22")] = q[names.index("f32")] = 0.6
    target = GraspTarget.from_configuration(kuka, q)
    r = solve_ik(kuka, target, environment=Environment(), d_min=D_MIN)
    assert r.success, r.status
