"""Exact Q: certified bracket, independent checks (brute force, Qhull-m brackets, closed forms)."""

from functools import cache
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armhand.core.frames import make_transform, random_rotation
from quality.exact import exact_quality
from quality.grasp import Grasp
from quality.qhull import qhull_quality
from quality.result import QualityResult
from quality.shapes import (
    Box,
    Cylinder,
    Ellipsoid,
    Shape,
    Sphere,
    random_force_closure_grasps,
    random_grasp,
)
from quality.wrench_set import WrenchSet

# The Qhull engine is the tests' reference, not the thing timed: its time cap is set far above
# what it needs (5.3 s for the symmetric grasp below on a 2-core Xeon, over the default 5 s cap
# on a loaded machine), so that only its iteration cap can end a reference early.
REFERENCE_CAP_S = 300.0

SHAPES: dict[str, Shape] = {
    "box": Box(0.05, 0.03, 0.08),
    "cylinder": Cylinder(0.035, 0.06),
    "sphere": Sphere(0.05),
    "ellipsoid": Ellipsoid(0.06, 0.04, 0.03),
}


@cache
def fc_grasps(shape: str, n: int, contact: str, count: int = 2, seed: int = 0) -> list[Grasp]:
    rng = np.random.default_rng(seed + 100 * n + (contact == "soft"))
    return random_force_closure_grasps(
        SHAPES[shape], n, count, rng, mu=0.3, gamma=0.2, contact=contact
    )


@pytest.mark.parametrize("shape", sorted(SHAPES))
@pytest.mark.parametrize("contact", ["hard", "soft"])
def test_bracket_is_tight_and_no_direction_beats_it(shape: str, contact: str) -> None:
    for g in fc_grasps(shape, 4, contact):
        r = exact_quality(g)
        assert r.status == "converged" and r.force_closure
        assert 0 < r.lower <= r.q <= r.upper
        assert r.upper - r.lower <= 1e-6 * r.upper + 1e-12
        # the weakest direction attains the upper bound
        assert r.weakest_wrench is not None
        ws = WrenchSet(g)
        u = r.weakest_wrench / np.linalg.norm(r.weakest_wrench)
        assert ws.value(u[None])[0] == pytest.approx(r.upper, rel=1e-9)
        # brute force over many directions: none has a support value below the lower bound
        U = np.random.default_rng(1).normal(size=(20000, 6))
        U /= np.linalg.norm(U, axis=1, keepdims=True)
        near = u + 0.05 * np.random.default_rng(2).normal(size=(5000, 6))
        near /= np.linalg.norm(near, axis=1, keepdims=True)
        assert ws.value(np.vstack([U, near])).min() >= r.lower * (1 - 1e-9)


#: The shapes, the box in the fast lane and the others in the slow one (``-m "not slow"``).
FAST_BOX = [s if s == "box" else pytest.param(s, marks=pytest.mark.slow) for s in sorted(SHAPES)]


def inside_qhull_brackets(
    g: Grasp, r: QualityResult, ms: tuple[int, ...], metric: str
) -> list[float]:
    """Assert the exact bracket of ``r`` lies inside each Qhull-m bracket; their widths."""
    widths = []
    for m in ms:
        b = qhull_quality(g, m, metric, variant="both")
        assert b.lower <= r.lower * (1 + 1e-9) and r.upper <= b.upper * (1 + 1e-9)
        widths.append(b.upper - b.lower)
    return widths


@pytest.mark.parametrize("shape", FAST_BOX)
@pytest.mark.parametrize("contact", ["hard", "soft"])
def test_exact_l1_inside_qhull_brackets_that_narrow(shape: str, contact: str) -> None:
    for g in fc_grasps(shape, 4, contact):
        r = exact_quality(g, "l1")
        widths = inside_qhull_brackets(g, r, (8, 12, 16), "l1")
        assert widths[0] > widths[1] > widths[2]
        assert widths[2] < 0.5 * widths[0]  # the gap shrinks like (pi/m)^2


