"""planning.approach: the pre-grasp and the approach path (issue 12, item 5).

The scene: KUKA-Barrett over a table, a small ball between its closed fingertips (the grasp is
a configuration and its forward-kinematics contacts, the ball touching the nearest pad) and a
wall between the start (the arm turned aside) and the grasp, so that the straight joint line
collides. The path is re-checked here by coal and Pinocchio directly (fresh geometry data and
queries, not robots.Environment) on an interpolation twice as fine as the plan's.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robots
from armhand.core.errors import InputError
from planning.approach import ApproachResult, bisection_order, interpolate_path, plan_approach
from robots.configuration import Configuration
from robots.environment import Environment, Obstacle, Table

RES = 0.02
CLEARANCE = 0.005


def _pose(t):
    T = np.eye(4)
    T[:3, 3] = t
    return T


@pytest.fixture(scope="module")
def scene():
    robot = robots.load("kuka_barrett")
    q_grasp = robot.q_home.copy()
    q_grasp[7:14] = [1.6, 0.7, 0.6, 1.6, 0.7, 1.6, 0.7]  # fingers closed round a small ball
    c = Configuration(robot, q_grasp)
    points, normals = c.positions.copy(), c.normals.copy()
    centre = points.mean(axis=0)
    probe = Environment(None, [Obstacle("probe", coal.Sphere(1e-4), _pose(centre))])
    pads = [d for d in probe.distances(c, include_pads=True)
            if d.geometry in robot.fingertip_geometries]  # fmt: skip
    radius = 1e-4 + min(d.distance for d in pads)  # the ball touches the nearest pad
    ball = Obstacle("ball", coal.Sphere(radius), _pose(centre))
    wall = Obstacle("wall", coal.Box(0.3, 0.04, 0.5), _pose([0.45, -0.35, 0.25]))
    env = Environment(Table(), [ball, wall])
    q_start = robot.q_home.copy()
    q_start[0] = -1.3
    return robot, env, q_start, q_grasp, points, normals


@pytest.fixture(scope="module")
def planned(scene):
    robot, env, q_start, q_grasp, points, normals = scene
    res = plan_approach(robot, env, q_start, q_grasp, points, normals, resolution_rad=RES,
                        d_min=CLEARANCE, time_budget_s=10.0, seed=0)  # fmt: skip
    print(f"approach: {res.status}, {res.path.shape[0]} states, {res.n_states_checked} checked,"
          f" times {res.time_s}, min distances {res.min_distances}")  # fmt: skip
    return res


def _direct_distances(robot, env, q, pads_on_objects):
    """Per (geometry, obstacle) and per self pair, coal distances from fresh Pinocchio data."""
    gm = robot.collision_model
    data, gdata = robot.model.createData(), pin.GeometryData(gm)
    pin.forwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, gm, gdata)
    pads = set(robot.fingertip_geometries)
    out = {}
    for k, obj in enumerate(gm.geometryObjects):
        M = gdata.oMg[k]
        for ob in env.obstacles:
            if ob.is_table and obj.parentJoint == 0:
                continue  # the base stands on the table
            if not ob.is_table and obj.name in pads and not pads_on_objects:
                continue
            d = coal.distance(obj.geometry, coal.Transform3s(M.rotation, M.translation),
                              ob.geometry, coal.Transform3s(ob.pose[:3, :3], ob.pose[:3, 3]),
                              coal.DistanceRequest(), coal.DistanceResult())  # fmt: skip
            out[(obj.name, ob.name)] = float(d)
    pin.computeDistances(gm, gdata)
    for cp, r in zip(gm.collisionPairs, gdata.distanceResults):
        out[(gm.geometryObjects[cp.first].name, gm.geometryObjects[cp.second].name)] = float(
            r.min_distance
        )
    return out


def test_the_path_is_collision_free_on_a_finer_interpolation(scene, planned):
    """Every state of the path keeps every robot geometry >= clearance from the table, the
    wall and the ball (pads included up to the pre-grasp, pads allowed on the ball after it)
    and every self pair >= the IK's 5 mm; the states halfway between consecutive ones (half
    the resolution), never checked by the planner, are collision-free (distance > 0)."""
    robot, env, *_ = scene
    res = planned
    assert res.success and res.status == "converged" and res.reason == ""
    path = res.path
    lowest_between = np.inf
    for k in range(path.shape[0]):
        pads = k <= res.pregrasp_index
        own = _direct_distances(robot, env, path[k], pads)
        assert min(own.values()) >= CLEARANCE - 1e-9, k
        if k + 1 < path.shape[0]:
            mid = 0.5 * (path[k] + path[k + 1])
            between = _direct_distances(robot, env, mid, k + 1 <= res.pregrasp_index)
            lowest_between = min(lowest_between, min(between.values()))
    print(f"finer interpolation: smallest distance {lowest_between * 1e3:.2f} mm")
    assert lowest_between > 0.0
    assert res.min_distance >= CLEARANCE - 1e-9


def test_the_wall_blocks_the_straight_segment_so_the_path_bends(scene, planned):
    robot, env, q_start, *_ = scene
    k = planned.pregrasp_index
    straight = interpolate_path(np.stack([q_start, planned.q_pregrasp]), RES)
    assert planned.path[: k + 1].shape != straight.shape or not np.array_equal(
        planned.path[: k + 1], straight
    )
    blocked = [_direct_distances(robot, env, q, True) for q in straight]
    assert min(min(d.values()) for d in blocked) < CLEARANCE


def test_without_the_wall_the_path_is_the_straight_segment(scene):
    """Where the straight joint segment to the pre-grasp is clear, it is the path (no search),
    and it is clear on a finer interpolation too (independent coal distances)."""
    robot, env, q_start, q_grasp, points, normals = scene
    open_env = Environment(Table(), [o for o in env.obstacles if o.name == "ball"])
    res = plan_approach(robot, open_env, q_start, q_grasp, points, normals, resolution_rad=RES,
                        d_min=CLEARANCE, time_budget_s=10.0, seed=0)  # fmt: skip
    assert res.success, res.reason
    k = res.pregrasp_index
    straight = interpolate_path(np.stack([q_start, res.q_pregrasp]), RES)
    np.testing.assert_array_equal(res.path[: k + 1], straight)
    assert res.phases["plan"] == 0.0
    for a, b in zip(res.path[:k], res.path[1 : k + 1]):
        mid = _direct_distances(robot, open_env, 0.5 * (a + b), True)
        assert min(mid.values()) > 0.0


@given(st.integers(0, 300))
def test_bisection_order_visits_every_state_once_ends_and_middle_first(n):
    order = bisection_order(n)
    assert sorted(order) == list(range(n))
    if n >= 3:
        assert order[:3] == [0, n - 1, (n - 1) // 2]
    # after the first 2 + 2^j - 1 checks no gap between checked states exceeds ~n / 2^j
    for j in range(1, 6):
        seen = sorted(order[: min(n, 2 + 2**j - 1)])
        if n > 2 and len(seen) < n:
            assert max(np.diff(seen)) <= (n - 1) / 2**j + 1


def test_ends_steps_and_pregrasp(scene, planned):
    """path[0] is q_start, the last is q_grasp, path[pregrasp_index] is q_pregrasp; consecutive
    states differ by at most the resolution in every joint; the pre-grasp's fingertips (by
    forward kinematics) are within the IK's 5 mm of p_i - d n_i and its pads clear the ball."""
    robot, env, q_start, q_grasp, points, normals = scene
    res = planned
    assert np.array_equal(res.path[0], q_start) and np.array_equal(res.path[-1], q_grasp)
    assert np.array_equal(res.path[res.pregrasp_index], res.q_pregrasp)
    assert res.path.shape[1] == robot.nq
    assert np.max(np.abs(np.diff(res.path, axis=0))) <= RES + 1e-12
    assert np.all(res.path >= robot.lower) and np.all(res.path <= robot.upper)
    fk = robot.forward_kinematics(res.q_pregrasp)
    back = -normals.copy()
    back[:, 2] = np.maximum(back[:, 2], 0.0)  # backing off never heads down into the table
    back /= np.linalg.norm(back, axis=1, keepdims=True)
    if res.pregrasp_kind == "ik":
        target = points + res.pregrasp_distance * back
        assert np.all(np.linalg.norm(fk.positions - target, axis=1) <= 0.005 + 1e-9)
    elif res.pregrasp_kind == "opened":  # the arm still, each fingertip moved back
        np.testing.assert_allclose(res.q_pregrasp[:7], q_grasp[:7], atol=1e-9)
        moved = np.sum((fk.positions - robot.fingertip_positions(q_grasp)) * back, axis=1)
        assert np.all(moved > 0.0), moved
    else:  # the preshape: the arm at the grasp, the hand as at home
        assert res.pregrasp_kind == "preshape"
        np.testing.assert_allclose(res.q_pregrasp[7:], robot.q_home[7:], atol=1e-9)
    d = _direct_distances(robot, env, res.q_pregrasp, pads_on_objects=True)
    assert min(d[(p, "ball")] for p in robot.fingertip_geometries) >= CLEARANCE - 1e-9
    if res.pregrasp_kind != "preshape":
        assert res.pregrasp_distance == pytest.approx(0.03)


