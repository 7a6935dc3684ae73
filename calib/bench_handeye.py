"""Benchmark of hand-eye from board images (``armhand bench handeye``; issue 22).

* **Accuracy against noise and view count**: corners of synthetic views (a fresh seeded geometry per
  draw, :func:`calib.synthetic_views.synthetic_views`) with Gaussian noise of 0.1-1 px, 5-20 views:
  the RMS rotation and translation error of our X, beside OpenCV's five ``calibrateHandEye`` methods
  on the same corners (poses from ``cv2.solvePnP``), and the deviations we report (corner-noise
  covariance and jackknife over views) against the actual spread.
* **Robot pose errors**: the same with each gripper pose perturbed (0.1-2 mm and 0.01-0.2 deg
  per axis): ours (the pose-error model where the views show the errors) beside the plain
  refinement and OpenCV, the estimated error size against the truth, the deviations against the
  spread.
* **From images**: 20 rendered views, the whole run (detection to X) timed against OpenCV's own
  pipeline (detection, ``solvePnP``, ``calibrateHandEye``) in the same process, and X's error.
* **Real data** (when ``../shared`` is present): the ViSP Franka images from the raw files: our
  corners against ``poses.json``'s, X, its deviations, and the reprojection of each left-out view
  (:func:`calib.holdout.holdout_rms`) for ours and each OpenCV method.
* **Diagnosis**: rotations about one axis (within 1 degree) get the warning; the suggested motion
  removes it.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from tqdm import tqdm

from armhand.core.arrays import FloatArray
from armhand.core.frames import invert_transform, make_transform, rotation_about, so3_exp, so3_log
from calib.board import Board
from calib.camera import Intrinsics
from calib.detection import Detection, detect_board, require_cv2
from calib.diagnosis import diagnose_motions
from calib.from_corners import calibrate_from_corners
from calib.synthetic_views import DEFAULT_BOARD, DEFAULT_INTRINSICS, synthetic_views

__all__ = ["run", "render", "OPENCV_METHODS", "opencv_hand_eye"]


#: OpenCV's ``calibrateHandEye`` methods.
OPENCV_METHODS = ("TSAI", "PARK", "HORAUD", "ANDREFF", "DANIILIDIS")


def opencv_hand_eye(
    views: Sequence[Detection],
    gripper_in_base: Sequence[FloatArray],
    board: Board,
    intrinsics: Intrinsics,
    method: str,
) -> FloatArray:
    """OpenCV's pipeline: ``solvePnP`` per view, then ``calibrateHandEye(method)``; X (4x4)."""
    cv2 = require_cv2()
    obj = board.corners_in_target()
    D = np.array(intrinsics.distortion)
    Rt, tt = [], []
    for v in views:
        _, rv, tv = cv2.solvePnP(obj[v.ids], v.pixels, intrinsics.matrix, D)
        Rt.append(cv2.Rodrigues(rv)[0])
        tt.append(tv.ravel())
    R, t = cv2.calibrateHandEye(
        [g[:3, :3] for g in gripper_in_base], [g[:3, 3] for g in gripper_in_base], Rt, tt,
        method=getattr(cv2, f"CALIB_HAND_EYE_{method}"),
    )  # fmt: skip
    return make_transform(R, t.ravel())


def _err(X: FloatArray, truth: FloatArray) -> FloatArray:
    """Rotation error vector (deg, X's frame) and translation error (mm)."""
    return np.r_[np.degrees(so3_log(truth[:3, :3].T @ X[:3, :3])), 1e3 * (X[:3, 3] - truth[:3, 3])]


def _rms_norms(E: FloatArray) -> tuple[float, float]:
    return (
        float(np.sqrt(np.mean(np.sum(E[:, :3] ** 2, axis=1)))),
        float(np.sqrt(np.mean(np.sum(E[:, 3:] ** 2, axis=1)))),
    )


def _noisy(pixels: Sequence[FloatArray], sigma: float, rng: np.random.Generator) -> list[Detection]:
    ids = np.arange(DEFAULT_BOARD.n_corners)
    return [Detection(ids, p + rng.normal(0.0, sigma, p.shape)) for p in pixels]