@pytest.mark.parametrize("shape", FAST_BOX)
def test_exact_linf_inside_qhull_brackets(shape: str) -> None:
    g = fc_grasps(shape, 3, "hard", count=1)[0]
    r = exact_quality(g)
    widths = inside_qhull_brackets(g, r, (4, 8), "linf")
    assert widths[1] < widths[0]


@pytest.mark.slow
@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_exact_linf_inside_qhull_8_12_16_brackets_that_narrow(shape: str) -> None:
    """L-inf with m = 8, 12, 16 on two soft fingers (the Minkowski sum stays small there)."""
    g = fc_grasps(shape, 2, "soft", count=1, seed=7)[0]
    r = exact_quality(g)
    assert r.status == "converged" and r.force_closure
    widths = inside_qhull_brackets(g, r, (8, 12, 16), "linf")
    assert widths[0] > widths[1] > widths[2]


@given(st.sampled_from(sorted(SHAPES)), st.integers(0, 2**31), st.sampled_from(["hard", "soft"]))
@settings(max_examples=8)
def test_two_hard_fingers_give_zero_and_l1_below_linf(shape: str, seed: int, contact: str) -> None:
    rng = np.random.default_rng(seed)
    g2 = random_grasp(SHAPES[shape], 2, rng, mu=0.5)
    r2 = exact_quality(g2)
    assert r2.q == 0.0 and not r2.force_closure and r2.upper <= 1e-7
    g = random_grasp(SHAPES[shape], 4, rng, contact=contact)
    a, b = exact_quality(g, "l1"), exact_quality(g, "linf")
    assert a.lower <= b.upper * (1 + 1e-9)
    assert a.q <= b.q * (1 + 2e-6) + 1e-12


@given(st.integers(0, 2**31), st.sampled_from(["hard", "soft"]), st.sampled_from(["linf", "l1"]))
@settings(max_examples=6)
def test_rigid_motion_invariance(seed: int, contact: str, metric: str) -> None:
    rng = np.random.default_rng(seed)
    g = random_grasp(SHAPES["ellipsoid"], 4, rng, contact=contact)
    T = make_transform(random_rotation(rng), rng.normal(size=3))
    a, b = exact_quality(g, metric), exact_quality(g.transformed(T), metric)
    assert a.force_closure == b.force_closure
    assert b.lower <= a.upper * (1 + 1e-9) + 1e-12 and a.lower <= b.upper * (1 + 1e-9) + 1e-12


@pytest.mark.slow
def test_antipodal_soft_pair_closed_form() -> None:
    # Two soft fingers at +-r e_z on a sphere, normals to the centre. With gamma small the weakest
    # wrench is a twist about z with a push along z: Q = 2 gamma / sqrt(1 + gamma^2).
    r, mu, gamma = 0.05, 0.3, 0.01
    g = Grasp.create(
        [[0, 0, r], [0, 0, -r]], [[0, 0, -1.0], [0, 0, 1.0]], mu, gamma, "soft", center=[0, 0, 0]
    )
    res = exact_quality(g)
    assert res.q == pytest.approx(2 * gamma / np.sqrt(1 + gamma**2), rel=1e-6)
    # with torsion ample, one finger's friction edge is weakest: 2 mu r / sqrt(1 + r^2 + 4 mu^2 r^2)
    g = g.with_(gamma=0.2)
    res = exact_quality(g, time_budget_s=REFERENCE_CAP_S)
    q = 2 * mu * r / np.sqrt(1 + r**2 + 4 * mu**2 * r**2)
    assert res.lower <= q <= res.upper * (1 + 1e-12)
    assert res.upper - res.lower <= 0.05 * q


def test_symmetric_tripod_on_sphere_equals_rotated_copy_and_two_hard_fingers_zero() -> None:
    a = np.deg2rad([90.0, 210.0, 330.0])
    p = 0.05 * np.column_stack([np.cos(a), np.sin(a), np.zeros(3)])
    g = Grasp.create(p, -p / 0.05, 0.5, 0.2, "hard", center=[0, 0, 0])
    r = exact_quality(g)
    T = make_transform(
        np.array(
            [[np.cos(2.0944), -np.sin(2.0944), 0], [np.sin(2.0944), np.cos(2.0944), 0], [0, 0, 1]]
        )
    )
    r2 = exact_quality(g.transformed(T))
    assert r.force_closure and abs(r.q - r2.q) <= 2e-6 * r.q
    # removing a finger kills force closure
    assert exact_quality(Grasp.create(p[:2], -p[:2] / 0.05, 0.5, center=[0, 0, 0])).q == 0.0