def test_the_same_seed_gives_the_same_path(scene, planned):
    """The same inputs and seed: the same path to the last bit, three times in one process
    (the pre-grasp IK's last bits vary between identical solves, ProxSuite, so the pre-grasp
    is rounded to a 1e-10 rad grid); with the same pre-grasp, OMPL's own path is bit-identical
    for a seed, and another seed gives another path."""
    from planning.approach import _rrt_connect

    robot, env, q_start, q_grasp, points, normals = scene
    for _ in range(2):
        again = plan_approach(robot, env, q_start, q_grasp, points, normals, resolution_rad=RES,
                              d_min=CLEARANCE, time_budget_s=10.0, seed=0)  # fmt: skip
        assert again.success
        assert np.array_equal(again.q_pregrasp, planned.q_pregrasp)
        assert np.array_equal(again.path, planned.path)
    c = Configuration(robot, q_start)

    def free(q):
        from planning.approach import check_state

        return check_state(robot, env, c, q, CLEARANCE, 0.005, True).valid

    def plan(seed):
        times = {"plan": 0.0, "simplify": 0.0}
        out = _rrt_connect(robot.lower, robot.upper, free, q_start, planned.q_pregrasp, RES,
                           seed, __import__("time").perf_counter() + 10.0, times)  # fmt: skip
        assert out is not None
        return out

    first = plan(0)
    assert np.array_equal(plan(0), first)
    other = plan(1)
    assert other.shape != first.shape or not np.array_equal(other, first)