def _cell(n_views: int, sigma: float, draws: int, robot: float = 0.0) -> dict[str, Any]:
    ours, plain, model, jack, taus = [], [], [], [], []
    modelled = 0
    theirs: dict[str, list[FloatArray]] = {m: [] for m in OPENCV_METHODS}
    for k in range(draws):
        v = synthetic_views(n_views, seed=1000 * n_views + k)
        rng = np.random.default_rng(k)
        views = _noisy(v.pixels, sigma, rng)
        G = [
            g @ make_transform(so3_exp(rng.normal(0, np.radians(0.1 * robot), 3)),
                               rng.normal(0, 1e-3 * robot, 3))
            for g in v.gripper_in_base
        ] if robot else v.gripper_in_base  # fmt: skip
        r = calibrate_from_corners(views, G, DEFAULT_BOARD, DEFAULT_INTRINSICS)
        p = calibrate_from_corners(
            views, G, DEFAULT_BOARD, DEFAULT_INTRINSICS, model_pose_errors=False
        )
        ours.append(_err(r.X, v.X))
        plain.append(_err(p.X, v.X))
        modelled += int(r.pose_errors["modelled"])
        taus.append([r.pose_errors["tau_rotation_deg"], r.pose_errors["tau_translation_mm"]])
        model.append(np.r_[r.rotation_std_deg, r.translation_std_mm])
        jack.append(np.r_[r.rotation_std_views_deg, r.translation_std_views_mm])
        for m in OPENCV_METHODS:
            X = opencv_hand_eye(views, G, DEFAULT_BOARD, DEFAULT_INTRINSICS, m)
            theirs[m].append(_err(X, v.X))
    E = np.array(ours)
    return {
        "views": n_views,
        "noise_px": sigma,
        "robot_mm": robot,
        "draws": draws,
        "ours": _rms_norms(E),
        "plain": _rms_norms(np.array(plain)),
        "modelled_share": modelled / draws,
        "tau_mean": np.mean(taus, axis=0).tolist(),
        "opencv": {m: _rms_norms(np.array(e)) for m, e in theirs.items()},
        "spread_axes": np.sqrt(np.mean(E**2, axis=0)).tolist(),
        "model_std_axes": np.sqrt(np.mean(np.square(model), axis=0)).tolist(),
        "jackknife_std_axes": np.sqrt(np.mean(np.square(jack), axis=0)).tolist(),
    }


def _from_images(n_views: int, repeats: int) -> dict[str, Any]:
    from calib.synthetic_views import render_view

    v = synthetic_views(n_views, seed=77)
    images = [render_view(v, k) for k in range(n_views)]
    from calib.from_images import calibrate_from_images

    ours_t, cv_t = [], []
    res = None
    X_cv = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = calibrate_from_images(images, v.gripper_in_base, DEFAULT_BOARD, DEFAULT_INTRINSICS)
        ours_t.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        dets = [detect_board(im, DEFAULT_BOARD) for im in images]
        X_cv = opencv_hand_eye(
            [d for d in dets if d is not None], v.gripper_in_base, DEFAULT_BOARD,
            DEFAULT_INTRINSICS, "DANIILIDIS",
        )  # fmt: skip
        cv_t.append(time.perf_counter() - t0)
    assert res is not None and X_cv is not None
    e, ecv = _err(res.X, v.X), _err(X_cv, v.X)
    return {
        "views": n_views,
        "median_s": float(np.median(ours_t)),
        "opencv_median_s": float(np.median(cv_t)),
        "phases_s": res.phases,
        "rotation_error_deg": float(np.linalg.norm(e[:3])),
        "translation_error_mm": float(np.linalg.norm(e[3:])),
        "opencv_daniilidis_error": [float(np.linalg.norm(ecv[:3])), float(np.linalg.norm(ecv[3:]))],
        "corners_dropped": int(sum(w.corners_dropped for w in res.views)),
        "rms_px": res.rms_px,
    }


