"""robots.self_distance: self-collision distances and Jacobian rows, checked against coal and
Pinocchio directly (finite differences of coal's distance; ``pin.computeDistances``)."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from robots.configuration import Configuration
from robots.self_distance import self_distances, self_pairs

H = 1e-6


def _coal_distance(robot, q, virtual, a, b):
    """coal's signed distance of the named pair at ``q``, placed by Pinocchio (the reference)."""
    import coal
    import pinocchio as pin

    model = robot.virtual_model if virtual else robot.model
    gm = robot.virtual_collision_model if virtual else robot.collision_model
    data, gdata = model.createData(), pin.GeometryData(gm)
    pin.updateGeometryPlacements(model, data, gm, gdata, q)
    ia, ib = gm.getGeometryId(a), gm.getGeometryId(b)
    req = coal.DistanceRequest()
    req.gjk_tolerance = req.epa_tolerance = 1e-10
    req.gjk_max_iterations = req.epa_max_iterations = 1000
    Ma, Mb = gdata.oMg[ia], gdata.oMg[ib]
    return coal.distance(
        gm.geometryObjects[ia].geometry, coal.Transform3s(Ma.rotation, Ma.translation),
        gm.geometryObjects[ib].geometry, coal.Transform3s(Mb.rotation, Mb.translation),
        req, coal.DistanceResult(),
    )  # fmt: skip


@pytest.mark.parametrize("name", ["kuka_barrett", "panda_allegro"])
@pytest.mark.parametrize("virtual", [False, True])
def test_jacobian_row_matches_finite_differences(name, virtual):
    robot = robots.load(name)
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(2):
        q = robot.random_configuration(rng)
        if virtual:
            q = robot.to_virtual(q, float(rng.uniform(-0.5, 0.5)))
        c = Configuration(robot, q, virtual=virtual)
        ds = [
            d for d in self_distances(c) if d.distance > 2e-3 and np.linalg.norm(d.jacobian) > 0.05
        ]
        for d in ds[:: max(1, len(ds) // 4)][:4]:
            fd = np.zeros(c.nv)
            for j in range(c.nv):
                e = np.zeros(c.nv)
                e[j] = H
                hi = _coal_distance(robot, q + e, virtual, d.geometry_a, d.geometry_b)
                lo = _coal_distance(robot, q - e, virtual, d.geometry_a, d.geometry_b)
                fd[j] = (hi - lo) / (2 * H)
            np.testing.assert_allclose(d.jacobian, fd, atol=5e-5)
            # the witness points and normal reproduce the distance: d = n^T (b - a)
            assert d.normal @ (d.point_b - d.point_a) == pytest.approx(d.distance, abs=1e-8)
            checked += 1
    assert checked >= 4


@pytest.mark.parametrize("name", ["kuka_barrett", "panda_allegro"])
def test_distances_match_pinocchio_and_broad_phase_keeps_near_pairs(name):
    import pinocchio as pin

    robot = robots.load(name)
    gm = robot.collision_model
    q = robot.random_configuration(np.random.default_rng(5))
    c = Configuration(robot, q)
    ds = self_distances(c)
    assert [(d.geometry_a, d.geometry_b) for d in ds] == self_pairs(c)
    assert len(ds) == len(gm.collisionPairs)
    data, gdata = robot.model.createData(), pin.GeometryData(gm)
    pin.computeDistances(robot.model, data, gm, gdata, q)
    ref = {}
    for k, cp in enumerate(gm.collisionPairs):
        names = (gm.geometryObjects[cp.first].name, gm.geometryObjects[cp.second].name)
        ref[names] = gdata.distanceResults[k].min_distance
    for d in ds:
        assert d.distance == pytest.approx(ref[(d.geometry_a, d.geometry_b)], abs=1e-5)
    near = {(d.geometry_a, d.geometry_b) for d in self_distances(c, 0.03)}
    assert near == {(d.geometry_a, d.geometry_b) for d in ds if d.distance <= 0.03}


def test_virtual_model_has_the_physical_pairs():
    robot = robots.load("kuka_barrett")
    c = Configuration(robot, robot.q_home)
    cv = Configuration(robot, robot.to_virtual(robot.q_home, 0.0), virtual=True)
    assert self_pairs(cv) == self_pairs(c)
    dp = [d.distance for d in self_distances(c)]
    dv = [d.distance for d in self_distances(cv)]
    np.testing.assert_allclose(dv, dp, atol=1e-9)  # virtual angle 0: the same placements


def test_distances_only_match_the_full_rows():
    """jacobians=False: the same pairs, distances, witnesses and normals as with the Jacobian
    rows (random panda_allegro configurations, with and without the broad phase), and empty
    rows; the Environment's option likewise."""
    from robots.environment import Environment

    robot = robots.load("panda_allegro")
    rng = np.random.default_rng(5)
    env = Environment()
    for _ in range(3):
        c = Configuration(robot, robot.random_configuration(rng))
        for cut in (np.inf, 0.01):
            full = self_distances(c, cut)
            bare = self_distances(c, cut, jacobians=False)
            assert [(e.geometry_a, e.geometry_b, e.distance) for e in bare] == [
                (e.geometry_a, e.geometry_b, e.distance) for e in full
            ]
            for a, b in zip(bare, full):
                assert np.array_equal(a.normal, b.normal) and a.jacobian.size == 0
            envf = env.distances(c, cut, include_pads=True)
            envb = env.distances(c, cut, include_pads=True, jacobians=False)
            assert [(d.geometry, d.distance) for d in envb] == [
                (d.geometry, d.distance) for d in envf
            ]
            assert all(d.jacobian.size == 0 for d in envb)