def test_a_start_in_collision_fails_with_a_reason(scene):
    robot, env, _, q_grasp, points, normals = scene
    wall = next(o for o in env.obstacles if o.name == "wall")
    c = Configuration(robot, robot.q_home)
    inside = Environment(Table(), [Obstacle("wall", wall.geometry, _pose(c.palm_pose[:3, 3]))])
    res = plan_approach(robot, inside, robot.q_home, q_grasp, points, normals, seed=0)
    assert not res.success and res.status == "infeasible"
    assert "q_start" in res.reason and "wall" in res.reason
    assert res.path.shape == (0, robot.nq) and res.q_pregrasp is None


def test_an_enclosed_goal_fails_with_a_reason(scene):
    """A closed box round the ball and the hand: the grasp itself collides (infeasible)."""
    robot, env, q_start, q_grasp, points, normals = scene
    centre = points.mean(axis=0)
    box = Obstacle("crate", coal.Box(0.5, 0.5, 0.5), _pose(centre))
    res = plan_approach(robot, Environment(Table(), [*env.obstacles[1:], box]), q_start, q_grasp,
                        points, normals, seed=0)  # fmt: skip
    assert not res.success and res.status == "infeasible"
    assert "q_grasp" in res.reason and "crate" in res.reason


def test_an_unreachable_pregrasp_fails_with_every_try_named(scene):
    """Contacts 1 m away from the grasp's: no pre-grasp at any d (the IK fails each)."""
    robot, env, q_start, q_grasp, points, normals = scene
    res = plan_approach(robot, env, q_start, q_grasp, points + [1.0, 0.0, 0.0], normals,
                        time_budget_s=1.0, seed=0)  # fmt: skip
    assert not res.success and res.status in ("infeasible", "max_time")
    assert "d = 30.0 mm" in res.reason


