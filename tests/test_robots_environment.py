"""robots.Environment: coal distances to the table and objects, and their Jacobian rows."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from armhand.core.errors import InputError
from armhand.core.objects import ObjectModel
from robots.configuration import Configuration
from robots.environment import Environment, Obstacle, Table

H = 1e-6


@pytest.fixture(scope="module")
def kuka():
    return robots.load("kuka_barrett")


def _sphere_obstacle(name, centre, radius):
    import coal

    pose = np.eye(4)
    pose[:3, 3] = centre
    return Obstacle(name, coal.Sphere(radius), pose)


def _cube(name, centre, half):
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    faces = np.array(
        [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
         [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    )  # fmt: skip
    return ObjectModel(name, centre + half * corners, faces)


def _index(ds):
    return {(d.geometry, d.obstacle): d for d in ds}


def _environments(kuka):
    palm = kuka.palm_pose(kuka.q_home)[:3, 3]
    return [
        Environment(objects=[_sphere_obstacle("ball", palm + [0.05, 0.0, -0.15], 0.06)]),
        Environment(
            Table(height=0.05, size=(1.5, 1.5, 0.1)),
            [Obstacle.from_object(_cube("cube", palm + [0.0, 0.05, -0.12], 0.04))],
        ),
    ]


@pytest.mark.parametrize("which", [0, 1])
def test_distance_jacobian_rows_match_finite_differences_of_coal(kuka, which):
    env = _environments(kuka)[which]
    rng = np.random.default_rng(11 + which)
    checked = 0
    for _ in range(3):
        q = np.clip(kuka.q_home + rng.normal(scale=0.3, size=kuka.nq), kuka.lower, kuka.upper)
        c = Configuration(kuka, q)
        base = _index(env.distances(c))
        plus, minus = [], []
        for k in range(kuka.nq):
            e = np.zeros(kuka.nq)
            e[k] = H
            plus.append(_index(env.distances(Configuration(kuka, q + e))))
            minus.append(_index(env.distances(Configuration(kuka, q - e))))
        for key, d in base.items():
            fd = np.array([(plus[k][key].distance - minus[k][key].distance) / (2 * H)
                           for k in range(kuka.nq)])  # fmt: skip
            np.testing.assert_allclose(d.jacobian, fd, atol=2e-5, err_msg=str(key))
            checked += 1
    assert checked > 50


def test_pad_to_table_distance_is_the_closed_form(kuka):
    """A spherical pad above a table of height h: d = z_centre - r - h (both table kinds).

    The pad's centre lies r behind the contact point along the inward normal, c = p - r n, so
    z_centre and its Jacobian follow from the contact point's and the normal's.
    """
    from robots.kuka_barrett import FINGERTIP_RADIUS

    r = FINGERTIP_RADIUS

    c = Configuration(kuka, kuka.q_home)
    for table in (Table(height=0.1), Table(height=0.1, size=(3.0, 3.0, 0.2))):
        ds = _index(Environment(table).distances(c))
        for f, pad in enumerate(kuka.fingertip_geometries):
            d = ds[(pad, "table")]
            expected = c.positions[f][2] - r * c.normals[f][2] - r - 0.1
            assert d.distance == pytest.approx(expected, abs=1e-9)
            np.testing.assert_allclose(d.normal, [0.0, 0.0, -1.0], atol=1e-9)
            # dd/dq = dz_centre/dq = dz_tip/dq - r dn_z/dq for a sphere above a plane.
            dz = c.position_jacobians[f][2] - r * c.normal_jacobians[f][2]
            np.testing.assert_allclose(d.jacobian, dz, atol=1e-9)


def test_witnesses_normal_and_distance_agree(kuka):
    rng = np.random.default_rng(2)
    for env in _environments(kuka):
        q = np.clip(kuka.q_home + rng.normal(scale=0.3, size=kuka.nq), kuka.lower, kuka.upper)
        for d in env.distances(Configuration(kuka, q)):
            assert np.linalg.norm(d.normal) == pytest.approx(1.0, abs=1e-9)
            assert d.normal @ (d.point_obstacle - d.point_robot) == pytest.approx(
                d.distance, abs=1e-7
            )


def test_pads_are_excluded_from_objects_but_not_the_table_and_the_base_from_the_table(kuka):
    env = _environments(kuka)[1]
    ds = _index(env.distances(Configuration(kuka, kuka.q_home)))
    for pad in kuka.fingertip_geometries:
        assert (pad, "table") in ds and (pad, "cube") not in ds
    assert ("base_0", "cube") in ds and ("base_0", "table") not in ds
    n_geom = len(kuka.collision_model.geometryObjects)
    assert len(ds) == (n_geom - 1) + (n_geom - len(kuka.fingertip_geometries))


def test_convex_hull_and_mesh_give_the_same_distance_to_a_convex_object(kuka):
    c = Configuration(kuka, kuka.q_home)
    palm = c.palm_pose[:3, 3]
    cube = _cube("cube", palm + [0.0, 0.0, -0.3], 0.05)
    hull = _index(Environment(None, [Obstacle.from_object(cube)]).distances(c))
    mesh = _index(Environment(None, [Obstacle.from_object(cube, convex=False)]).distances(c))
    assert hull.keys() == mesh.keys()
    for key in hull:
        assert hull[key].distance > 0
        assert hull[key].distance == pytest.approx(mesh[key].distance, abs=1e-6)


def test_in_collision_and_object_pose(kuka):
    c = Configuration(kuka, kuka.q_home)
    palm = c.palm_pose
    cube = _cube("cube", np.zeros(3), 0.03)
    at_palm = Environment(None, [Obstacle.from_object(cube, palm)])
    far = np.eye(4)
    far[:3, 3] = [2.0, 2.0, 0.5]
    away = Environment(None, [Obstacle.from_object(cube, far)])
    assert at_palm.in_collision(c)
    assert at_palm.min_distance(c) < 0
    assert not away.in_collision(c)
    assert away.min_distance(c) > 1.0
    assert Environment(None).min_distance(c) == np.inf
    # The home configuration stands clear of the default table (top at z = 0).
    assert not Environment().in_collision(c)


def test_virtual_configuration_distances(kuka):
    env = _environments(kuka)[0]
    c = Configuration(kuka, kuka.to_virtual(kuka.q_home, 0.3), virtual=True)
    phys = _index(env.distances(Configuration(kuka, kuka.q_home)))
    for d in env.distances(c):
        assert d.jacobian.shape == (kuka.nq + 1,)
        assert d.jacobian[c.virtual_column] == 0.0  # no geometry rides on the virtual joint
        assert d.distance == pytest.approx(phys[(d.geometry, d.obstacle)].distance, abs=1e-12)


def test_bad_input_names_the_field():
    with pytest.raises(InputError, match=r"objects\[0\]"):
        Environment(objects=["box"])  # type: ignore[list-item]
    with pytest.raises(InputError, match="pose"):
        Obstacle.from_object(_cube("c", np.zeros(3), 0.1), np.ones((4, 4)))
    with pytest.raises(InputError, match=r"table size\[2\]"):
        Table(size=(1.0, 1.0, 0.0)).to_obstacle()


def test_broad_phase_keeps_exactly_the_pairs_within_max_distance():
    """distances(c, max_distance) with the bounding-sphere broad phase returns the same pairs
    and values as coal on every pair filtered afterwards (random configurations, a table and
    a box near the hand)."""
    from armhand.core.objects import ObjectModel

    robot = robots.load("kuka_barrett")
    rng = np.random.default_rng(8)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    for _ in range(5):
        q = robot.random_configuration(rng)
        c = Configuration(robot, q)
        box = ObjectModel("box", c.positions.mean(axis=0) + 0.03 * corners)
        env = Environment(Table(), [Obstacle.from_object(box)])
        everything = env.distances(c)
        for cut in (0.0, 0.05, 0.2):
            got = {(d.geometry, d.obstacle): d.distance for d in env.distances(c, cut)}
            want = {(d.geometry, d.obstacle): d.distance for d in everything if d.distance <= cut}
            assert got == want


def test_include_pads_adds_exactly_the_pad_object_pairs_measured_by_coal(kuka):
    """include_pads=True: the default pairs plus every pad against every object, each pad's
    distance equal to a direct coal query on the pad's placement (independent of the pair
    tables), and the broad phase keeps the same pairs with a finite max_distance."""
    import coal
    import pinocchio as pin

    env = _environments(kuka)[1]
    c = Configuration(kuka, kuka.q_home)
    base = _index(env.distances(c))
    withpads = _index(env.distances(c, include_pads=True))
    pads = set(kuka.fingertip_geometries)
    assert set(withpads) - set(base) == {(p, "cube") for p in pads}
    for key in base:
        assert withpads[key].distance == base[key].distance
    gm = kuka.collision_model
    gdata = pin.GeometryData(gm)
    pin.updateGeometryPlacements(kuka.model, kuka.model.createData(), gm, gdata, kuka.q_home)
    cube = next(o for o in env.obstacles if o.name == "cube")
    for k, obj in enumerate(gm.geometryObjects):
        if obj.name not in pads:
            continue
        M = gdata.oMg[k]
        d = coal.distance(obj.geometry, coal.Transform3s(M.rotation, M.translation),
                          cube.geometry, coal.Transform3s(cube.pose[:3, :3], cube.pose[:3, 3]),
                          coal.DistanceRequest(), coal.DistanceResult())  # fmt: skip
        assert withpads[(obj.name, "cube")].distance == pytest.approx(d, abs=1e-7)
    cut = max(withpads[(p, "cube")].distance for p in pads) + 1e-6
    near = {k for k, d in withpads.items() if d.distance <= cut}
    assert set(_index(env.distances(c, cut, include_pads=True))) == near
    expected = min(d.distance for d in withpads.values())
    assert env.min_distance(c, include_pads=True) == pytest.approx(expected, abs=1e-12)
    assert env.in_collision(c, margin=expected + 1e-9, include_pads=True)