def _real() -> dict[str, Any] | None:
    import json

    from armhand.core.objects.catalogue import shared_dir
    from calib.camera import load_intrinsics
    from calib.from_images import calibrate_from_files
    from calib.holdout import holdout_rms
    from calib.view_files import pair_views

    d = shared_dir() / "data" / "handeye" / "visp_franka_eye_in_hand"
    if not (d / "poses.json").is_file():
        return None
    board = Board.make("9x6", 0.0236)
    cam = load_intrinsics(d / "franka_camera.xml")
    imgs, poses = str(d / "franka_image-*.png"), str(d / "franka_pose_rPe_*.yaml")
    t0 = time.perf_counter()
    res = calibrate_from_files(imgs, poses, board, cam)
    wall = time.perf_counter() - t0
    pairs = pair_views(imgs, poses)
    found = [detect_board(str(p), board) for p, _ in pairs]
    views = [v for v in found if v is not None]
    G = [g for (_, g), v in zip(pairs, found) if v is not None]
    ref = json.loads((d / "poses.json").read_text())["poses"]
    corner_diff = max(
        float(np.abs(v.pixels - np.array(e["corners_px"])).max()) for v, e in zip(views, ref)
    )

    def ours(vs: Sequence[Detection], gs: Sequence[FloatArray]) -> FloatArray:
        return calibrate_from_corners(vs, gs, board, cam).X

    def theirs(m: str) -> Any:
        return lambda vs, gs: opencv_hand_eye(vs, gs, board, cam, m)

    def plain(vs: Sequence[Detection], gs: Sequence[FloatArray]) -> FloatArray:
        return calibrate_from_corners(vs, gs, board, cam, model_pose_errors=False).X

    ho = {"ours": holdout_rms(views, G, board, cam, ours)}
    ho["plain"] = holdout_rms(views, G, board, cam, plain)
    for m in OPENCV_METHODS:
        ho[m] = holdout_rms(views, G, board, cam, theirs(m))
    X_cv = {m: opencv_hand_eye(views, G, board, cam, m) for m in OPENCV_METHODS}
    pl = calibrate_from_corners(views, G, board, cam, model_pose_errors=False)
    return {
        "views": len(views),
        "time_s": wall,
        "camera_in_gripper": res.X.tolist(),
        "rms_px": res.rms_px,
        "pnp_rms_px": [v.pnp_rms_px for v in res.views],
        "rotation_std_deg": res.rotation_std_deg.tolist(),
        "translation_std_mm": res.translation_std_mm.tolist(),
        "rotation_std_views_deg": res.rotation_std_views_deg.tolist(),
        "translation_std_views_mm": res.translation_std_views_mm.tolist(),
        "corner_max_diff_px": corner_diff,
        "holdout_rms_px": {
            k: {"mean": float(np.mean(v)), "max": float(np.max(v))} for k, v in ho.items()
        },  # fmt: skip
        "corrected_rms_px": res.corrected_rms_px,
        "pose_errors": res.pose_errors,
        "opencv_vs_ours_sigmas": {
            m: (
                np.abs(_err(X, res.X)) / np.r_[res.rotation_std_deg, res.translation_std_mm]
            ).tolist()
            for m, X in X_cv.items()
        },
        "opencv_vs_plain_sigmas": {
            m: (np.abs(_err(X, pl.X)) / np.r_[pl.rotation_std_deg, pl.translation_std_mm]).tolist()
            for m, X in X_cv.items()
        },
        "diagnosis": res.diagnosis.to_json(),
        "warnings": res.warnings,
    }


def _diagnosis() -> dict[str, Any]:
    rng = np.random.default_rng(0)
    G0 = make_transform(so3_exp([np.pi, 0, 0]), [0.5, 0, 0.4])
    G = []
    for k in range(8):
        tilt = rotation_about([1, 0, 0], np.radians(rng.uniform(-1, 1)))
        R = rotation_about([0, 0, 1], np.radians(25.0 * k)) @ tilt
        G.append(G0 @ make_transform(R, rng.uniform(-0.05, 0.05, 3)))
    before = diagnose_motions([invert_transform(g) for g in G])
    s = before.suggestion
    G.append(G[-1] @ make_transform(rotation_about(s["axis"], np.radians(s["angle_deg"]))))
    after = diagnose_motions([invert_transform(g) for g in G])
    return {"before": before.to_json(), "after": after.to_json()}


def run(quick: bool = False) -> dict[str, Any]:
    """Run the benchmark (``quick``: 3 draws of two cells, < 30 s); JSON-serialisable."""
    draws = 3 if quick else 30
    cells = [(10, 0.3)] if quick else [(v, s) for v in (5, 10, 20) for s in (0.1, 0.3, 1.0)]
    grid = [_cell(v, s, draws) for v, s in tqdm(cells, desc="hand-eye grid", leave=False)]
    result: dict[str, Any] = {
        "grid": grid,
        "robot": [
            _cell(10, 0.3, draws, robot=r)
            for r in tqdm((0.1, 0.5, 2.0) if not quick else (0.5,), desc="robot", leave=False)
        ],
        "images": _from_images(20 if not quick else 6, 5 if not quick else 1),
        "diagnosis": _diagnosis(),
    }
    real = None if quick else _real()
    if real is not None:
        result["visp"] = real
    return result


def _pair(x: Sequence[float]) -> str:
    return f"{x[0]:.3f} / {x[1]:.3f}"