def test_a_spent_budget_stops_with_max_time(scene):
    robot, env, q_start, q_grasp, points, normals = scene
    res = plan_approach(robot, env, q_start, q_grasp, points, normals, time_budget_s=1e-3)
    assert not res.success and res.status == "max_time" and res.reason
    assert isinstance(res, ApproachResult)


def test_bad_input_names_the_field(scene):
    robot, env, q_start, q_grasp, points, normals = scene
    args = dict(robot=robot, environment=env, q_start=q_start, q_grasp=q_grasp, points=points,
                normals=normals)  # fmt: skip
    bad = {
        "q_start": np.zeros(5),
        "q_grasp": np.where(np.arange(robot.nq) == 3, np.nan, q_grasp),
        "points": points[:2],
        "normals": 2 * normals,
    }
    for name, value in bad.items():
        with pytest.raises(InputError, match=name):
            plan_approach(**{**args, name: value})
    for name in ("resolution_rad", "time_budget_s", "pregrasp_distance"):
        with pytest.raises(InputError, match=name):
            plan_approach(**args, **{name: 0.0})
    with pytest.raises(InputError, match="d_min"):
        plan_approach(**args, d_min=np.nan)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.lists(st.floats(-3, 3), min_size=3, max_size=3), min_size=1, max_size=6),
    st.floats(0.01, 1.0),
)
def test_interpolation_keeps_the_waypoints_within_the_resolution(waypoints, res):
    """Waypoints kept in order, every joint step <= res, and each segment split into the
    fewest equal steps that achieve it (ceil of its largest joint change over res)."""
    W = np.array(waypoints)
    out = interpolate_path(W, res)
    assert np.max(np.abs(np.diff(out, axis=0)), initial=0.0) <= res * (1 + 1e-9)
    idx = 0
    for a, b in zip(W[:-1], W[1:]):
        k = max(1, int(np.ceil(np.max(np.abs(b - a)) / res - 1e-12)))
        assert np.array_equal(out[idx], a)
        idx += k
        assert np.array_equal(out[idx], b)
    assert out.shape[0] == idx + 1


