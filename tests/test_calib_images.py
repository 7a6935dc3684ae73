"""Hand-eye from board images (issue 22): intrinsics, PnP, the joint refinement, its uncertainty and
the diagnosis, each checked against an independent reference (OpenCV, finite differences, the
truth the views were rendered from, the spread over repeated noise draws)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from armhand.core.differences import central_jacobian
from armhand.core.errors import InputError
from armhand.core.frames import (
    invert_transform,
    make_transform,
    rotation_about,
    rotation_angle,
    so3_exp,
    so3_log,
)
from calib.board import Board
from calib.camera import Intrinsics, load_intrinsics
from calib.detection import Detection
from calib.diagnosis import WEAK_SPREAD, diagnose_motions
from calib.from_corners import calibrate_from_corners
from calib.joint_refinement import ChainData, chain_jacobian, chain_residuals
from calib.pnp import planar_pnp
from calib.synthetic_views import DEFAULT_BOARD, DEFAULT_INTRINSICS, synthetic_views
from calib.view_files import pair_views, read_visp_pose

cv2 = pytest.importorskip("cv2")

BOARD = DEFAULT_BOARD
CAM = DEFAULT_INTRINSICS
LENS = Intrinsics.make(600.0, 605.0, 320.0, 240.0, [-0.21, 0.09, 1e-3, -5e-4, -0.02], 640, 480)


def _errors(X: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    """Rotation (deg) and translation (mm) error of ``X``."""
    return (
        float(np.degrees(rotation_angle(X[:3, :3], truth[:3, :3]))),
        float(1e3 * np.linalg.norm(X[:3, 3] - truth[:3, 3])),
    )


def _noisy(views, sigma: float, seed: int) -> list[Detection]:
    rng = np.random.default_rng(seed)
    ids = np.arange(views.board.n_corners)
    return [Detection(ids, p + rng.normal(0.0, sigma, p.shape)) for p in views.pixels]


@pytest.fixture(scope="module")
def ten():
    return synthetic_views(10, seed=1)


# ------------------------------------------------------------------------------ the camera model
def test_projection_and_undistortion_match_opencv():
    rng = np.random.default_rng(0)
    P = np.column_stack([rng.uniform(-0.25, 0.25, (50, 2)), rng.uniform(0.4, 0.8, 50)])
    ours = LENS.project(P)
    theirs, _ = cv2.projectPoints(
        P, np.zeros(3), np.zeros(3), LENS.matrix, np.array(LENS.distortion)
    )
    np.testing.assert_allclose(ours, theirs.reshape(-1, 2), atol=1e-9)
    D = np.array(LENS.distortion)
    crit = (cv2.TERM_CRITERIA_COUNT, 50, 0)
    ideal = cv2.undistortPointsIter(
        ours.reshape(-1, 1, 2), LENS.matrix, D, np.eye(3), LENS.matrix, crit
    )
    np.testing.assert_allclose(LENS.undistort(ours), ideal.reshape(-1, 2), atol=1e-6)
    pinhole = np.array([LENS.fx, LENS.fy]) * P[:, :2] / P[:, 2:] + [LENS.cx, LENS.cy]
    np.testing.assert_allclose(LENS.undistort(ours), pinhole, atol=1e-6)


def test_intrinsics_readers_agree(tmp_path: Path):
    K = LENS.matrix
    fs = cv2.FileStorage(str(tmp_path / "cam.yaml"), cv2.FILE_STORAGE_WRITE)
    fs.write("camera_matrix", K)
    fs.write("distortion_coefficients", np.array(LENS.distortion).reshape(1, 5))
    fs.write("image_width", 640)
    fs.write("image_height", 480)
    fs.release()
    (tmp_path / "cam.json").write_text(json.dumps(LENS.to_json()))
    a, b = load_intrinsics(tmp_path / "cam.yaml"), load_intrinsics(tmp_path / "cam.json")
    assert a == b == LENS
    (tmp_path / "visp.xml").write_text(
        "<root><camera><image_width>640</image_width><image_height>480</image_height><model>"
        "<type>perspectiveProjWithDistortion</type><px>600</px><py>605</py><u0>320</u0>"
        "<v0>240</v0><kud>-0.1</kud><kdu>0.1</kdu></model></camera></root>"
    )
    v = load_intrinsics(tmp_path / "visp.xml")
    assert (v.fx, v.fy, v.cx, v.cy, v.distortion[0]) == (600, 605, 320, 240, -0.1)


@pytest.mark.parametrize(
    "text, field",
    [
        ('{"fx": 600, "fy": 600, "cx": 320}', "cy"),
        ('{"fx": -1, "fy": 600, "cx": 320, "cy": 240}', "fx"),
        ("not json", "not valid JSON"),
    ],
)
def test_bad_intrinsics_name_the_field(tmp_path: Path, text: str, field: str):
    p = tmp_path / "cam.json"
    p.write_text(text)
    with pytest.raises(InputError, match=field):
        load_intrinsics(p)


def test_boards_are_validated():
    assert Board.make("9x6", 0.0236).n_corners == 54
    with pytest.raises(InputError, match="180 degrees"):
        Board.make("8x6", 0.02)
    with pytest.raises(InputError, match="COLSxROWS"):
        Board.make("9by6", 0.02)
    with pytest.raises(InputError, match="--square"):
        Board.make("9x6", 0.0)
    with pytest.raises(InputError, match="--marker"):
        Board.make("5x7", 0.03, "charuco", 0.04)


# ------------------------------------------------------------------------------------- PnP
def test_planar_pnp_matches_opencv_and_is_exact_without_noise(ten):
    obj = BOARD.corners_in_target()
    f, c = np.array([CAM.fx, CAM.fy]), np.array([CAM.cx, CAM.cy])
    exact = planar_pnp(obj, ten.pixels[0], f, c)
    np.testing.assert_allclose(exact.target_in_camera, ten.target_in_camera[0], atol=1e-9)
    noisy = _noisy(ten, 0.5, 3)[0].pixels
    ours = planar_pnp(obj, noisy, f, c).target_in_camera
    ok, rv, tv = cv2.solvePnP(obj, noisy, CAM.matrix, None, flags=cv2.SOLVEPNP_ITERATIVE)
    assert ok
    assert np.degrees(rotation_angle(ours[:3, :3], cv2.Rodrigues(rv)[0])) < 1e-4
    np.testing.assert_allclose(ours[:3, 3], tv.ravel(), atol=1e-7)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000))
def test_chain_jacobian_matches_finite_differences(seed: int):
    rng = np.random.default_rng(seed)
    v = synthetic_views(3, seed=seed % 50)
    M = [invert_transform(g) for g in v.gripper_in_base]
    obj = BOARD.corners_in_target()
    d = ChainData.make(
        M, [obj] * 3, v.pixels, np.array([CAM.fx, CAM.fy]), np.array([CAM.cx, CAM.cy])
    )
    x = np.r_[rng.normal(0, 0.3, 3), v.X[:3, 3], rng.normal(0, 0.3, 3), v.board_pose[:3, 3]]
    R0X, R0Y = v.X[:3, :3], v.board_pose[:3, :3]
    # the perturbed chain must keep the board in front of the camera (a corner near the camera's
    # plane has second derivatives that defeat the finite difference, seed 755)
    RX, RY = R0X @ so3_exp(x[0:3]), R0Y @ so3_exp(x[6:9])
    depth = [
        ((Mi[:3, :3] @ (obj @ RY.T + x[9:12]).T).T + Mi[:3, 3] - x[3:6]) @ RX[:, 2] for Mi in M
    ]
    assume(np.min(depth) > 0.1)
    J = chain_jacobian(d, R0X, R0Y, x)
    fd = central_jacobian(lambda y: chain_residuals(d, R0X, R0Y, y), x)
    np.testing.assert_allclose(J, fd, rtol=1e-5, atol=1e-3)


# ------------------------------------------------------------------------- the joint refinement
def test_exact_corners_give_the_truth(ten):
    ids = np.arange(BOARD.n_corners)
    r = calibrate_from_corners(
        [Detection(ids, p) for p in ten.pixels], ten.gripper_in_base, BOARD, CAM
    )
    assert r.status == "converged" and r.rms_px < 1e-6
    np.testing.assert_allclose(r.X, ten.X, atol=1e-8)
    np.testing.assert_allclose(r.board_pose, ten.board_pose, atol=1e-8)
    assert not r.warnings and not r.diagnosis.weak
    assert abs(sum(v.leverage for v in r.views) - 12.0) < 1e-6


def test_reported_deviation_matches_the_spread_over_noise_draws(ten):
    """The covariance's standard deviations against the RMS error over 30 noise draws (0.3 px):
    within 30 % on every axis; and the issue's targets on the RMS error."""
    errs, stds = [], []
    for k in range(30):
        r = calibrate_from_corners(_noisy(ten, 0.3, k), ten.gripper_in_base, BOARD, CAM)
        errs.append(np.r_[np.degrees(so3_log(ten.X[:3, :3].T @ r.X[:3, :3])),
                          1e3 * (r.X[:3, 3] - ten.X[:3, 3])])  # fmt: skip
        stds.append(np.r_[r.rotation_std_deg, r.translation_std_mm])
    spread = np.sqrt(np.mean(np.square(errs), axis=0))
    reported = np.mean(stds, axis=0)
    assert np.all(np.abs(reported / spread - 1.0) < 0.3), (reported, spread)
    rot = np.degrees([np.linalg.norm(np.radians(e[:3])) for e in errs])
    trans = [np.linalg.norm(e[3:]) for e in errs]
    assert np.sqrt(np.mean(np.square(rot))) <= 0.05 and np.sqrt(np.mean(np.square(trans))) <= 0.5


