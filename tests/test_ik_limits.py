"""armhand.ik.limits: step bounds keep q + dq inside every limit (brute force over the box's
corners and random points), distance rows are the first-order distances (checked by coal after
small steps) with a fixed row count."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robots
from armhand.core.objects import ObjectModel
from armhand.ik.limits import DistanceLimits, JointLimits
from robots.configuration import Configuration
from robots.environment import Environment, Obstacle, Table


@pytest.fixture(scope="module", params=["kuka_barrett", "panda_allegro"])
def robot(request):
    return robots.load(request.param)


@settings(max_examples=20)
@given(seed=st.integers(0, 10_000), virtual=st.booleans(), outside=st.booleans())
def test_step_bounds_keep_q_within_the_limits(robot, seed, virtual, outside):
    rng = np.random.default_rng(seed)
    c = Configuration(robot, robot.to_virtual(robot.q_home) if virtual else robot.q_home, virtual)
    lo, hi = np.asarray(c.model.lowerPositionLimit), np.asarray(c.model.upperPositionLimit)
    q = rng.uniform(lo, hi)
    if outside:  # a start a little outside its limits is pulled back, never pushed further
        q[0] = hi[0] + 0.5
    c.update(q)
    limits = JointLimits(max_step=0.2)
    lower, upper = limits.bounds(c)
    assert np.all(lower <= upper) and np.all(np.abs(lower) <= 0.2) and np.all(upper <= 0.2)
    for dq in [lower, upper, rng.uniform(lower, upper)]:
        x = q + dq
        inside = (x >= lo - 1e-12) & (x <= hi + 1e-12)
        if outside:
            assert x[0] < q[0] and np.all(inside[1:])
        else:
            assert np.all(inside)
    # the bounds are tight: each side is a limit or the cap
    touching = np.isclose(q + upper, hi) | np.isclose(upper, 0.2)
    assert np.all(touching[1:] if outside else touching)


def _box(name, centre, half):
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return ObjectModel(name, centre + half * corners)


def test_distance_rows_are_first_order_distances(robot):
    """Two-sided against a sphere (smooth distances); one-sided against a box, where a flat
    face parallel to a link's face makes the distance a minimum of smooth functions, which its
    linearisation at one witness point can only overestimate: d(q + dq) <= d + J_d dq + O(dq^2).
    """
    import coal

    c = Configuration(robot, robot.q_home)
    palm = c.palm_pose[:3, 3]
    ball_pose = np.eye(4)
    ball_pose[:3, 3] = palm + [0.0, 0.05, -0.10]
    env = Environment(
        Table(height=0.0),
        [Obstacle.from_object(_box("box", palm + [0, 0, -0.12], 0.04)),
         Obstacle("ball", coal.Sphere(0.04), ball_pose)],
    )  # fmt: skip
    limits = DistanceLimits(env, d_min=0.005, margin=0.0, activation_distance=0.2,
                            contact_margin=0.0004)  # fmt: skip
    rows = limits.rows(c)
    m = limits.n_rows(c)
    assert rows.C.shape == (m, c.nv) and m == len(env.distances(c))
    # inactive rows are -inf and zero; active ones carry d_min - d
    far = rows.distances > 0.2
    assert np.all(np.isneginf(rows.lower[~rows.active])) and np.all(rows.C[~rows.active] == 0)
    assert not np.any(rows.active & far)
    act = rows.active
    assert act.sum() > 3
    # a fingertip link's body against an object is held to contact_d_min (-1 mm), its row
    # contact_margin above it; the rest to d_min, their rows margin (here 0) above it
    bounds = np.full(m, 0.005)
    for d in env.distances(c):
        if d.contact_link:
            bounds[limits.keys(c)[(d.geometry, d.obstacle)]] = -0.001 + 0.0004
            assert d.obstacle != "table" and d.geometry not in robot.fingertip_geometries
    assert np.sum(act & (bounds < 0)) > 0  # some contact rows are active
    np.testing.assert_allclose(rows.lower[act], bounds[act] - rows.distances[act])
    rng = np.random.default_rng(0)
    keys = limits.keys(c)
    for scale in (1e-3, 1e-4):
        dq = rng.normal(size=c.nv) * scale
        after = {(d.geometry, d.obstacle): d.distance for d in env.distances(
            Configuration(robot, c.q + dq))}  # fmt: skip
        for key, k in keys.items():
            if act[k]:
                predicted = rows.distances[k] + rows.C[k] @ dq
                if key[1] == "ball":
                    assert after[key] == pytest.approx(predicted, abs=50 * scale**2)
                else:
                    assert after[key] <= predicted + 50 * scale**2
    # the row count does not change with the configuration
    c2 = Configuration(robot, robot.random_configuration(rng))
    assert limits.rows(c2).C.shape == (m, c.nv)
    cv = Configuration(robot, robot.to_virtual(robot.q_home), virtual=True)
    assert limits.rows(cv).C.shape == (m, c.nv + 1)
    md = limits.min_distances(c)
    assert set(md) == {"table", "box", "ball"}
    assert md["box"] == pytest.approx(min(d.distance for d in env.distances(c)
                                          if d.obstacle == "box"))  # fmt: skip


def test_arm_pairs_are_the_self_pairs_no_finger_joint_moves(robot):
    """Independent of arm_pairs: a pair qualifies iff moving every finger joint (the
    non-arm columns) leaves its two bodies' relative pose unchanged."""
    from armhand.ik.limits import arm_pairs
    from robots.self_distance import self_pairs

    c = Configuration(robot, robot.q_home)
    rng = np.random.default_rng(1)
    q2 = robot.q_home.copy()
    hand = [k for k in range(robot.nq) if k not in set(c.arm_columns)]
    q2[hand] = robot.lower[hand] + rng.random(len(hand)) * (robot.upper[hand] - robot.lower[hand])
    c2 = Configuration(robot, q2)
    names = [str(o.name) for o in robot.collision_model.geometryObjects]
    T1, T2 = c.geometry_transforms, c2.geometry_transforms

    def rigid(a: str, b: str) -> bool:
        ia, ib = names.index(a), names.index(b)
        rel1 = np.linalg.inv(T1[ia]) @ T1[ib]
        rel2 = np.linalg.inv(T2[ia]) @ T2[ib]
        return bool(np.allclose(rel1, rel2, atol=1e-9))

    expected = [p for p in self_pairs(c) if rigid(*p)]
    assert arm_pairs(c) == expected and expected
    # the wrist's: those of them that the last arm joint alone moves apart
    q3 = robot.q_home.copy()
    q3[max(c.arm_columns)] += 0.7
    T3 = Configuration(robot, q3).geometry_transforms

    def turned(a: str, b: str) -> bool:
        ia, ib = names.index(a), names.index(b)
        rel1 = np.linalg.inv(T1[ia]) @ T1[ib]
        return not np.allclose(rel1, np.linalg.inv(T3[ia]) @ T3[ib], atol=1e-9)

    wrist = [p for p in expected if turned(*p)]
    assert arm_pairs(c, wrist=True) == wrist and 0 < len(wrist) < len(expected)
    if robot.name == "kuka_barrett":
        assert ("link_a5_0", "palm_0") in wrist  # the wrist folding onto the palm


