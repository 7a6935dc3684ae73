"""Hand-eye calibration: point sets (2.4, 2.7), AX=XB, AX=YB and the metrics, on synthetic data."""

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
    AXXB_METHODS,
    AXYB_METHODS,
    HandEyePoses,
    SyntheticSetup,
    calibrate_axxb,
    calibrate_axyb,
    corner_spread,
    eye_in_hand,
    eye_to_hand,
    make_synthetic,
    point_scene,
    rae,
    rmce,
    transform_error,
)

EXACT = make_synthetic(SyntheticSetup(n_views=12), seed=3, noise=False)
NOISY = make_synthetic(SyntheticSetup(n_views=30), seed=4)


def _close(T: np.ndarray, T_true: np.ndarray, rot: float, trans: float) -> bool:
    er, et = transform_error(T, T_true)
    return er < rot and et < trans


# ---------------------------------------------------------------- point sets


@pytest.mark.parametrize("combine", ["pooled", "mean"])
@pytest.mark.parametrize("method", ["kabsch", "hi", "icp"])
def test_eye_in_hand_noise_free(method: str, combine: str) -> None:
    d = EXACT
    opts = {} if method == "kabsch" else {"init": "random", "rng": 0, "tol": 1e-13}
    if method == "icp":
        opts["correspondence"] = "known"
    r = eye_in_hand(
        d.gripper_in_base, d.corners_in_camera, d.corners_in_base, method, combine, **opts
    )
    assert _close(r.X, d.camera_in_gripper, 1e-9, 1e-9)
    assert r.frame == "gripper" and "camera_in_gripper" in r.to_json()


def test_eye_in_hand_noisy_is_close_and_pooled_is_least_squares() -> None:
    d = NOISY
    pooled = eye_in_hand(d.gripper_in_base, d.corners_in_camera, d.corners_in_base)
    assert _close(pooled.X, d.camera_in_gripper, np.radians(0.5), 3e-3)

    def cost(X: np.ndarray) -> float:
        return sum(
            float(np.sum((transform_points(G @ X, C) - d.corners_in_base) ** 2))
            for G, C in zip(d.gripper_in_base, d.corners_in_camera)
        )

    c0 = cost(pooled.X)
    rng = np.random.default_rng(0)
    for _ in range(10):  # no nearby X has lower pooled cost
        dX = make_transform(
            rotation_about(rng.normal(size=3), 2e-4), rng.normal(scale=1e-4, size=3)
        )
        assert cost(pooled.X @ dX) > c0
    mean = eye_in_hand(d.gripper_in_base, d.corners_in_camera, d.corners_in_base, combine="mean")
    assert cost(mean.X) >= c0


def test_eye_in_hand_per_pose_base_points_and_errors() -> None:
    d = EXACT
    per_pose = [d.corners_in_base] * len(d.gripper_in_base)
    r = eye_in_hand(d.gripper_in_base, d.corners_in_camera, per_pose)
    assert _close(r.X, d.camera_in_gripper, 1e-9, 1e-9)
    with pytest.raises(InputError, match="^camera_points: has 2 sets"):
        eye_in_hand(d.gripper_in_base, d.corners_in_camera[:2], d.corners_in_base)
    with pytest.raises(InputError, match=r"^camera_points\[0\]: has 53 points"):
        eye_in_hand(d.gripper_in_base[:1], [d.corners_in_camera[0][:53]], d.corners_in_base)
    with pytest.raises(InputError, match="^combine:"):
        eye_in_hand(d.gripper_in_base, d.corners_in_camera, d.corners_in_base, combine="median")


def test_eye_to_hand_is_the_registration() -> None:
    C, B, T = point_scene(5)
    r = eye_to_hand(C, B, "hi", init="random", rng=1, tol=1e-13)
    assert _close(r.X, T, 1e-9, 1e-9) and "camera_in_base" in r.to_json()


# ---------------------------------------------------------------- AX=XB and AX=YB


@pytest.mark.parametrize("method", list(AXXB_METHODS))
@pytest.mark.parametrize("pairing", ["all", "consecutive"])
def test_axxb_exact_recovery(method: str, pairing: str) -> None:
    d = EXACT
    r = calibrate_axxb(d.gripper_in_base, d.target_in_camera, method, pairing)
    assert _close(r.X, d.camera_in_gripper, 1e-9, 1e-9)


@pytest.mark.parametrize("method", list(AXYB_METHODS))
def test_axyb_exact_recovery(method: str) -> None:
    d = EXACT
    r = calibrate_axyb(d.gripper_in_base, d.target_in_camera, method)
    assert _close(r.X, d.camera_in_gripper, 1e-9, 1e-9)
    assert r.Y is not None and _close(r.Y, d.target_in_base, 1e-9, 1e-9)
    assert set(r.to_json()) == {"camera_in_gripper", "target_in_base"}