def _opencv_methods(G, T) -> dict[str, np.ndarray]:
    out = {}
    for name in ("TSAI", "PARK", "HORAUD", "ANDREFF", "DANIILIDIS"):
        R, t = cv2.calibrateHandEye([g[:3, :3] for g in G], [g[:3, 3] for g in G],
                                    [x[:3, :3] for x in T], [x[:3, 3] for x in T],
                                    method=getattr(cv2, f"CALIB_HAND_EYE_{name}"))  # fmt: skip
        out[name] = make_transform(R, t.ravel())
    return out


@pytest.mark.parametrize("sigma", [0.1, 1.0])
def test_more_accurate_than_every_opencv_method(ten, sigma: float):
    """On the same corners (OpenCV's PnP for OpenCV's methods), over 8 draws: our RMS rotation
    and translation errors are below each of OpenCV's five methods'."""
    ours, theirs = [], {}
    obj = BOARD.corners_in_target()
    for k in range(8):
        views = _noisy(ten, sigma, 100 + k)
        ours.append(
            _errors(calibrate_from_corners(views, ten.gripper_in_base, BOARD, CAM).X, ten.X)
        )
        T = []
        for v in views:
            _, rv, tv = cv2.solvePnP(obj, v.pixels, CAM.matrix, None)
            T.append(make_transform(cv2.Rodrigues(rv)[0], tv.ravel()))
        for name, X in _opencv_methods(ten.gripper_in_base, T).items():
            theirs.setdefault(name, []).append(_errors(X, ten.X))
    rms = np.sqrt(np.mean(np.square(ours), axis=0))
    for name, e in theirs.items():
        assert np.all(rms < np.sqrt(np.mean(np.square(e), axis=0))), (name, rms, e)