def _opencv_header(*first: str) -> list[str]:
    """The two header lines of a Markdown table whose columns are ``first`` then
    :data:`OPENCV_METHODS` (an empty name gives an empty header cell ``| |``)."""
    cols = [*first, *OPENCV_METHODS]
    return [
        "|" + "|".join(f" {c} " if c else " " for c in cols) + "|",
        "|" + "---|" * len(cols),
    ]


def render(result: dict[str, Any]) -> str:
    """The Markdown section ``## Hand-eye from board images``."""
    L = ["## Hand-eye from board images (issue 22)", ""]
    L += _grid_lines(result["grid"])
    L += _robot_error_lines(result)
    L += _deviation_lines(result)
    L += _images_lines(result["images"])
    L += _diagnosis_lines(result["diagnosis"])
    v = result.get("visp")
    if v is not None:
        L += _visp_lines(v)
    return "\n".join(L) + "\n"


def _grid_lines(grid: list[dict[str, Any]]) -> list[str]:
    """The synthetic grid (views x corner noise): ours beside every OpenCV method."""
    L = [
        "Synthetic corners (a new seeded view geometry per draw, 9x6 board of 23.6 mm, 640x480 "
        "camera at 0.28-0.42 m, tilts up to 45 deg): RMS rotation error (deg) / translation "
        "error (mm) of X over the draws. Ours: PnP, AX=XB start, joint refinement of X and the "
        "board pose on the reprojection error; OpenCV: `solvePnP` then `calibrateHandEye`. "
        "Target (issue 22): at 10 views and 0.3 px, <= 0.05 deg and <= 0.5 mm, and below every "
        "OpenCV method at every noise level.",
        "",
        *_opencv_header("views", "noise px", "draws", "ours"),
    ]
    for c in grid:
        cv = " | ".join(_pair(c["opencv"][m]) for m in OPENCV_METHODS)
        ours = _pair(c["ours"])
        L.append(f"| {c['views']} | {c['noise_px']} | {c['draws']} | **{ours}** | {cv} |")
    return L


def _robot_error_lines(result: dict[str, Any]) -> list[str]:
    """How often the pose-error model switched itself on without robot errors, and the table
    with robot pose errors: ours, the plain refinement and OpenCV."""
    on = sum(round(c["modelled_share"] * c["draws"]) for c in result["grid"])
    total = sum(c["draws"] for c in result["grid"])
    L = [
        "",
        f"Without robot errors the pose-error model switched itself on in {on} of these {total} "
        "draws (a false alarm costs time, not accuracy).",
        "",
        "With robot pose errors (each gripper pose perturbed by the given per-axis deviations; 10 "
        "views, 0.3 px): ours (the pose errors modelled when the views show them: share of the "
        "draws), the plain reprojection refinement, and OpenCV; the estimated error size beside "
        "the truth.",
        "",
        *_opencv_header("robot error", "modelled", "estimated", "ours", "plain"),
    ]
    for c in result["robot"]:
        cv = " | ".join(_pair(c["opencv"][m]) for m in OPENCV_METHODS)
        L.append(
            f"| {c['robot_mm']} mm, {0.1 * c['robot_mm']:.2g} deg | {c['modelled_share']:.0%} | "
            f"{c['tau_mean'][1]:.2f} mm, {c['tau_mean'][0]:.3f} deg | {_pair(c['ours'])} | "
            f"{_pair(c['plain'])} | {cv} |"
        )
    return L


