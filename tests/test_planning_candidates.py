"""Contact Point Analysis (Alg. 5.2), the VF contact, neighbour grasps (5.4), QT.1-QT.4 and (5.3),
checked against closed forms and brute force."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armhand.core.errors import InputError
from armhand.core.objects import Box, ObjectModel, Sphere
from planning.candidates import (
    _grid_representatives,
    contact_point_analysis,
    major_axis,
    neighbour_grasps,
    normalised_score,
    polygon_area,
    virtual_finger_contact,
)
from planning.qualification import Rejections, qualify, scaled_quality


def test_grid_filter_keeps_one_point_per_occupied_cell() -> None:
    rng = np.random.default_rng(3)
    P = rng.uniform(0, 0.1, size=(500, 3))
    cell = 0.02
    idx = _grid_representatives(P, cell)
    keys = np.floor((P - P.min(axis=0)) / cell).astype(int)
    cells = {tuple(k) for k in keys}
    assert len(idx) == len(cells)
    assert {tuple(keys[i]) for i in idx} == cells
    for i in idx:  # brute force: the kept point is the one nearest its cell's mean
        members = np.flatnonzero((keys == keys[i]).all(axis=1))
        mean = P[members].mean(axis=0)
        d = np.linalg.norm(P[members] - mean, axis=1)
        assert np.isclose(np.linalg.norm(P[i] - mean), d.min())


def test_flatness_is_zero_on_a_face_and_matches_the_sphere_closed_form() -> None:
    box = Box(0.05, 0.05, 0.05).placed(0.6, 0.0)
    cs = contact_point_analysis(box, fingertip_size=0.02, n_surface=6000)
    # the best-ranked candidates of a cube are face points: flat (no edge within r_f)
    assert cs.flatness[0] < 1e-12
    # a sphere: the neighbours within r of cp lie at height R(1 - cos t) above the tangent
    # plane; their mean (area-weighted over the cap) is R - R(1 + cos a)/2 (cos a = 1 - r^2/2R^2)
    R, r = 0.05, 0.02
    sph = contact_point_analysis(
        Sphere(R, segments=128, rings=64), fingertip_size=r, n_surface=40000
    )
    cos_a = 1 - r**2 / (2 * R**2)
    expected = R - R * (1 + cos_a) / 2
    assert np.median(sph.flatness) == pytest.approx(expected, rel=0.08)


def test_scores_follow_5_1_and_are_ranked() -> None:
    cs = contact_point_analysis(Box(0.03, 0.04, 0.08).placed(0.6, 0.1, 0.4))
    recomputed = 2 * normalised_score(cs.flatness) + normalised_score(cs.distance)
    assert np.allclose(np.sort(recomputed)[::-1], cs.scores)
    assert np.all(np.diff(cs.scores) <= 1e-15)
    assert np.allclose(np.linalg.norm(cs.normals, axis=1), 1.0)


@given(st.lists(st.floats(-1e3, 1e3), min_size=1, max_size=30), st.booleans())
def test_normalised_score_is_in_unit_interval_with_best_one(v: list[float], larger: bool) -> None:
    s = normalised_score(v, larger)
    assert np.all((s >= 0) & (s <= 1))
    best = np.argmax(v) if larger else np.argmin(v)
    assert s[best] == 1.0


def test_major_axis_is_the_longest_dimension() -> None:
    cs = contact_point_analysis(Box(0.02, 0.03, 0.09).placed(0.5, 0.0, 0.7))
    assert abs(major_axis(cs.cloud) @ [0, 0, 1]) > 0.999


@settings(deadline=None, max_examples=25)
@given(st.integers(0, 10_000))
def test_virtual_finger_contact_on_a_sphere_is_antipodal(k: int) -> None:
    R = 0.045
    sph = Sphere(R, segments=96, rings=48)
    cs = contact_point_analysis(sph, n_surface=20000)
    i = k % len(cs)
    p, n = virtual_finger_contact(cs, cs.points[i], cs.normals[i])
    # a sphere's inward normal points at the centre: the line leaves at p_i + 2R n_i
    assert np.linalg.norm(p - (cs.points[i] + 2 * R * cs.normals[i])) < 0.012
    assert np.allclose(n, -cs.normals[i])


def test_virtual_finger_contact_rejects_an_outward_normal() -> None:
    cs = contact_point_analysis(Sphere(0.05))
    with pytest.raises(InputError, match="normal"):
        virtual_finger_contact(cs, cs.points[0], -cs.normals[0])


def test_neighbour_grasps_rank_by_5_4_brute_force() -> None:
    cs = contact_point_analysis(Box(0.03, 0.04, 0.06).placed(0.6, 0.0))
    t = 0
    p, _ = virtual_finger_contact(cs, cs.points[t], cs.normals[t])
    tips = np.array([p + [0, 0, 0.02], p - [0, 0, 0.02]])
    grasps = neighbour_grasps(cs, cs.points[t], cs.normals[t], tips, k=5)
    # brute force over the same candidate sets
    obtuse = np.flatnonzero(cs.normals @ cs.normals[t] < 0)
    sets = [obtuse[np.argsort(np.linalg.norm(cs.points[obtuse] - tip, axis=1))[:5]] for tip in tips]
    combos = [c for c in itertools.product(*sets) if len(set(c)) == len(c)]
    assert len(grasps) == len(combos)
    d = [
        np.linalg.norm(np.vstack([cs.points[t], cs.points[list(c)]]).mean(0) - cs.centroid)
        for c in combos
    ]
    a = [polygon_area(np.vstack([cs.points[t], cs.points[list(c)]])) for c in combos]
    tq = {tuple(c): v for c, v in zip(combos, normalised_score(d) + normalised_score(a, True))}
    got = [tq[tuple(g)] for g in grasps]
    assert np.all(np.diff(got) <= 1e-12)
    for g in grasps:
        assert np.all(cs.normals[g] @ cs.normals[t] < 0)


def test_polygon_area_closed_forms() -> None:
    assert polygon_area([[0, 0, 0], [1, 0, 0], [0, 2, 0]]) == pytest.approx(1.0)
    square = [[0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]]
    assert polygon_area(square) == pytest.approx(1.0)


def test_qualification_stops_at_the_first_failing_test_and_counts_it() -> None:
    rej = Rejections()
    # two hard fingers: rank 5 (no torque about their axis): QT.1
    P2 = np.array([[0.04, 0, 0], [-0.04, 0, 0]])
    r = qualify(P2, -P2 / 0.04, np.zeros(3), rejections=rej)
    assert not r.passed and r.failed == "QT.1"
    # three fingers on one side of a sphere: full rank but not force closure: QT.2
    d = np.array([[1, 0.2, 0], [1, -0.2, 0.1], [1, 0, -0.2]], float)
    P3 = 0.04 * d / np.linalg.norm(d, axis=1)[:, None]
    r = qualify(P3, -P3 / 0.04, np.zeros(3), rejections=rej)
    assert not r.passed and r.failed == "QT.2"
    # a good three-finger grasp passes; the thesis' bound is above the exact Q (erratum 1)
    a = np.deg2rad([0, 120, 240])
    P = 0.04 * np.c_[np.cos(a), np.sin(a), np.zeros(3)]
    r = qualify(P, -P / 0.04, np.zeros(3), rejections=rej)
    assert r.passed and r.quality is not None and r.upper_bound is not None
    assert r.upper_bound >= r.quality.q > 0
    # an impossible threshold: QT.3 (the bound) rejects before the exact Q is computed
    r = qualify(P, -P / 0.04, np.zeros(3), t_q=10.0, rejections=rej)
    assert r.failed == "QT.3" and r.quality is None
    r = qualify(P, -P / 0.04, np.zeros(3), t_q=10.0, tests=("QT.1", "QT.2", "QT.4"))
    assert r.failed == "QT.4"
    assert rej.counts == {"QT.1": 1, "QT.2": 1, "QT.3": 1}


def test_scaled_quality_by_hand_and_negative_weights() -> None:
    # (5.3) by hand: errors (0, 10 mm, 20 mm) and (0, 13.25 deg, 0): weights
    # (1 + 1) + (0.5 + 0.5) + (0 + 1) = 4 over 2 * 3 = 6
    q = scaled_quality(0.3, [0, 0.010, 0.020], np.deg2rad([0, 13.25, 0]))
    assert q == pytest.approx(0.3 * 4 / 6)
    # an error above its threshold makes its weight negative (erratum 5)
    assert scaled_quality(1.0, [0.1], [0.0]) == pytest.approx((1 - 5 + 1) / 2)


def test_too_small_an_object_is_a_clear_error() -> None:
    tiny = Sphere(0.005)
    with pytest.raises(InputError, match="too small"):
        contact_point_analysis(tiny)


def test_a_point_cloud_uses_its_own_points() -> None:
    sph = Sphere(0.05)
    P, N = sph.sample(3000, np.random.default_rng(1))
    cloud = ObjectModel("cloud", P, normals=-N)
    cs = contact_point_analysis(cloud)
    assert cs.cloud.shape == (3000, 3)
    assert np.allclose(np.linalg.norm(cs.points, axis=1), 0.05, atol=1e-9)


@pytest.mark.parametrize("name,chirality", [("kuka_barrett", -1.0), ("panda_allegro", 1.0)])
def test_the_hand_row_is_the_hands_own_and_rigid(name: str, chirality: float) -> None:
    import robots
    from planning.initial_grasp import hand_row

    robot = robots.load(name)
    row = hand_row(robot, robot.q_home)
    assert row is not None and row.chirality == chirality
    # the arm moves the hand rigidly: the handedness of (row, palm->fingers, thumb->fingers)
    # is the same at any arm configuration with the fingers as at home
    rng = np.random.default_rng(4)
    arm = [robot.joint_names.index(j) for j in robot.arm_joints]
    for _ in range(5):
        q = robot.q_home.copy()
        q[arm] = robot.random_configuration(rng)[arm]
        P = robot.fingertip_positions(q)
        u = P[1:].mean(axis=0) - robot.palm_pose(q)[:3, 3]
        d = P[1:].mean(axis=0) - P[0]
        assert np.sign((P[-1] - P[1]) @ np.cross(u, d)) == chirality


def test_the_initial_fingers_line_up_the_way_the_hand_row_runs() -> None:
    from planning.initial_grasp import HandRow, initial_targets

    box = Box(0.1, 0.03, 0.05).placed(0.6, 0.0)
    contacts = contact_point_analysis(box, fingertip_size=0.01, seed=0)
    thumb = int(np.argmax(contacts.normals @ [0.0, 1.0, 0.0]))  # pushing along +y
    nt = contacts.normals[thumb]
    for chirality in (1.0, -1.0):
        row = HandRow(chirality, np.array([0.6, 0.0, 0.5]))  # the palm above the box
        init = initial_targets(contacts, thumb, 3, 0.04, row=row)
        assert init is not None
        P = init[0]
        want = row.wanted(P[1:].mean(axis=0), nt)
        assert want is not None and (P[2] - P[1]) @ want > 0
    # a palm straight along the thumb's push: no sense wanted
    assert (
        HandRow(1.0, np.array([0.6, -0.5, 0.05])).wanted(
            np.array([0.6, 0.0, 0.05]), np.array([0.0, 1.0, 0.0])
        )
        is None
    )