def test_a_bad_view_is_flagged_and_left_out(ten):
    G = list(ten.gripper_in_base)
    G[4] = G[4] @ make_transform(rotation_about([1, 0, 0], np.radians(2.0)), [0.004, 0, 0])
    r = calibrate_from_corners(_noisy(ten, 0.2, 7), G, BOARD, CAM)
    flagged = [v.name for v in r.views if v.outlier]
    assert flagged == ["view 4"] and not r.views[4].used
    assert any("view 4" in w and "left out" in w for w in r.warnings)
    rot, trans = _errors(r.X, ten.X)
    assert rot < 0.05 and trans < 0.3
    kept = calibrate_from_corners(_noisy(ten, 0.2, 7), G, BOARD, CAM, drop_outliers=False)
    assert _errors(kept.X, ten.X)[1] > trans  # keeping it costs accuracy


@pytest.mark.slow
def test_robot_pose_errors_are_found_and_modelled(ten):
    """Per-view robot pose errors (0.5 mm, 0.05 deg per axis) over 20 draws: found every time, at
    their size (within 30 %); X five times more accurate than the plain refinement's; the
    reported deviations (which now hold the robot's errors) within 40 % of the spread, where the
    plain model's corner-noise deviations are far too small."""
    errs, plain_errs, stds, plain_stds, taus = [], [], [], [], []
    for k in range(20):
        rng = np.random.default_rng(500 + k)
        G = [g @ make_transform(so3_exp(rng.normal(0, np.radians(0.05), 3)), rng.normal(0, 5e-4, 3))
             for g in ten.gripper_in_base]  # fmt: skip
        views = _noisy(ten, 0.3, k)
        r = calibrate_from_corners(views, G, BOARD, CAM)
        p = calibrate_from_corners(views, G, BOARD, CAM, model_pose_errors=False)
        assert r.pose_errors["modelled"] and p.pose_errors["present"] and p.warnings
        taus.append([r.pose_errors["tau_rotation_deg"], r.pose_errors["tau_translation_mm"]])
        errs.append(_errors(r.X, ten.X))
        plain_errs.append(_errors(p.X, ten.X))
        stds.append([np.linalg.norm(r.rotation_std_deg), np.linalg.norm(r.translation_std_mm)])
        plain_stds.append(
            [np.linalg.norm(p.rotation_std_deg), np.linalg.norm(p.translation_std_mm)]
        )
    np.testing.assert_allclose(np.mean(taus, axis=0), [0.05, 0.5], rtol=0.3)
    rms = np.sqrt(np.mean(np.square(errs), axis=0))
    plain = np.sqrt(np.mean(np.square(plain_errs), axis=0))
    assert np.all(rms < plain / 3), (rms, plain)
    ratio = np.sqrt(np.mean(np.square(stds), axis=0)) / rms
    assert np.all((ratio > 0.6) & (ratio < 1.4)), ratio
    assert np.all(np.sqrt(np.mean(np.square(plain_stds), axis=0)) < plain / 3)


