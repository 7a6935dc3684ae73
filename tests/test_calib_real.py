"""Real data in ../shared (skipped when absent): ReCoDE dVRK points, ViSP Franka poses."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from armhand.core.frames import invert_transform, make_transform, rotation_about
from calib import (
    HandEyePoses,
    calibrate_axxb,
    calibrate_axyb,
    corner_spread,
    gd_se3,
    hi_so3r3,
    icp,
    kabsch,
    load_points,
    load_poses,
    transform_error,
)

pytestmark = pytest.mark.shared


@pytest.fixture(scope="module")
def recode(shared_data: Path) -> tuple[np.ndarray, np.ndarray]:
    d = shared_data / "handeye" / "recode_dvrk_eye_to_hand"
    return load_points(d / "points_in_camera.txt"), load_points(d / "points_in_base.txt")


@pytest.fixture(scope="module")
def visp(shared_data: Path) -> HandEyePoses:
    return load_poses(shared_data / "handeye" / "visp_franka_eye_in_hand" / "poses.json")


def test_recode_kabsch_optimum(recode: tuple[np.ndarray, np.ndarray]) -> None:
    C, B = recode
    r = kabsch(C, B)
    assert len(C) == 50
    assert r.rms * 1e3 == pytest.approx(0.802, abs=5e-4)
    res = np.linalg.norm(C @ r.rotation.T + r.translation - B, axis=1)
    assert res.max() * 1e3 == pytest.approx(1.71, abs=5e-3)


def test_recode_hi_from_random_starts(recode: tuple[np.ndarray, np.ndarray]) -> None:
    C, B = recode
    ref = kabsch(C, B)
    for seed in range(3):
        r = hi_so3r3(C, B, init="random", rng=seed, tol=1e-12)
        assert r.converged
        assert r.rms * 1e3 == pytest.approx(0.802, abs=5e-4)
        assert abs(r.cost - ref.cost) <= 1e-9 * ref.cost


@pytest.mark.slow
def test_recode_gd(recode: tuple[np.ndarray, np.ndarray]) -> None:
    """GD-SE(3) from 20 degrees / 5 cm off the optimum (thin data: slow but sure)."""
    C, B = recode
    ref = kabsch(C, B)
    R0 = rotation_about([1, 2, 3], np.radians(20)) @ ref.rotation
    r = gd_se3(C, B, R0=R0, p0=ref.translation + 0.05, tol=1e-9, time_budget_s=60)
    assert r.converged
    assert r.rms * 1e3 == pytest.approx(0.802, abs=5e-4)


def test_recode_icp_known(recode: tuple[np.ndarray, np.ndarray]) -> None:
    C, B = recode
    r = icp(C, B, correspondence="known", init="random", rng=0)
    assert r.rms * 1e3 == pytest.approx(0.802, abs=5e-4)


def _cv2_poses(p: HandEyePoses) -> tuple[list, list, list, list]:
    G, T = p.gripper_in_base, p.target_in_camera
    return (
        [g[:3, :3] for g in G],
        [g[:3, 3] for g in G],
        [t[:3, :3] for t in T],
        [t[:3, 3] for t in T],
    )


@pytest.mark.parametrize("method", ["park", "horaud", "andreff", "daniilidis"])
def test_visp_axxb_agrees_with_opencv(visp: HandEyePoses, method: str) -> None:
    cv2 = pytest.importorskip("cv2")
    flag = getattr(cv2, f"CALIB_HAND_EYE_{method.upper()}")
    R, t = cv2.calibrateHandEye(*_cv2_poses(visp), method=flag)
    X_cv = make_transform(R, np.asarray(t).ravel())
    X = calibrate_axxb(visp, method=method).X
    er, et = transform_error(X, X_cv)
    assert np.degrees(er) < 0.06 and et < 0.5e-3


def test_visp_tsai_agrees_with_opencv_and_park(visp: HandEyePoses) -> None:
    """Tsai with motions of 120 degrees or more left out (the poses include motions up to 168
    degrees) agrees with OpenCV's TSAI; Tsai and Park then differ by about 0.25 deg on this
    real data (OpenCV's two differ by the same), so only a loose bound holds between them."""
    cv2 = pytest.importorskip("cv2")
    R, t = cv2.calibrateHandEye(*_cv2_poses(visp), method=cv2.CALIB_HAND_EYE_TSAI)
    X = calibrate_axxb(visp, method="tsai").X
    er, et = transform_error(X, make_transform(R, np.asarray(t).ravel()))
    assert np.degrees(er) < 0.06 and et < 0.5e-3
    er, et = transform_error(X, calibrate_axxb(visp, method="park").X)
    assert np.degrees(er) < 0.4 and et < 3e-3


@pytest.mark.parametrize("method", ["shah", "li"])
def test_visp_axyb_agrees_with_opencv(visp: HandEyePoses, method: str) -> None:
    cv2 = pytest.importorskip("cv2")
    G, T = visp.gripper_in_base, visp.target_in_camera
    Hi = [invert_transform(g) for g in G]
    out = cv2.calibrateRobotWorldHandEye(
        [t[:3, :3] for t in T],
        [t[:3, 3] for t in T],
        [h[:3, :3] for h in Hi],
        [h[:3, 3] for h in Hi],
        method=getattr(cv2, f"CALIB_ROBOT_WORLD_HAND_EYE_{method.upper()}"),
    )
    base_in_target = make_transform(out[0], np.asarray(out[1]).ravel())
    gripper_in_camera = make_transform(out[2], np.asarray(out[3]).ravel())
    r = calibrate_axyb(visp, method=method)
    assert r.Y is not None
    pairs = ((r.X, invert_transform(gripper_in_camera)), (r.Y, invert_transform(base_in_target)))
    for mine, theirs in pairs:
        er, et = transform_error(mine, theirs)
        assert np.degrees(er) < 0.06 and et < 0.5e-3


SPREAD_MM = {
    "tsai": (4.7, 4.9),
    "park": (4.7, 4.9),
    "horaud": (4.7, 4.9),
    "daniilidis": (4.7, 4.9),
    "shah": (4.7, 4.9),
    "andreff": (5.5, 6.5),  # simultaneous linear solve: biased translation (OpenCV: 5.98 mm)
    "li": (15.0, 25.0),  # likewise, translations kept from the 24-unknown solve, as OpenCV
}


@pytest.mark.parametrize("method", list(SPREAD_MM))
def test_visp_corners_in_base_spread(visp: HandEyePoses, method: str) -> None:
    """The 54 corners of the fixed board, mapped to the base through each pose, spread ~4.8 mm."""
    if method in ("shah", "li"):
        res = calibrate_axyb(visp, method=method)
    else:
        res = calibrate_axxb(visp, method=method)
    s = corner_spread(visp.gripper_in_base, res.X, visp.corners_in_camera) * 1e3
    lo, hi = SPREAD_MM[method]
    assert lo < s < hi
    assert len(visp.corners_in_camera) == 8 and visp.corners_in_camera[0].shape == (54, 3)