def _deviation_lines(result: dict[str, Any]) -> list[str]:
    """The reported standard deviations (model, jackknife) against the spread over the draws, per
    axis of X."""
    L = [
        "",
        "Reported standard deviations against the actual spread (RMS over the draws, per axis of "
        "X: rotation x, y, z in deg, translation x, y, z in mm). `model`: the covariance of the "
        "final fit (with the pose errors when they are modelled); `jackknife`: the "
        "leave-one-view-out scatter.",
        "",
        "| views | noise px | robot error | | rx | ry | rz | tx | ty | tz |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in [*result["grid"], *result["robot"]]:
        robot = f"{c['robot_mm']} mm, {0.1 * c['robot_mm']:.2g} deg" if c["robot_mm"] else "none"
        for label, key in (("spread", "spread_axes"), ("model", "model_std_axes"),
                           ("jackknife", "jackknife_std_axes")):  # fmt: skip
            vals = " | ".join(f"{x:.4f}" for x in c[key])
            L.append(f"| {c['views']} | {c['noise_px']} | {robot} | {label} | {vals} |")
    return L


def _images_lines(im: dict[str, Any]) -> list[str]:
    """From images: our pipeline's time by phase and its error, beside OpenCV's pipeline."""
    return [
        "",
        f"**From images** ({im['views']} rendered views, detection to X): "
        f"{im['median_s'] * 1e3:.0f} ms median (target < 1 s; phases "
        + ", ".join(f"{k} {v * 1e3:.0f} ms" for k, v in im["phases_s"].items() if k != "total")
        + f"); OpenCV's pipeline (same detector, `solvePnP`, `calibrateHandEye`): "
        f"{im['opencv_median_s'] * 1e3:.0f} ms (ours takes "
        f"{im['median_s'] / im['opencv_median_s']:.1f}x its time, for the refinement, the "
        "uncertainty and the diagnosis OpenCV does not give). "
        f"Error of X: {im['rotation_error_deg']:.4f} deg / {im['translation_error_mm']:.3f} mm "
        f"(OpenCV Daniilidis {_pair(im['opencv_daniilidis_error'])}); "
        f"{im['corners_dropped']} mis-detected corner(s) left out; RMS {im['rms_px']:.3f} px.",
    ]


def _diagnosis_lines(dg: dict[str, Any]) -> list[str]:
    """The diagnosis of a weakly determining pose set, before and after the suggested pose."""
    b, a = dg["before"], dg["after"]
    return [
        "",
        f"**Diagnosis**: 8 poses rotating about one gripper axis (within 1 deg): spread s3 "
        f'{b["spread"][2]:.4f}, weak = {b["weak"]}: "{b["warning"]}". After adding the '
        f"suggested pose: s3 {a['spread'][2]:.3f}, weak = {a['weak']}.",
    ]


def _visp_lines(v: dict[str, Any]) -> list[str]:
    """The real data (ViSP Franka): chain RMS, pose errors, deviations of X, OpenCV's methods in
    our deviations and the held-out views."""
    ho, pe = v["holdout_rms_px"], v["pose_errors"]
    worst = {m: max(x) for m, x in v["opencv_vs_ours_sigmas"].items()}
    worst_plain = {m: max(x) for m, x in v["opencv_vs_plain_sigmas"].items()}
    return [
        "",
        f"**Real data** (ViSP Franka, {v['views']} images, from the raw files in "
        f"{v['time_s'] * 1e3:.0f} ms): our corners match `poses.json`'s to "
        f"{v['corner_max_diff_px']:.4f} px. Chain RMS {v['rms_px']:.2f} px with the robot's "
        f"poses as given against each view's own PnP "
        f"{min(v['pnp_rms_px']):.2f}-{max(v['pnp_rms_px']):.2f} px: the views show robot "
        f"pose errors of about {pe['tau_translation_mm']:.2f} mm and "
        f"{pe['tau_rotation_deg']:.3f} deg per axis (modelled: {pe['modelled']}; "
        f"{v['corrected_rms_px']:.2f} px with the poses corrected). Deviations of X: rotation "
        + ", ".join(f"{x:.3f}" for x in v["rotation_std_deg"])
        + " deg, translation "
        + ", ".join(f"{x:.2f}" for x in v["translation_std_mm"])
        + " mm (jackknife over views: "
        + ", ".join(f"{x:.3f}" for x in v["rotation_std_views_deg"])
        + " deg, "
        + ", ".join(f"{x:.2f}" for x in v["translation_std_views_mm"])
        + " mm).",
        "",
        "X is unknown here. OpenCV's methods from ours, in our reported deviations (largest "
        "axis), and from the plain refinement in its own (corner-noise) deviations:",
        "",
        *_opencv_header(""),
        "| ours | " + " | ".join(f"{worst[m]:.1f}" for m in OPENCV_METHODS) + " |",
        "| plain | " + " | ".join(f"{worst_plain[m]:.1f}" for m in OPENCV_METHODS) + " |",
        "",
        "Each view predicted by an X calibrated without it (RMS px of its 54 corners, the "
        "board pose refitted for each method's X): every method is limited by the left-out "
        "view's own robot pose error.",
        "",
        *_opencv_header("", "ours", "plain"),
        f"| mean | {ho['ours']['mean']:.2f} | {ho['plain']['mean']:.2f} | "
        + " | ".join(f"{ho[m]['mean']:.2f}" for m in OPENCV_METHODS)
        + " |",
        f"| worst view | {ho['ours']['max']:.2f} | {ho['plain']['max']:.2f} | "
        + " | ".join(f"{ho[m]['max']:.2f}" for m in OPENCV_METHODS)
        + " |",
    ]