def test_caps_are_respected() -> None:
    g = fc_grasps("box", 5, "soft", count=1)[0]
    r = exact_quality(g, max_iterations=3)
    assert r.status == "max_iterations" and r.iterations == 3
    assert r.lower <= r.upper
    r = exact_quality(g, time_budget_s=0.0)
    assert r.status in ("max_time", "converged")


def test_rebuild_and_incremental_hulls_agree() -> None:
    for g in fc_grasps("cylinder", 3, "soft"):
        a = exact_quality(g, engine="qhull", incremental=True, time_budget_s=REFERENCE_CAP_S)
        b = exact_quality(g, engine="qhull", time_budget_s=REFERENCE_CAP_S)  # the default: rebuilt
        assert b.lower <= a.upper * (1 + 1e-9) and a.lower <= b.upper * (1 + 1e-9)


@pytest.mark.parametrize("metric", ["linf", "l1"])
@pytest.mark.parametrize("contact", ["hard", "soft"])
@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_compiled_kernel_and_qhull_engine_agree(shape: str, contact: str, metric: str) -> None:
    """The compiled kernel's bracket overlaps the Qhull engine's and survives brute force."""
    for n in (3, 5):
        for g in fc_grasps(shape, n, contact):
            a = exact_quality(g, metric, engine="epa")
            b = exact_quality(g, metric, engine="qhull", time_budget_s=REFERENCE_CAP_S)
            assert b.status == "converged"
            assert a.status in (
                "converged",
                "inconsistent",
                "stalled",
                "max_iterations",
                "capacity",
            )
            assert a.lower <= b.upper * (1 + 1e-9) and b.lower <= a.upper * (1 + 1e-9)
            if a.status == "converged":
                assert a.details["engine"] == "epa"
                assert a.upper - a.lower <= 1e-6 * a.upper + 1e-12
                ws = WrenchSet(g, metric)
                U = np.random.default_rng(3).normal(size=(20000, 6))
                U /= np.linalg.norm(U, axis=1, keepdims=True)
                assert a.weakest_wrench is not None
                near = a.weakest_wrench + 0.02 * np.random.default_rng(4).normal(size=(5000, 6))
                near /= np.linalg.norm(near, axis=1, keepdims=True)
                assert ws.value(np.vstack([U, near])).min() >= a.lower * (1 - 1e-9)
                assert ws.value(a.weakest_wrench[None])[0] == pytest.approx(a.upper, rel=1e-9)


@pytest.mark.parametrize("metric", ["linf", "l1"])
@pytest.mark.parametrize("contact", ["hard", "soft"])
def test_compiled_support_matches_numpy_closed_form(contact: str, metric: str) -> None:
    from quality.epa import support_point

    g = fc_grasps("ellipsoid", 4, contact)[0]
    ws = WrenchSet(g, metric)
    U = np.random.default_rng(5).normal(size=(200, 6))
    h_np, s_np = ws.support(U)
    s = np.empty(6)
    for u, hv, sv in zip(U, h_np, s_np, strict=True):
        got = support_point(ws._Gflat, ws.N, ws.k, ws.mu, ws.gamma, metric == "linf", u, s)
        assert got == pytest.approx(hv, rel=1e-12, abs=1e-15)
        np.testing.assert_allclose(s, sv, rtol=1e-12, atol=1e-14)
        assert float(u @ s) == pytest.approx(hv, rel=1e-12, abs=1e-15)


