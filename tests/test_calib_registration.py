"""Point-set registration (2.5)-(2.6): Kabsch, HI-SO(3)R3, GD-SE(3), ICP, CPD on synthetic data."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armhand.core.errors import InputError
from armhand.core.frames import (
    invert_transform,
    make_transform,
    random_rotation,
    rotation_about,
    transform_points,
)
from calib import (
    ThreeIterationTest,
    cpd,
    gd_se3,
    hi_gains,
    hi_so3r3,
    icp,
    kabsch,
    point_scene,
    register_points,
    rotation_error,
)

seeds = st.integers(0, 2**32 - 1)


def _err(R: np.ndarray, t: np.ndarray, T: np.ndarray) -> tuple[float, float]:
    return rotation_error(R, T[:3, :3]), float(np.linalg.norm(t - T[:3, 3]))


def _brute_cost(C: np.ndarray, B: np.ndarray, R: np.ndarray, t: np.ndarray) -> float:
    return float(np.mean(np.sum((C @ R.T + t - B) ** 2, axis=1)))


# ---------------------------------------------------------------- Kabsch (closed form)


@given(seeds)
def test_kabsch_recovers_noise_free_truth(seed: int) -> None:
    C, B, T = point_scene(seed)
    r = kabsch(C, B)
    er, et = _err(r.rotation, r.translation, T)
    assert er < 1e-9 and et < 1e-9 and r.rms < 1e-9
    assert r.converged and r.iterations == 0


@given(seeds)
def test_kabsch_is_a_minimum_of_the_cost(seed: int) -> None:
    """Small perturbations of the result never lower the cost (2.6) (independent of the SVD)."""
    C, B, _ = point_scene(seed, noise_m=2e-3)
    r = kabsch(C, B)
    f0 = _brute_cost(C, B, r.rotation, r.translation)
    assert abs(f0 - r.cost) < 1e-15
    rng = np.random.default_rng(seed)
    for _ in range(10):
        dR = rotation_about(rng.normal(size=3), 1e-3)
        dt = rng.normal(scale=1e-4, size=3)
        assert _brute_cost(C, B, dR @ r.rotation, r.translation + dt) > f0


@given(seeds)
def test_kabsch_permutation_invariant(seed: int) -> None:
    C, B, _ = point_scene(seed, noise_m=1e-3)
    perm = np.random.default_rng(seed).permutation(len(C))
    a, b = kabsch(C, B), kabsch(C[perm], B[perm])
    assert np.allclose(a.rotation, b.rotation, atol=1e-12)
    assert np.allclose(a.translation, b.translation, atol=1e-12)


@given(seeds)
def test_kabsch_frame_change_equivariance(seed: int) -> None:
    """Moving the base frame by M and the camera frame by N gives M T N^-1."""
    rng = np.random.default_rng(seed)
    C, B, _ = point_scene(seed, noise_m=1e-3)
    M = make_transform(random_rotation(rng), rng.normal(size=3))
    N = make_transform(random_rotation(rng), rng.normal(size=3))
    T0 = kabsch(C, B).transform
    T1 = kabsch(transform_points(N, C), transform_points(M, B)).transform
    assert np.allclose(T1, M @ T0 @ invert_transform(N), atol=1e-9)


def test_kabsch_reflection_fix() -> None:
    """Base points that are a mirror image: the best proper rotation, never a reflection."""
    C, _, _ = point_scene(3)
    B = C * np.array([1.0, 1.0, -1.0])
    r = kabsch(C, B)
    assert np.linalg.det(r.rotation) > 0.999999
    assert r.rms > 1e-3  # a mirror image cannot be matched rigidly


def test_kabsch_weights() -> None:
    C, B, T = point_scene(1)
    B_bad = B.copy()
    B_bad[:5] += 0.05  # five outliers
    w = np.ones(len(C))
    w[:5] = 0.0
    r = kabsch(C, B_bad, weights=w)
    er, et = _err(r.rotation, r.translation, T)
    assert er < 1e-9 and et < 1e-9
    # integer weights equal duplicated points
    w2 = np.arange(1, len(C) + 1) % 3 + 1.0
    dup = np.repeat(np.arange(len(C)), w2.astype(int))
    C2, B2, _ = point_scene(2, noise_m=1e-3)
    a, b = kabsch(C2, B2, weights=w2), kabsch(C2[dup], B2[dup])
    assert np.allclose(a.transform, b.transform, atol=1e-12)


# ---------------------------------------------------------------- HI-SO(3)R3 (Alg. 2.2)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_hi_noise_free_recovery_from_random_start(seed: int) -> None:
    C, B, T = point_scene(seed)
    r = hi_so3r3(C, B, init="random", rng=seed, tol=1e-13)
    er, et = _err(r.rotation, r.translation, T)
    assert r.converged and er < 1e-9 and et < 1e-9


@pytest.mark.parametrize("seed", [0, 4, 5])
def test_hi_reaches_the_closed_form_cost(seed: int) -> None:
    C, B, _ = point_scene(seed, noise_m=2e-3)
    ref = kabsch(C, B)
    r = hi_so3r3(C, B, init="random", rng=seed, tol=1e-12)
    assert r.converged
    assert abs(r.cost - ref.cost) <= 1e-9 * ref.cost
    assert np.allclose(r.transform, ref.transform, atol=1e-6)


def test_hi_history_and_svd_start() -> None:
    C, B, _ = point_scene(0, noise_m=1e-3)
    r = hi_so3r3(C, B, init="svd")
    assert r.iterations <= 3 and r.converged  # Table 2.4: the SVD start is (almost) the optimum
    r = hi_so3r3(C, B, init="identity", tol=1e-10)
    cost = np.array(r.history["cost"])
    assert len(cost) == r.iterations + 1 and len(r.history["dR"]) == r.iterations
    assert cost[-1] < 1e-3 * cost[0]


def test_hi_printed_sign_converges_to_the_flip() -> None:
    """Erratum: (2.23) as printed makes the truth unstable (see calib.hi_so3r3)."""
    C, B, T = point_scene(0)
    r = hi_so3r3(C, B, init="random", rng=0, tol=1e-12, printed_sign=True)
    assert rotation_error(r.rotation, T[:3, :3]) > 3.0  # ~180 degrees off
    assert r.rms > 1e-2


def test_hi_gains_table_2_1() -> None:
    _, B, _ = point_scene(0)
    aR, ap = hi_gains(B)
    d = B - B.mean(axis=0)
    M = d.T @ d
    assert abs(aR * (np.trace(M) - np.linalg.eigvalsh(M)[0]) - 1.5) < 1e-12
    assert abs(ap * len(B) - 0.9) < 1e-15


def test_hi_caps_return_unconverged() -> None:
    C, B, _ = point_scene(0, noise_m=1e-3)
    r = hi_so3r3(C, B, init="random", rng=0, max_iterations=3, tol=1e-15)
    assert not r.converged and r.iterations == 3 and r.status == "max_iterations"
    r = hi_so3r3(C, B, init="random", rng=0, time_budget_s=1e-9, tol=1e-15)
    assert not r.converged and r.status == "max_time"
    # gains far above the bound (2.30)/(2.35): no hang, reported as not converged
    r = hi_so3r3(C, B, init="random", rng=0, alpha_R=1e3, alpha_p=1.0, max_iterations=5000)
    assert not r.converged and r.status in ("diverged", "max_iterations")
    assert np.all(np.isfinite(r.rotation)) and np.all(np.isfinite(r.translation))


# ---------------------------------------------------------------- GD-SE(3) (Alg. 2.1)


def test_gd_reaches_the_closed_form_cost() -> None:
    C, B, T = point_scene(0, noise_m=1e-3, depth_m=0.3)
    ref = kabsch(C, B)
    r = gd_se3(C, B, init="random", rng=0, tol=1e-13, time_budget_s=60)
    assert r.converged
    assert abs(r.cost - ref.cost) <= 1e-9 * ref.cost


def test_gd_noise_free_recovery() -> None:
    C, B, T = point_scene(1, depth_m=0.3)
    R0 = rotation_about([1, 1, 0], 1.0) @ T[:3, :3]
    r = gd_se3(C, B, R0=R0, p0=np.zeros(3), tol=1e-13, time_budget_s=60)
    er, et = _err(r.rotation, r.translation, T)
    assert r.converged and er < 1e-9 and et < 1e-9


def test_gd_alpha_max_inf_runs_the_printed_rate_uncapped() -> None:
    """``alpha_max=inf`` (the printed Alg. 2.1) is no cap: the same iterates as a cap no rate
    reaches, its AdaDelta rate passes 1/L where the default run's never does."""
    import math

    from calib.gd_se3 import gd_step_cap

    C, B, _ = point_scene(0, noise_m=1e-3, depth_m=0.5)
    kw = {"init": "random", "rng": 0, "max_iterations": 3000, "record_history": True}
    printed = gd_se3(C, B, alpha_max=math.inf, **kw)
    huge = gd_se3(C, B, alpha_max=1e300, **kw)
    capped = gd_se3(C, B, **kw)
    np.testing.assert_array_equal(printed.rotation, huge.rotation)
    np.testing.assert_array_equal(printed.translation, huge.translation)
    cap = gd_step_cap(C)
    assert max(printed.history["alpha"]) > cap >= max(capped.history["alpha"])
    with pytest.raises(InputError, match="alpha_max"):
        gd_se3(C, B, alpha_max=-1.0)


