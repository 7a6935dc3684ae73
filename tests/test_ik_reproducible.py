"""ProxSuite's results made reproducible (armhand.ik.hierarchy._reproducible): the exact optimum
on ProxSuite's active face, checked against a brute force over every face of small QPs, and
identical IK solves with an environment give identical bits."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robots
from armhand.ik.hierarchy import _reproducible
from armhand.ik.solve import solve_ik


def _brute_force(H, g, C, l, u):  # type: ignore[no-untyped-def]
    """The optimum of min 1/2 y'Hy + g'y s.t. l <= Cy <= u by enumerating every active face."""
    m, n = C.shape
    best, fbest = None, np.inf
    for choice in itertools.product((None, "l", "u"), repeat=m):
        rows = [C[i] for i, c in enumerate(choice) if c is not None]
        rhs = [l[i] if c == "l" else u[i] for i, c in enumerate(choice) if c is not None]
        if any(not np.isfinite(r) for r in rhs) or len(rows) > n:
            continue
        A = np.array(rows).reshape(-1, n)
        K = np.block([[H, A.T], [A, np.zeros((len(rows), len(rows)))]])
        try:
            y = np.linalg.solve(K, np.concatenate([-g, rhs]))[:n]
        except np.linalg.LinAlgError:
            continue
        if np.all(C @ y >= l - 1e-9) and np.all(C @ y <= u + 1e-9):
            f = 0.5 * y @ H @ y + g @ y
            if f < fbest:
                best, fbest = y, f
    return best


@settings(deadline=None, max_examples=40)
@given(st.integers(0, 2**31 - 1))
def test_the_face_solution_is_the_exact_optimum(seed: int) -> None:
    import proxsuite

    rng = np.random.default_rng(seed)
    n, m = 3, 4
    M = rng.normal(size=(n, n))
    H = M @ M.T + 0.1 * np.eye(n)
    g = rng.normal(size=n)
    C = rng.normal(size=(m, n))
    l = -rng.uniform(0.0, 1.0, size=m)  # noqa: E741
    u = np.where(rng.uniform(size=m) < 0.5, np.inf, rng.uniform(0.0, 1.0, size=m))
    qp = proxsuite.proxqp.dense.QP(n, 0, m)
    qp.settings.eps_abs = 1e-9
    qp.settings.eps_rel = 0.0
    qp.init(H, g, None, None, C, l, np.where(np.isfinite(u), u, 1e20))
    qp.solve()
    ref = _brute_force(H, g, C, l, u)
    assert ref is not None  # x = 0 is feasible
    y = _reproducible(
        H, g, C, l, np.where(np.isfinite(u), u, 1e20), None, None, np.array(qp.results.x),
        np.array(qp.results.z),
    )  # fmt: skip
    np.testing.assert_allclose(y, ref, atol=1e-7)


def test_identical_solves_with_an_environment_give_identical_bits() -> None:
    from armhand.core.objects.catalogue import builtin_object
    from robots.environment import Environment, Table

    kb = robots.load("kuka_barrett")
    can = builtin_object("can").placed(0.6, 0.0)
    # a grasp of the can: the thumb on its side, two fingers on the far side (binding rows)
    c = can.object_in_base[:3, 3]
    r = 0.033
    points = np.array([c + [-r, 0, 0], c + [r, 0.02, 0.02], c + [r, -0.02, -0.02]])
    normals = np.array([[1.0, 0, 0], [-1.0, 0, 0], [-1.0, 0, 0]])
    qs = []
    for _ in range(3):
        res = solve_ik(
            kb, {"points": points, "normals": normals},
            environment=Environment(Table(0.0), [can]), d_min=0.002, max_restarts=4,
            max_iterations=100, time_budget_s=10.0, tol_position=0.01,
            tol_normal=np.deg2rad(10.0),
        )  # fmt: skip
        qs.append(res.q)
    for q in qs[1:]:
        np.testing.assert_array_equal(q, qs[0])


@pytest.mark.slow
def test_identical_pad_contact_solves_give_identical_bits() -> None:
    """Pad contacts with the object and the table (the planner's first initial grasp of the
    built-in bottle): ProxSuite stops at its iteration cap ("inaccurate") on some of these QPs,
    and those points carried its noise until they were made reproducible too; three identical
    solves differed before (measured: 2 of 4 runs), none now."""
    from armhand.core.objects.catalogue import builtin_object
    from planning.candidates import contact_point_analysis
    from planning.initial_grasp import initial_targets as _initial_targets
    from robots.environment import Environment, Table

    kb = robots.load("kuka_barrett")
    bottle = builtin_object("bottle").placed(0.6, 0.0)
    contacts = contact_point_analysis(bottle, seed=0)
    init = None
    for thumb in range(len(contacts)):
        init = _initial_targets(contacts, thumb, 3, 0.05)
        if init is not None:
            break
    assert init is not None
    env = Environment(Table(0.0), [bottle])
    runs = [
        solve_ik(kb, {"points": init[0], "normals": init[1]}, environment=env, d_min=0.002,
                 tol_position=0.01, tol_normal=np.radians(10.0), max_restarts=4,
                 max_iterations=100, time_budget_s=30.0, pad_cone=np.radians(30.0))
        for _ in range(3)
    ]  # fmt: skip
    for r in runs[1:]:
        np.testing.assert_array_equal(r.q, runs[0].q)
        assert r.iterations == runs[0].iterations


@settings(deadline=None, max_examples=30)
@given(st.integers(0, 2**31 - 1))
def test_a_qp_proxsuite_leaves_unsolved_is_solved_by_clarabel_to_the_same_bits(seed: int) -> None:
    """ProxSuite capped at one iteration stops short; Clarabel's point, made canonical, must be
    bit-identical to the canonical point of ProxSuite's full solve, and the brute-force optimum."""
    from armhand.ik.hierarchy import CLARABEL, Hierarchy, Level

    rng = np.random.default_rng(seed)
    n, m = 3, 4
    A = rng.normal(size=(n, n))
    b = 3.0 * rng.normal(size=n)  # far enough that the rows bind
    C = rng.normal(size=(m, n))
    lo = -rng.uniform(0.1, 1.0, size=m)
    hi = rng.uniform(0.1, 1.0, size=m)
    box = 2.0
    full = Hierarchy(n, damping=1e-4, eps_abs=1e-9).solve([Level(A, b)], -box, box, C, lo, hi)
    capped = Hierarchy(n, damping=1e-4, eps_abs=1e-9, max_qp_iterations=1)
    step = capped.solve([Level(A, b)], -box, box, C, lo, hi)
    assert full.statuses[0] == "solved"
    assert step.statuses[0] in (CLARABEL, "solved")
    np.testing.assert_array_equal(step.x, full.x)
    # the brute force over every face, the box as rows
    H = A.T @ A + 1e-4 * np.eye(n)
    g = -A.T @ b
    Cb = np.vstack([C, np.eye(n)])
    ref = _brute_force(H, g, Cb, np.concatenate([lo, -box * np.ones(n)]),
                       np.concatenate([hi, box * np.ones(n)]))  # fmt: skip
    np.testing.assert_allclose(full.x, ref, atol=1e-7)