def test_auto_engine_falls_back_to_qhull_when_the_kernel_fails(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import quality.epa as epa_module
    from quality.epa import INCONSISTENT

    g = fc_grasps("box", 4, "hard")[0]
    ref = exact_quality(g, engine="qhull", time_budget_s=REFERENCE_CAP_S)

    def broken(*args: object) -> tuple[int, float, float, int, int, int, np.ndarray]:
        return INCONSISTENT, 0.0, float("inf"), 0, 12, 0, np.zeros(6)

    monkeypatch.setattr(epa_module, "run_epa", broken)
    r = exact_quality(g)
    assert r.status == "converged" and r.details["engine"] == "qhull"
    assert r.details["fallback_from"] == "inconsistent"
    assert r.lower <= ref.upper * (1 + 1e-9) and ref.lower <= r.upper * (1 + 1e-9)
    r = exact_quality(g, engine="epa")
    assert r.status == "inconsistent" and not r.force_closure


def test_engine_is_checked() -> None:
    from armhand.core.errors import InputError

    with pytest.raises(InputError, match="engine"):
        exact_quality(fc_grasps("box", 3, "hard")[0], engine="fast")


def _solved_plane(pts: np.ndarray, verts: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, float]:
    """Unit normal and offset of the hyperplane through ``pts[verts]``, facing away from ``c``."""
    V = pts[verts]
    n = np.linalg.solve(V - c, np.ones(6))
    off = 1.0 / np.linalg.norm(n) + float(n @ c) / np.linalg.norm(n)
    return n / np.linalg.norm(n), off


@given(st.integers(0, 2**31))
@settings(max_examples=40, deadline=None)
def test_pencil_plane_is_the_plane_through_ridge_and_apex(seed: int) -> None:
    """The kernel's pencil plane equals a direct solve through the new facet's six vertices."""
    from quality.epa import _pencil_plane

    rng = np.random.default_rng(seed)
    # a ridge (5 points), the far vertices a of f and b of g, the interior point c, apex p
    pts = rng.normal(size=(8, 6))
    c = np.zeros(6)
    f_verts, g_verts, new_verts = np.r_[0:5, 5], np.r_[0:5, 6], np.r_[0:5, 7]
    nf, bf = _solved_plane(pts, f_verts, c)
    ng, bg = _solved_plane(pts, g_verts, c)
    hf, hg = float(nf @ pts[7] - bf), float(ng @ pts[7] - bg)
    if not (hf > 1e-3 and hg < -1e-3):  # the configuration of a horizon ridge only
        return
    NU = np.vstack([nf, ng])
    BPL = np.array([bf, bg])
    nu = np.empty(6)
    ok, off, bmin = _pencil_plane(NU, BPL, 0, 1, hf, hg, pts, new_verts, nu, 1e-9)
    n_ref, off_ref = _solved_plane(pts, new_verts, c)
    assert ok
    np.testing.assert_allclose(nu, n_ref, atol=1e-9)
    assert off == pytest.approx(off_ref, abs=1e-9)
    assert bmin == pytest.approx(min(pts[new_verts] @ nu), abs=1e-12)
    # it keeps the interior on its negative side
    assert float(nu @ c) < off


def test_initial_simplex_picks_affinely_independent_seeds() -> None:
    from quality.epa import _initial_simplex

    rng = np.random.default_rng(7)
    pts = rng.normal(size=(12, 6))
    order = np.arange(12)
    assert _initial_simplex(pts, 12, order, 1e-9)
    assert sorted(order) == list(range(12))
    D = pts[order[1:7]] - pts[order[0]]
    assert abs(np.linalg.det(D)) > 1e-3
    # seeds in a 5-D affine subspace cannot span a simplex
    flat = pts.copy()
    flat[:, 5] = 0.3
    assert not _initial_simplex(flat, 12, np.arange(12), 1e-9)


def test_inconsistent_kernel_is_retried_before_falling_back(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import quality.epa as epa_module
    from quality.epa import INCONSISTENT

    g = fc_grasps("ellipsoid", 4, "soft")[0]
    ref = exact_quality(g, engine="qhull", time_budget_s=REFERENCE_CAP_S)
    real = epa_module.run_epa
    calls: list[float] = []

    def flaky(*args: Any) -> tuple[int, float, float, int, int, int, np.ndarray]:
        calls.append(float(args[7]))  # the seed pull of this attempt
        if len(calls) == 1:
            return INCONSISTENT, 0.0, float("inf"), 0, 12, 0, np.zeros(6)
        return real(*args)  # type: ignore[no-any-return]

    monkeypatch.setattr(epa_module, "run_epa", flaky)
    r = exact_quality(g)
    assert r.status == "converged" and r.details["engine"] == "epa"
    assert r.details["attempts"] == 2 and "fallback_from" not in r.details
    assert calls[1] > calls[0]  # the retry pulls the seeds further inside
    assert r.lower <= ref.upper * (1 + 1e-9) and ref.lower <= r.upper * (1 + 1e-9)


@pytest.mark.slow
def test_symmetric_four_finger_grasp_stays_on_the_kernel() -> None:
    """The packaged example's symmetric grasp needs ~200 expansions and ~20k facets."""
    g = Grasp(
        points=[[0.05, 0, 0.01], [-0.05, 0, 0.01], [0, 0.03, -0.02], [0, -0.03, -0.02]],
        normals=[[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0]],
        mu=0.5,
        center=[0, 0, 0],
    )
    a = exact_quality(g)
    b = exact_quality(g, engine="qhull", time_budget_s=REFERENCE_CAP_S)
    assert a.status == b.status == "converged"
    assert a.details["engine"] == "epa" and "fallback_from" not in a.details
    assert a.lower <= b.upper * (1 + 1e-9) and b.lower <= a.upper * (1 + 1e-9)


def _antipodal_soft(r: float = 0.03, mu: float = 0.5, gamma: float = 0.2) -> Grasp:
    return Grasp.create([[r, 0, 0], [-r, 0, 0]], [[-1.0, 0, 0], [1.0, 0, 0]], mu, gamma, "soft")


@pytest.mark.slow
def test_symmetric_soft_pair_is_deterministic_and_keeps_the_kernels_bracket() -> None:
    # Issue 9 item 4: the kernel stopped at its facet capacity (0.15 s), the Qhull fallback threw
    # its bracket away and stopped at the 5 s time cap, so two calls differed. The closed form
    # (one finger's friction edge, see test_antipodal_soft_pair_closed_form) must stay inside,
    # the auto bracket must be at least the kernel's, and two calls must agree exactly.
    r, mu = 0.03, 0.5
    g = _antipodal_soft(r, mu)
    q = 2 * mu * r / np.sqrt(1 + r**2 + 4 * mu**2 * r**2)
    a, b, k = exact_quality(g), exact_quality(g), exact_quality(g, engine="epa")
    assert (a.lower, a.upper, a.status) == (b.lower, b.upper, b.status)
    assert a.status != "max_time" and "fallback_from" not in a.details
    assert a.lower >= k.lower and a.upper <= k.upper
    assert a.lower <= q <= a.upper * (1 + 1e-12)
    assert (a.upper - a.lower) / a.upper < 1e-3  # was 3.5e-3 (Qhull cut by the time cap)


def test_capacity_grows_with_the_hull() -> None:
    # the kernel's facet arrays start small and double: a soft pair that needs ~10^5 facets
    # converges at rtol 1e-3 instead of stopping at a fixed capacity
    r, mu = 0.03, 0.5
    res = exact_quality(_antipodal_soft(r, mu), engine="epa", rtol=1e-3)
    assert res.status == "converged" and res.details["facets"] > 1 << 14
    q = 2 * mu * r / np.sqrt(1 + r**2 + 4 * mu**2 * r**2)
    assert res.lower <= q <= res.upper * (1 + 1e-12)


def _torque_only_min(g: Grasp, n: int = 20000) -> float:
    """Brute force: min of h over pure-torque unit directions (a Fibonacci grid of n)."""
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    t = np.pi * (1 + 5**0.5) * k
    v = np.column_stack([np.sqrt(1 - z**2) * np.cos(t), np.sqrt(1 - z**2) * np.sin(t), z])
    return float(WrenchSet(g).value(np.hstack([np.zeros_like(v), v])).min())


@given(st.floats(-12.0, 0.0), st.sampled_from([0, 1]))
@settings(max_examples=12, deadline=None)
def test_q_obeys_the_scaling_law(log_s: float, which: int) -> None:
    # Issue 9 item 5. Scaling points and centre by s scales torques by s: W_s = D_s W with
    # D_s = diag(1, 1, 1, s, s, s), so h_s(u) = h(D_s u). Hence (s <= 1)
    #   s Q(1) <= Q(s)                      (h(D_s u) >= |D_s u| Q(1) >= s Q(1))
    #   Q(s) <= s min_{|v|=1} h(0, v)       (pure torque directions)
    # and, for every u, Q(s) <= h(D_s u) (brute force on the UNSCALED wrench set).
    s = 10.0**log_s
    g = fc_grasps("box", 3 + which, "hard")[0]
    gs = g.with_(points=g.points * s, center=g.c * s)
    one = exact_quality(g)
    res = exact_quality(gs)
    assert res.status == "converged" and res.force_closure
    assert res.upper >= s * one.lower * (1 - 1e-9)
    assert res.lower <= s * _torque_only_min(g) * (1 + 1e-9)
    U = np.random.default_rng(0).normal(size=(20000, 6))
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    U[:, 3:] *= s
    assert res.lower <= float(WrenchSet(g).value(U).min()) * (1 + 1e-9)
    assert (res.upper - res.lower) <= 1e-6 * res.upper + 1e-12 * s


def test_tiny_grasp_is_not_rank_deficient() -> None:
    # Issue 9 item 5: at 1e-10 m the torque rows are 1e-10 of the force rows, below the rank
    # test's relative tolerance: called rank_deficient with Q = 0 before.
    from quality.force_closure import rank_test

    g = fc_grasps("box", 4, "hard")[0]
    gs = g.with_(points=g.points * 1e-10, center=g.c * 1e-10)
    assert rank_test(gs)
    res = exact_quality(gs)
    assert res.status == "converged" and res.lower >= 1e-10 * exact_quality(g).lower * (1 - 1e-9)


@pytest.mark.slow
def test_qhull_engine_says_converged_only_when_the_gap_holds() -> None:
    # Issue 9 item 7: with Q ~ 1e-7 the joggle margin exceeds rtol upper + atol; the Qhull
    # engine stopped adding points and said "converged" with a gap 6 times the stated one.
    g = Grasp.create(
        [[0.05, 0, 0.01], [-0.05, 0, 0.01], [0, 0.03, -0.02], [0, -0.03, -0.02]],
        [[-1.0, 0, 0], [1.0, 0, 0], [0, -1.0, 0], [0, 1.0, 0]],
        mu=1e-6,
        center=[0, 0, 0],
    )
    res = exact_quality(g, engine="qhull")
    tol = 1e-6 * res.upper + 1e-12  # (the default atol is 1e-12 times an arm below 1 m)
    assert res.status != "converged" or res.upper - res.lower <= tol
    assert res.lower <= exact_quality(g).upper and exact_quality(g).lower <= res.upper


@pytest.mark.slow
def test_the_qhull_engine_survives_a_grasp_where_incremental_qhull_ends_the_process(
    shared_data,  # type: ignore[no-untyped-def]
) -> None:
    """Banana grasp 84 of the quality benchmark (L1): scipy's incremental Qhull ends the process
    with Qhull's exit code 7 (a topology error, no exception); the default engine rebuilds the
    hull and returns a bracket. Run in a child process, so a regression cannot take the tests
    down with it."""
    import subprocess
    import sys

    code = f"""
import numpy as np
from armhand.core.objects import load_object
from quality.exact import exact_quality
from quality.shapes import random_force_closure_grasps
shape = load_object({str(shared_data / "objects" / "ycb" / "banana.ply")!r})
g = random_force_closure_grasps(shape, 3, 85, np.random.default_rng(2021), 0.3, 0.2, "hard")[84]
r = exact_quality(g, "l1", engine="qhull", time_budget_s=240.0)
print(r.status, r.lower, r.upper)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, (out.returncode, out.stderr[-2000:])
    status, lower, upper = out.stdout.split()
    assert status == "converged" and 0 < float(lower) <= float(upper)