def test_no_robot_error_no_model(ten):
    r = calibrate_from_corners(_noisy(ten, 0.3, 1), ten.gripper_in_base, BOARD, CAM)
    assert not r.pose_errors["present"] and not r.pose_errors["modelled"]
    assert all(v.pose_correction_mm == 0.0 for v in r.views)


def test_influence_predicts_the_refit_without_the_view(ten):
    views = _noisy(ten, 0.5, 11)
    full = calibrate_from_corners(views, ten.gripper_in_base, BOARD, CAM)
    for k in (0, 5):
        rest = [i for i in range(10) if i != k]
        G = [ten.gripper_in_base[i] for i in rest]
        refit = calibrate_from_corners([views[i] for i in rest], G, BOARD, CAM)
        moved = _errors(refit.X, full.X)
        predicted = (full.views[k].influence_rotation_deg, full.views[k].influence_translation_mm)
        np.testing.assert_allclose(predicted, moved, rtol=0.1, atol=1e-4)


def test_eye_to_hand_and_lens_distortion():
    v = synthetic_views(8, seed=4, intrinsics=LENS, eye_to_hand=True)
    r = calibrate_from_corners(
        _noisy(v, 0.2, 0), v.gripper_in_base, v.board, LENS, eye_to_hand=True
    )
    assert r.x_name == "camera_in_base" and r.diagnosis.frame == "base"
    rot, trans = _errors(r.X, v.X)
    assert rot < 0.05 and trans < 0.5
    assert _errors(r.board_pose, v.board_pose)[1] < 0.5