@settings(max_examples=10)
@given(st.integers(0, 2**32 - 1))
def test_axxb_solvers_agree_on_exact_data_and_are_equivariant(seed: int) -> None:
    """All methods agree on exact data; moving the base frame by M leaves X unchanged, and
    re-mounting the camera by N (camera frame c' = N c) gives X N^-1."""
    rng = np.random.default_rng(seed)
    X = make_transform(random_rotation(rng), rng.normal(scale=0.1, size=3))
    Y = make_transform(random_rotation(rng), rng.normal(size=3))
    G = [make_transform(random_rotation(rng), rng.normal(scale=0.3, size=3)) for _ in range(5)]
    T = [invert_transform(X) @ invert_transform(g) @ Y for g in G]
    M = make_transform(random_rotation(rng), rng.normal(size=3))
    N = make_transform(random_rotation(rng), rng.normal(size=3))
    sols = [calibrate_axxb(G, T, m).X for m in AXXB_METHODS]
    sols += [calibrate_axyb(G, T, m).X for m in AXYB_METHODS]
    for S in sols:
        assert _close(S, sols[0], 1e-8, 1e-8)
    for m in AXXB_METHODS:
        moved = calibrate_axxb([M @ g for g in G], [N @ t for t in T], m).X
        assert _close(moved, X @ invert_transform(N), 1e-8, 1e-8)


def test_axxb_noisy_close_to_truth() -> None:
    d = NOISY
    for m in AXXB_METHODS:
        if m == "andreff":  # the simultaneous linear system is biased in translation
            continue
        r = calibrate_axxb(d.gripper_in_base, d.target_in_camera, m)
        assert _close(r.X, d.camera_in_gripper, np.radians(1.0), 5e-3), m


def test_degenerate_motions_are_detected() -> None:
    rng = np.random.default_rng(0)
    X = make_transform(random_rotation(rng), [0.05, 0.0, 0.1])
    axis = np.array([0.0, 0.0, 1.0])
    G = [make_transform(rotation_about(axis, a), rng.normal(size=3)) for a in (0.0, 0.5, 1.2, 2.0)]
    T = [invert_transform(X) @ invert_transform(g) for g in G]
    for m in [*AXXB_METHODS, *AXYB_METHODS]:
        with pytest.raises(InputError, match="parallel axes"):
            (calibrate_axxb if m in AXXB_METHODS else calibrate_axyb)(G, T, m)
    G2 = [make_transform(np.eye(3), rng.normal(size=3)) for _ in range(4)]  # pure translations
    T2 = [invert_transform(X) @ invert_transform(g) for g in G2]
    with pytest.raises(InputError, match="fewer than 2 motions rotate"):
        calibrate_axxb(G2, T2, "park")


def test_pose_input_errors() -> None:
    d = EXACT
    with pytest.raises(InputError, match="^gripper_in_base: expected at least 3 poses, got 2"):
        calibrate_axxb(d.gripper_in_base[:2], d.target_in_camera[:2], "tsai")
    with pytest.raises(InputError, match="^target_in_camera: has 3 poses"):
        calibrate_axxb(d.gripper_in_base[:4], d.target_in_camera[:3], "park")
    bad = [g.copy() for g in d.gripper_in_base[:4]]
    bad[1][0, 0] = np.nan
    with pytest.raises(InputError, match=r"^gripper_in_base\[1\]: contains NaN"):
        calibrate_axxb(bad, d.target_in_camera[:4], "park")
    with pytest.raises(InputError, match="^method:"):
        calibrate_axxb(d.gripper_in_base, d.target_in_camera, "wu")
    with pytest.raises(InputError, match="^pairing:"):
        calibrate_axxb(d.gripper_in_base, d.target_in_camera, "park", pairing="random")


# ---------------------------------------------------------------- metrics


def test_metrics() -> None:
    d = EXACT
    A, B = HandEyePoses.make(d.gripper_in_base, d.target_in_camera).motions()
    assert rmce(A, B, d.camera_in_gripper) < 1e-12
    wrong = d.camera_in_gripper @ make_transform(np.eye(3), [0.01, 0, 0])
    assert rmce(A, B, wrong) > 1e-4
    # (2.37) by hand for one motion: |A X - X B|_F
    assert rmce(A[:1], B[:1], wrong) == pytest.approx(np.linalg.norm(A[0] @ wrong - wrong @ B[0]))
    P = np.random.default_rng(0).normal(size=(10, 3))
    assert rae(P + [0.003, 0.004, 0], P) == pytest.approx(0.005)
    assert corner_spread(d.gripper_in_base, d.camera_in_gripper, d.corners_in_camera) < 1e-12
    assert corner_spread(d.gripper_in_base, wrong, d.corners_in_camera) > 1e-3
    with pytest.raises(InputError, match="^truth:"):
        rae(P, P[:5])