def test_gd_caps() -> None:
    C, B, _ = point_scene(0)
    r = gd_se3(C, B, init="random", rng=0, max_iterations=10)
    assert not r.converged and r.iterations == 10 and len(r.history["alpha"]) == 10


# ---------------------------------------------------------------- ICP and CPD


def test_icp_known_correspondence_is_one_step_to_the_optimum() -> None:
    C, B, _ = point_scene(2, noise_m=1e-3)
    ref = kabsch(C, B)
    r = icp(C, B, correspondence="known", init="random", rng=0)
    assert r.converged and r.iterations == 4  # one step, then three zero steps for the test
    assert abs(r.history["cost"][1] - ref.cost) <= 1e-12 * ref.cost
    assert abs(r.cost - ref.cost) <= 1e-12 * ref.cost


def test_icp_nearest_neighbour_from_a_near_start() -> None:
    C, B, T = point_scene(0)
    perm = np.random.default_rng(0).permutation(len(B))
    R0 = rotation_about([0, 0, 1], 0.05) @ T[:3, :3]
    r = icp(C, B[perm], correspondence="nearest", R0=R0, p0=T[:3, 3] + 0.003, tol=1e-12)
    er, et = _err(r.rotation, r.translation, T)
    assert r.converged and er < 1e-9 and et < 1e-9