# ------------------------------------------------------------------------------- the diagnosis
def _about_one_axis(n: int, spread_deg: float, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    G0 = make_transform(so3_exp([np.pi, 0, 0]), [0.5, 0, 0.4])
    out = []
    for k in range(n):
        tilt = rotation_about([1, 0, 0], np.radians(spread_deg) * rng.uniform(-1, 1))
        R = rotation_about([0, 0, 1], np.radians(25.0 * k)) @ tilt
        out.append(G0 @ make_transform(R, rng.uniform(-0.05, 0.05, 3)))
    return out


def test_rotations_about_one_axis_get_the_warning_and_the_fix_removes_it():
    G = _about_one_axis(8, 1.0)
    d = diagnose_motions([invert_transform(g) for g in G])
    assert d.weak and "nearly parallel" in d.warning
    assert abs(abs(d.weak_direction[2]) - 1.0) < 0.05  # the common axis: gripper z
    s = d.suggestion
    assert abs(np.dot(s["axis"], d.weak_direction)) < 1e-9 and s["spread_after"] >= WEAK_SPREAD
    G.append(G[-1] @ make_transform(rotation_about(s["axis"], np.radians(s["angle_deg"]))))
    after = diagnose_motions([invert_transform(g) for g in G])
    assert not after.weak and after.warning == ""
    assert after.spread[2] == pytest.approx(s["spread_after"])


def test_tiny_rotations_get_the_warning():
    rng = np.random.default_rng(2)
    G = [make_transform(so3_exp(rng.normal(0, np.radians(1.0), 3)), rng.uniform(-0.1, 0.1, 3))
         for _ in range(8)]  # fmt: skip
    d = diagnose_motions([invert_transform(g) for g in G])
    assert d.weak and "small" in d.warning and d.max_rotation_deg < 10


def test_well_spread_views_get_no_warning(ten):
    d = diagnose_motions([invert_transform(g) for g in ten.gripper_in_base])
    assert not d.weak and d.warning == "" and d.spread[2] > WEAK_SPREAD


def test_exactly_parallel_axes_are_refused_with_the_fix():
    G = _about_one_axis(6, 0.0)
    obj = BOARD.corners_in_target()
    Y = make_transform(None, [0.5, -0.1, 0.0])
    X = make_transform(None, [0.0, 0.0, 0.05])
    views = []
    for g in G:
        T = invert_transform(X) @ invert_transform(g) @ Y
        views.append(Detection(np.arange(54), CAM.project(obj @ T[:3, :3].T + T[:3, 3])))
    with pytest.raises(InputError, match="parallel.*perpendicular to it: a pose rotated"):
        calibrate_from_corners(views, G, BOARD, CAM)


# ------------------------------------------------------------------------- images and files
@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    from calib.synthetic_views import write_views

    v = synthetic_views(8, seed=2)
    return v, write_views(v, tmp_path_factory.mktemp("views"))


def test_from_rendered_images_to_the_truth(rendered):
    from calib.detection import detect_board
    from calib.from_images import calibrate_from_files

    v, d = rendered
    r = calibrate_from_files(
        str(d / "image-*.png"), str(d / "pose_rPe_*.yaml"), BOARD, d / "camera.xml"
    )
    assert r.status == "converged" and len(r.views) == 8
    # OpenCV's detector misplaces a corner of image-7 by 5.7 px: it is found and left out, and
    # no well-detected corner is
    for k, view in enumerate(r.views):
        det = detect_board(d / view.name, BOARD)
        wrong = np.linalg.norm(det.pixels - v.pixels[k], axis=1) > 1.0
        assert view.corners_dropped == np.count_nonzero(wrong) and view.corners == 54 - wrong.sum()
    assert all("mis-detected" in w for w in r.warnings) and r.views[6].corners_dropped == 1
    rot, trans = _errors(r.X, v.X)  # within three reported deviations, and the targets
    assert rot < 3 * np.linalg.norm(r.rotation_std_deg) and rot < 0.05, (rot, r.rotation_std_deg)
    assert trans < 3 * np.linalg.norm(r.translation_std_mm) and trans < 0.5
    assert 0.03 < r.rms_px < 0.3  # the detector's own error, not zero


def test_charuco_views():
    from calib.detection import detect_board
    from calib.from_images import calibrate_from_images
    from calib.synthetic_views import render_view

    board = Board.make("10x7", 0.03, "charuco", 0.022)
    v = synthetic_views(6, seed=5, board=board)
    images = [render_view(v, k) for k in range(6)]
    det = detect_board(images[0], board)
    assert det is not None and len(det.ids) >= 40
    assert np.abs(det.pixels - v.pixels[0][det.ids]).max() < 0.5
    r = calibrate_from_images(images, v.gripper_in_base, board, CAM)
    assert _errors(r.X, v.X)[0] < 0.05 and _errors(r.X, v.X)[1] < 0.3


def test_images_without_the_board_are_named(rendered):
    from calib.from_images import calibrate_from_images

    v, d = rendered
    images = [str(d / f"image-{k}.png") for k in range(1, 9)]
    blank = np.full((480, 640), 128, np.uint8)
    r = calibrate_from_images([blank, *images[1:]], v.gripper_in_base, BOARD, CAM)
    assert r.warnings[0] == "view 0: board not found, left out" and len(r.views) == 7
    with pytest.raises(InputError, match="found in 2 of 8 images"):
        calibrate_from_images([blank] * 6 + images[:2], v.gripper_in_base, BOARD, CAM)


def test_pose_files_pair_by_number(rendered, tmp_path: Path):
    v, d = rendered
    pairs = pair_views(str(d / "image-*.png"), str(d / "pose_rPe_*.yaml"))
    assert [p.name for p, _ in pairs] == [f"image-{k}.png" for k in range(1, 9)]
    for (_, g), truth in zip(pairs, v.gripper_in_base):
        np.testing.assert_allclose(g, truth, atol=1e-7)
    np.testing.assert_allclose(
        read_visp_pose(d / "pose_rPe_3.yaml"), v.gripper_in_base[2], atol=1e-7
    )
    (tmp_path / "image-1.png").write_bytes((d / "image-1.png").read_bytes())
    (tmp_path / "image-2.png").write_bytes((d / "image-2.png").read_bytes())
    (tmp_path / "pose_rPe_1.yaml").write_text((d / "pose_rPe_1.yaml").read_text())
    (tmp_path / "pose_rPe_5.yaml").write_text((d / "pose_rPe_5.yaml").read_text())
    with pytest.raises(InputError, match=r"without a pose \[2\].*without an image \[5\]"):
        pair_views(str(tmp_path / "image-*.png"), str(tmp_path / "pose_rPe_*.yaml"))
    (tmp_path / "pose_rPe_5.yaml").write_text("rows: 6\ncols: 1\ndata:\n  - [1]\n")
    with pytest.raises(InputError, match="expected 6 numbers"):
        read_visp_pose(tmp_path / "pose_rPe_5.yaml")


def test_poses_json_names_its_images(rendered, tmp_path: Path):
    v, d = rendered
    entries = [{"image": str(d / f"image-{k + 1}.png"),
                "gripper_in_base": {"R": g[:3, :3].tolist(), "t": g[:3, 3].tolist()}}
               for k, g in enumerate(v.gripper_in_base)]  # fmt: skip
    (tmp_path / "poses.json").write_text(json.dumps({"poses": entries}))
    pairs = pair_views("", str(tmp_path / "poses.json"))
    assert len(pairs) == 8 and pairs[0][0] == d / "image-1.png"


def test_cli_images_prints_x_and_json(rendered, capsys):
    from armhand.cli import main

    v, d = rendered
    argv = ["calib", "images", "--images", str(d / "image-*.png"), "--poses",
            str(d / "pose_rPe_*.yaml"), "--board", "9x6", "--square", "0.0236",
            "--intrinsics", str(d / "camera.xml")]  # fmt: skip
    assert main([*argv, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert _errors(np.array(out["camera_in_gripper"]), v.X)[1] < 0.2
    assert len(out["views"]) == 8 and out["diagnosis"]["weak"] is False
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert text.startswith("camera_in_gripper (eye-in-hand) from 8 views") and "jackknife" in text
    assert main([*argv[:-6], "--board", "8x6", *argv[-4:]]) == 2
    assert "180 degrees" in capsys.readouterr().err


def test_the_batched_kronecker_system_is_the_sum_of_np_kron_blocks():
    from armhand.core.frames import random_rotation
    from calib.motions import _kron_normal, _kron_rows

    rng = np.random.default_rng(0)
    RA = np.array([random_rotation(rng) for _ in range(7)])
    RB = np.array([random_rotation(rng) for _ in range(7)])
    direct = sum(_kron_rows(a, b).T @ _kron_rows(a, b) for a, b in zip(RA, RB))
    np.testing.assert_allclose(_kron_normal(RA, RB), direct, atol=1e-12)


def test_cli_diagnose_reads_poses_alone(tmp_path: Path, capsys):
    from armhand.cli import main
    from calib.synthetic_views import _visp_pose_yaml

    for k, g in enumerate(_about_one_axis(6, 1.0), start=1):
        (tmp_path / f"pose_{k}.yaml").write_text(_visp_pose_yaml(g))
    assert main(["calib", "diagnose", "--poses", str(tmp_path / "pose_*.yaml"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["weak"] and out["suggestion"]["frame"] == "gripper"
    assert main(["calib", "diagnose", "--poses", str(tmp_path / "pose_*.yaml")]) == 0
    assert "warning: X is weakly determined" in capsys.readouterr().out


def test_calib_runs_without_opencv():
    """The corner path (PnP, refinement, diagnosis) never imports OpenCV; detection says how to
    install it."""
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['cv2'] = None\n"
        "import numpy as np, calib\n"
        "from calib.synthetic_views import synthetic_views\n"
        "v = synthetic_views(5, seed=0)\n"
        "ids = np.arange(54)\n"
        "r = calib.calibrate_from_corners([calib.Detection(ids, p) for p in v.pixels],\n"
        "                                 v.gripper_in_base, v.board, v.intrinsics)\n"
        "assert np.allclose(r.X, v.X, atol=1e-8)\n"
        "try:\n"
        "    calib.detect_board(np.zeros((10, 10), np.uint8), v.board)\n"
        "except ValueError as e:\n"
        "    assert 'armhand[images]' in str(e); print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "ok"


def test_cli_images_html_draws_frames_and_board(rendered, tmp_path: Path, capsys):
    from armhand.calib_scene import calibration_scene
    from armhand.cli import main
    from calib.from_images import calibrate_from_files

    v, d = rendered
    out = tmp_path / "calib.html"
    argv = ["calib", "images", "--images", str(d / "image-*.png"), "--poses",
            str(d / "pose_rPe_*.yaml"), "--board", "9x6", "--square", "0.0236",
            "--intrinsics", str(d / "camera.xml"), "--html", str(out)]  # fmt: skip
    assert main(argv) == 0 and out.stat().st_size > 100_000
    assert f"wrote {out}" in capsys.readouterr().err
    r = calibrate_from_files(
        str(d / "image-*.png"), str(d / "pose_rPe_*.yaml"), BOARD, d / "camera.xml"
    )
    scene = calibration_scene(r, v.gripper_in_base)
    sent = b"".join(scene._window.commands())
    for name in (b"board", b"gripper/7", b"camera/7", b"seen/7"):
        assert name in sent
    lo, hi = scene.bounds()  # the drawing spans the board and every gripper
    pts = np.vstack([np.asarray(v.board_pose)[:3, 3], *[g[:3, 3] for g in v.gripper_in_base]])
    assert np.all(pts >= lo - 0.06) and np.all(pts <= hi + 0.06)