def test_a_planner_solve_gives_the_same_bits_whatever_the_heap() -> None:
    """A neighbour-grasp solve of the planner on the built-in can (its targets and start as the
    planner produced them): one of its level-2 QPs ran into ProxSuite's iteration cap or was
    solved in 216 iterations depending on the heap's alignment (measured: 7 and 13 of 20
    solves, between arrays of random sizes), which changed the plan a test compared. Now the
    Clarabel fallback makes every solve identical."""
    from armhand.core.objects.catalogue import builtin_object
    from robots.environment import Environment, Table

    kb = robots.load("kuka_barrett")
    can = builtin_object("can").placed(0.6, 0.0, 0.0)
    points = np.array([
        [0.6293987280729981, -0.014990489908268954, 0.050479772421949995],
        [0.5714030922137272, 0.016468663123138133, 0.03185602627463117],
        [0.5733679559451216, 0.01948677062673593, 0.06987201915385054],
    ])  # fmt: skip
    normals = np.array([
        [-0.8908705476666091, 0.45425726994754406, 0.0],
        [0.866572963220388, -0.4990503976708525, 0.0],
        [0.8070316380266169, -0.5905082008101797, 0.0],
    ])  # fmt: skip
    q0 = np.array([
        7.0771396113988327e-01, -1.7038947800832422e00, -9.2644479249110423e-01,
        7.2645851279376339e-01, -1.2846481708542887e-01, -1.9291427417356195e00,
        2.1859991220537873e00, 1.1137711749491608e00, 0.0, 4.4271989733839189e-18,
        2.2267877655042403e00, 0.0, 2.2489995626739510e00, 0.0,
    ])  # fmt: skip
    env = Environment(Table(0.0), [can])
    rng = np.random.default_rng(0)
    junk: list[np.ndarray] = []
    qs = []
    for _ in range(8):
        junk += [np.empty(int(k)) for k in rng.integers(1, 200, 7)]  # move the heap along
        res = solve_ik(
            kb, {"points": points, "normals": normals}, q0=q0, environment=env, d_min=0.002,
            tol_position=0.005, tol_normal=np.deg2rad(5.0), max_restarts=0, max_iterations=100,
            time_budget_s=30.0, seed=0, pad_cone=np.deg2rad(30.0),
        )  # fmt: skip
        qs.append(res.q)
    for q in qs[1:]:
        np.testing.assert_array_equal(q, qs[0])