def test_icp_nearest_accepts_different_sizes() -> None:
    C, B, T = point_scene(0)
    r = icp(C[:30], B, correspondence="nearest", R0=T[:3, :3], p0=T[:3, 3], tol=1e-12)
    assert r.rms < 1e-9


def test_cpd_recovers_without_correspondences() -> None:
    C, B, T = point_scene(1)
    perm = np.random.default_rng(1).permutation(len(B))
    R0 = rotation_about([1, 0, 1], 0.1) @ T[:3, :3]
    r = cpd(C, B[perm], R0=R0, p0=T[:3, 3] + 0.005, tol=1e-11, max_iterations=2000)
    er, et = _err(r.rotation, r.translation, T)
    assert er < 1e-6 and et < 1e-6
    with pytest.raises(InputError, match="^w:"):
        cpd(C, B, w=1.0)


def test_cpd_with_outlier_weight_runs_and_stops() -> None:
    C, B, _ = point_scene(2, noise_m=1e-3)
    r = cpd(C, B, w=0.1, init="svd", max_iterations=50)
    assert r.iterations <= 50 and len(r.history["sigma2"]) == r.iterations + 1


# ---------------------------------------------------------------- stopping test, dispatch, errors


def test_three_iteration_test_averages_the_last_three_steps() -> None:
    t = ThreeIterationTest(tol=1.0)
    assert not t.push(5.0, 0.0)
    assert t.dR == 5.0
    t.push(1.0, 0.0)
    t.push(0.0, 0.0)
    assert t.dR == pytest.approx(2.0)
    assert t.push(0.0, 0.0)  # (1 + 0 + 0) / 3 < 1
    R = rotation_about([0, 0, 1], 0.2)
    u = ThreeIterationTest(tol=1e-3)
    u.update(np.eye(3), np.zeros(3))
    u.update(R, np.array([0.0, 0.0, 0.3]))
    assert u.dR == pytest.approx(0.1) and u.dp == pytest.approx(0.3)