@pytest.mark.slow
def test_panda_allegro_plans_round_a_wall():
    """The second system (23 joints, four fingers): from the arm turned aside, round a wall
    that the straight joint line hits, to a grasp pose over a ball clear of the hand; the
    path's states pass the direct coal re-check."""
    robot = robots.load("panda_allegro")
    q_grasp = robot.q_home.copy()
    c = Configuration(robot, q_grasp)
    points, normals = c.positions.copy(), c.normals.copy()
    centre = points.mean(axis=0)
    probe = Environment(None, [Obstacle("probe", coal.Sphere(1e-4), _pose(centre))])
    radius = min(d.distance for d in probe.distances(c, include_pads=True)) - 0.006
    ball = Obstacle("ball", coal.Sphere(radius), _pose(centre))
    wall = Obstacle("wall", coal.Box(0.04, 0.3, 0.6), _pose([0.25, 0.3, 0.3]))
    env = Environment(Table(), [ball, wall])
    q_start = robot.q_home.copy()
    q_start[0] = 1.6
    res = plan_approach(robot, env, q_start, q_grasp, points, normals, resolution_rad=RES,
                        time_budget_s=15.0, seed=0)  # fmt: skip
    print(f"panda_allegro approach: {res.status}, {res.path.shape[0]} states, {res.time_s}")
    assert res.success, res.reason
    assert res.path.shape[1] == robot.nq == 23
    assert np.array_equal(res.path[0], q_start) and np.array_equal(res.path[-1], q_grasp)
    assert np.max(np.abs(np.diff(res.path, axis=0))) <= RES + 1e-12
    line = interpolate_path([q_start, q_grasp], RES)
    assert any(min(_direct_distances(robot, env, q, True).values()) < CLEARANCE for q in line)
    for k in range(0, res.path.shape[0], 4):
        own = _direct_distances(robot, env, res.path[k], k <= res.pregrasp_index)
        assert min(own.values()) >= CLEARANCE - 1e-9


def test_recheck_minimum_is_exact_with_the_running_cut(scene, planned):
    """The approach's path minima come out the same when every pair is measured at every state
    (the pruning by the running minima, ``report_below``, is exact), and so does the verdict."""
    from planning.approach import check_state

    robot, env, q_start, *_ = scene
    c = Configuration(robot, q_start)
    k_pre = planned.pregrasp_index
    full: dict[str, float] = {}
    cut_mins: dict[str, float] = {}
    names = {ob.name for ob in env.obstacles}
    for k in bisection_order(planned.path.shape[0]):
        q = planned.path[k]
        a = check_state(robot, env, c, q, CLEARANCE, 0.005, k <= k_pre, full=True)
        seen = [cut_mins[n] for n in names if n in cut_mins]
        cut = max(seen) if len(seen) == len(names) else np.inf
        b = check_state(robot, env, c, q, CLEARANCE, 0.005, k <= k_pre, True, cut)
        assert a.valid == b.valid
        for mins, check in ((full, a), (cut_mins, b)):
            for name, v in check.min_distances.items():
                mins[name] = min(mins.get(name, np.inf), v)
    assert full == cut_mins == planned.min_distances
    # a state that breaks the clearance is reported the same way under any cut above d_min
    q_bad = planned.path[-1].copy()
    assert (
        check_state(robot, env, c, q_bad, 0.5, 0.005, True, full=True).worst
        == check_state(robot, env, c, q_bad, 0.5, 0.005, True, True, 0.6).worst
    )


def test_rrt_connect_leaves_part_of_each_share_for_the_recheck(scene, monkeypatch):
    """Each RRT-Connect search is capped at (1 - RECHECK_RESERVE) of the time its pre-grasp has
    left, so a path found at the very end of its cap still has time to be re-checked: a fake
    search that finds nothing records each cap; every cap ends the reserve before its share,
    and the shares (an even split of the time left) end at the plan's deadline."""
    import time

    import planning.approach as approach

    robot, env, q_start, q_grasp, points, normals = scene
    calls: list[tuple[float, float]] = []

    def fake(lower, upper, free, qs, q_pre, res, seed, deadline, times):  # type: ignore[no-untyped-def]
        calls.append((time.perf_counter(), deadline))
        return None

    monkeypatch.setattr(approach, "_rrt_connect", fake)
    budget = 4.0
    t0 = time.perf_counter()
    res = plan_approach(robot, env, q_start, q_grasp, points, normals, resolution_rad=RES,
                        d_min=CLEARANCE, time_budget_s=budget, seed=0)  # fmt: skip
    assert not res.success and calls
    end = t0 + budget
    for k, (now, cap) in enumerate(calls):
        share = now + (end - now) / (len(calls) - k)  # fake searches return at once
        assert cap == pytest.approx(now + (1 - approach.RECHECK_RESERVE) * (share - now), abs=0.05)
        assert cap < share