def test_arm_rows_are_rows_only_for_the_arm_pairs(robot):
    from armhand.core.errors import InputError
    from armhand.ik.limits import SELF, arm_pairs, finger_pairs

    c = Configuration(robot, robot.q_home)
    env = Environment(Table(height=0.0))
    keys = DistanceLimits(env, self_collision="arm").keys(c)
    selfs = sorted(k for k in keys if k[1].startswith(SELF))
    assert selfs == sorted((a, SELF + b) for a, b in arm_pairs(c))
    every = DistanceLimits(env, self_collision=True).keys(c)
    assert len([k for k in every if k[1].startswith(SELF)]) > len(selfs)
    wrist = DistanceLimits(env, self_collision="wrist").keys(c)
    assert sorted(k for k in wrist if k[1].startswith(SELF)) == sorted(
        (a, SELF + b) for a, b in arm_pairs(c, wrist=True)
    )
    fingers = DistanceLimits(env, self_collision="fingers").keys(c)
    assert sorted(k for k in fingers if k[1].startswith(SELF)) == sorted(
        (a, SELF + b) for a, b in finger_pairs(c)
    )
    with pytest.raises(InputError, match="self_collision"):
        DistanceLimits(env, self_collision="hand")


def test_finger_pairs_are_the_self_pairs_two_fingers_move_apart(robot):
    """Independent of finger_pairs: a pair qualifies iff one finger's own joints (those no
    other finger shares; the thumb's left out) alone move one of its bodies relative to the
    palm, another finger's the other, and neither moves both."""
    from armhand.ik.limits import finger_pairs
    from robots.self_distance import self_pairs

    c = Configuration(robot, robot.q_home)
    names = [str(o.name) for o in robot.collision_model.geometryObjects]
    palm = names.index(next(n for n in names if n.startswith("palm")))
    T0 = c.geometry_transforms
    moved: list[set[str]] = []
    for f in robot.fingers[1:]:
        q = robot.q_home.copy()
        own = [j for j in f.joints if sum(j in g.joints for g in robot.fingers) == 1]
        cols = [robot.joint_names.index(j) for j in own]
        q[cols] = robot.lower[cols] + 0.37 * (robot.upper[cols] - robot.lower[cols])
        T = Configuration(robot, q).geometry_transforms
        rel = lambda T_, i: np.linalg.inv(T_[palm]) @ T_[i]  # noqa: E731
        moved.append({n for i, n in enumerate(names)
                      if not np.allclose(rel(T0, i), rel(T, i), atol=1e-9)})  # fmt: skip

    def on_two(a: str, b: str) -> bool:
        fa = [i for i, m in enumerate(moved) if a in m]
        fb = [i for i, m in enumerate(moved) if b in m]
        return len(fa) == 1 and len(fb) == 1 and fa != fb

    expected = [p for p in self_pairs(c) if on_two(*p)]
    assert finger_pairs(c) == expected and expected