@pytest.mark.parametrize("method", ["kabsch", "hi", "gd", "icp", "cpd"])
def test_dispatch_and_json(method: str) -> None:
    C, B, T = point_scene(0, depth_m=0.3)
    opts = {} if method == "kabsch" else {"init": "svd"}
    if method == "icp":
        opts["correspondence"] = "known"
    r = register_points(method, C, B, **opts)
    j = r.to_json()
    assert set(j) == {
        "rotation",
        "translation",
        "rms_m",
        "iterations",
        "time_s",
        "converged",
        "status",
    }
    assert np.allclose(j["rotation"], T[:3, :3], atol=1e-6)


BAD = [
    (np.zeros((2, 3)), np.zeros((2, 3)), "camera: expected at least 3 points"),
    (np.eye(3), np.eye(4)[:, :3], "base: has 4 points but camera has 3"),
    (np.zeros((4, 3)), np.eye(4)[:, :3], "camera: points are coincident"),
    (
        np.outer(np.arange(5.0), [1, 2, 3]),
        np.random.default_rng(0).normal(size=(5, 3)),
        "camera: points are collinear",
    ),
    (np.array([[0, 0, 0], [1, 0, 0], [0, 1, np.nan]]), np.eye(3), "camera: contains NaN"),
    (np.ones((3, 2)), np.ones((3, 2)), "camera: expected shape"),
]


@pytest.mark.parametrize("camera,base,msg", BAD)
@pytest.mark.parametrize("method", ["kabsch", "hi", "gd", "icp"])
def test_bad_input_one_line_error(
    camera: np.ndarray, base: np.ndarray, msg: str, method: str
) -> None:
    opts = {"correspondence": "known"} if method == "icp" else {}
    with pytest.raises(InputError) as exc:
        register_points(method, camera, base, **opts)
    assert str(exc.value).startswith(msg) and "\n" not in str(exc.value)


def test_bad_options() -> None:
    C, B, _ = point_scene(0)
    with pytest.raises(InputError, match="^method:"):
        register_points("svd", C, B)
    with pytest.raises(InputError, match="^init:"):
        hi_so3r3(C, B, init="nope")
    with pytest.raises(InputError, match="^R0:"):
        hi_so3r3(C, B, R0=2 * np.eye(3))
    with pytest.raises(InputError, match="^alpha_R:"):
        hi_so3r3(C, B, alpha_R=-1.0)
    with pytest.raises(InputError, match="^correspondence:"):
        icp(C, B, correspondence="guess")
    with pytest.raises(InputError, match="^weights:"):
        kabsch(C, B, weights=-np.ones(len(C)))


@settings(max_examples=15)
@given(seeds, st.floats(0.0, 3e-3))
def test_hi_equivariant_and_optimal_on_random_scenes(seed: int, noise: float) -> None:
    """HI-SO(3)R3 from a random start reaches the closed-form optimum, and moving the base frame by
    M and the camera frame by N moves its result to M T N^-1."""
    rng = np.random.default_rng(seed)
    C, B, _ = point_scene(seed, noise_m=noise)
    M = make_transform(random_rotation(rng), rng.normal(size=3))
    N = make_transform(random_rotation(rng), rng.normal(size=3))
    a = hi_so3r3(C, B, init="random", rng=seed, tol=1e-12)
    b = hi_so3r3(
        transform_points(N, C), transform_points(M, B), init="random", rng=seed + 1, tol=1e-12
    )
    ref = kabsch(C, B)
    assert a.converged and b.converged
    assert abs(a.cost - ref.cost) <= 1e-9 * ref.cost + 1e-24
    assert np.allclose(b.transform, M @ a.transform @ invert_transform(N), atol=1e-7)