@settings(deadline=None, max_examples=40)
@given(st.integers(0, 2**31 - 1))
def test_points_a_little_apart_give_the_same_bits(seed: int) -> None:
    """The canonical point does not depend on where near the optimum the solver stopped. A QP
    built around a known optimum ``y*`` with the hard cases of ProxSuite's noise: a row 1e-6
    off its bound (the face tolerance: one run read it on the face, another off it, which once
    gave two results 1e-7 apart) and an active row with a multiplier of 1e-7. Starts up to 1e-5
    from ``y*`` (with and without multipliers) all give the same bits, and they are ``y*``."""
    rng = np.random.default_rng(seed)
    n, m = 4, 7
    M = rng.normal(size=(n, n))
    H = M @ M.T + 0.05 * np.eye(n)
    C = rng.normal(size=(m, n))
    y_star = rng.uniform(-0.5, 0.5, size=n)
    r = C @ y_star
    l = r - rng.uniform(0.1, 1.0, size=m)  # noqa: E741
    u = np.where(rng.uniform(size=m) < 0.3, np.inf, r + rng.uniform(0.1, 1.0, size=m))
    l[0], l[3] = r[0], r[3]  # active at their lower sides (multipliers <= 0)
    u[1] = r[1]  # active at its upper side (multiplier >= 0)
    l[2] = r[2] - 1e-6  # inactive, 1e-6 off its bound
    mult = np.array([-0.5, 0.3, -1e-7])  # row 3 weakly active
    g = -H @ y_star - C[[0, 1, 3]].T @ mult
    u_big = np.where(np.isfinite(u), u, 1e20)
    first = None
    for k in range(10):
        scale = 10.0 ** rng.uniform(-9, -5)
        x = y_star + scale * rng.normal(size=n)
        z = np.zeros(m)
        if k % 2:
            z[[0, 1, 3]] = mult + scale * rng.normal(size=3)
        y = _reproducible(H, g, C, l, u_big, None, None, x, z)
        if first is None:
            first = y
            np.testing.assert_allclose(y, y_star, atol=1e-9)
        np.testing.assert_array_equal(y, first)
