"""``armhand calib``: hand-eye calibration from the command line (the functions are :mod:`calib`'s).

* ``armhand calib points --camera FILE --base FILE --method kabsch|hi|gd|icp|cpd [--json]``:
  the transform mapping camera points to base points (2.5)-(2.6) (eye-to-hand ``camera_in_base``).
* ``armhand calib axxb --poses FILE.json --method tsai|park|horaud|andreff|daniilidis|shah|li
  [--json]``: eye-in-hand ``camera_in_gripper`` (plus ``target_in_base`` for shah/li).

* ``armhand calib images --images GLOB --poses GLOB|FILE.json --board COLSxROWS --square M
  --intrinsics FILE [--eye-to-hand] [--json]``: hand-eye from board images
  (:func:`calib.from_images.calibrate_from_files`): X, the board pose, their uncertainty and the
  diagnosis of the poses.
* ``armhand calib diagnose --poses GLOB|FILE.json [--eye-to-hand] [--json]``: whether the gripper
  poses can determine X, and which motion to add (:func:`calib.diagnosis.diagnose_motions`).
* ``armhand calib render --out DIR [--views N] [--seed S] [--eye-to-hand]``: a synthetic image set
  with a known X (:func:`calib.synthetic_views.write_views`), to try ``calib images`` on.

Bundled examples: ``calib/examples/camera_points.txt``, ``base_points.txt`` and ``poses.json``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

__all__ = ["register"]

# The solver registries' names, listed here so that registering the sub-commands does not import
# the solvers (every ``armhand`` command registers them); a test pins them to the registries
# (calib.methods.POINT_METHODS; calib.axxb.AXXB_METHODS then calib.axyb.AXYB_METHODS).
_POINT_METHODS = ["kabsch", "hi", "gd", "icp", "cpd"]
_AXXB_METHODS = ["tsai", "park", "horaud", "andreff", "daniilidis", "shah", "li"]


def _points(args: argparse.Namespace) -> int:

    from armhand.core.output import emit
    from calib.icp import unpaired_sets
    from calib.io import load_points
    from calib.methods import register_points
    from calib.point_pairs import PointPairs

    C = load_points(args.camera, "--camera")
    B = load_points(args.base, "--base")
    names = (f"--camera ({Path(args.camera).name})", f"--base ({Path(args.base).name})")
    if args.method == "cpd" or (args.method == "icp" and args.correspondence == "nearest"):
        unpaired_sets(C, B, names)
    else:
        PointPairs.make(C, B, names=names)
    opts: dict[str, Any] = {}
    if args.method != "kabsch":
        opts["rng"] = args.seed
        if args.init is not None:
            opts["init"] = args.init
        if args.tol is not None:
            opts["tol"] = args.tol
        if args.max_iterations is not None:
            opts["max_iterations"] = args.max_iterations
        if args.method == "icp":
            opts["correspondence"] = args.correspondence
    reg = register_points(args.method, C, B, **opts)
    out = reg.to_json()
    text = "\n".join(
        [
            f"method {args.method}: rms {reg.rms * 1e3:.4f} mm, {reg.iterations} iterations, "
            f"{reg.time_s * 1e3:.3f} ms, converged {reg.converged}",
            "rotation (camera -> base):",
            *("  " + " ".join(f"{v: .9f}" for v in row) for row in reg.rotation),
            "translation (m): " + " ".join(f"{v:.9f}" for v in reg.translation),
        ]
    )
    emit(out, args.json, text)
    return 0


def _axxb(args: argparse.Namespace) -> int:
    from armhand.core.output import emit
    from calib.axxb import AXXB_METHODS, calibrate_axxb
    from calib.axyb import calibrate_axyb
    from calib.io import load_poses

    poses = load_poses(args.poses)
    if args.method in AXXB_METHODS:
        res = calibrate_axxb(poses, method=args.method, pairing=args.pairing)
    else:
        res = calibrate_axyb(poses, method=args.method)
    out = res.to_json()
    lines = [f"method {args.method}: camera_in_gripper ="]
    lines += ["  " + " ".join(f"{v: .9f}" for v in row) for row in res.X]
    if res.Y is not None:
        lines.append("target_in_base =")
        lines += ["  " + " ".join(f"{v: .9f}" for v in row) for row in res.Y]
    emit(out, args.json, "\n".join(lines))
    return 0


def _fmt_vec(v: Any, scale: float = 1.0, digits: int = 2) -> str:
    return "(" + ", ".join(f"{x * scale:.{digits}f}" for x in v) + ")"


def _pose_error_line(res: Any) -> str:
    pe = res.pose_errors
    if not pe["present"]:
        return (
            f"reprojection RMS {res.rms_px:.2f} px through the chain; no robot pose error shows "
            f"beyond the PnP noise ({pe['pnp_rotation_deg']:.3f} deg, "
            f"{pe['pnp_translation_mm']:.2f} mm per axis)"
        )
    how = "modelled" if pe["modelled"] else "NOT modelled"
    return (
        f"robot pose errors: about {pe['tau_rotation_deg']:.3f} deg and "
        f"{pe['tau_translation_mm']:.2f} mm per axis (the PnP noise: "
        f"{pe['pnp_rotation_deg']:.3f} deg, {pe['pnp_translation_mm']:.2f} mm), {how}; "
        f"reprojection RMS {res.rms_px:.2f} px with the robot's poses as given, "
        f"{res.corrected_rms_px:.2f} px with them corrected"
    )


def _images_text(res: Any) -> str:
    used = [v for v in res.views if v.used]
    setup = "eye-to-hand" if res.eye_to_hand else "eye-in-hand"
    lines = [
        f"{res.x_name} ({setup}) from {len(used)} views, {res.board.label()}: {res.status}, "
        f"{res.evaluations} evaluations, {res.time_s:.2f} s",
        *("  " + " ".join(f"{v: .6f}" for v in row) for row in res.X),
        f"standard deviations about X's axes: rotation {_fmt_vec(res.rotation_std_deg, digits=3)}"
        f" deg, translation {_fmt_vec(res.translation_std_mm)} mm (jackknife over views: "
        f"{_fmt_vec(res.rotation_std_views_deg, digits=3)} deg, "
        f"{_fmt_vec(res.translation_std_views_mm)} mm)",
        _pose_error_line(res),
        "per view: corners, reprojection RMS px (its own PnP; through the chain), leverage, how "
        "far X moves without it, its robot pose correction:",
        "  view                      corners    PnP  chain  leverage   X moves deg    mm"
        "  correction deg    mm",
    ]
    for v in res.views:
        flag = " outlier" if v.outlier else ""
        flag += "" if v.used else ", not used"
        lines.append(
            f"  {v.name[:24]:<24} {v.corners:>8} {v.pnp_rms_px:>6.2f} {v.rms_px:>6.2f} "
            f"{v.leverage:>9.2f} {v.influence_rotation_deg:>13.3f} "
            f"{v.influence_translation_mm:>5.2f} {v.pose_correction_deg:>15.3f} "
            f"{v.pose_correction_mm:>5.2f}{flag}"
        )
    d = res.diagnosis
    cond = f"{d.condition:.1f}" if d.condition != float("inf") else "inf"
    lines.append(
        f"poses: {d.n_poses}, largest relative rotation {d.max_rotation_deg:.1f} deg, axes up to "
        f"{d.max_axis_angle_deg:.1f} deg apart, spread s3 {d.spread[2]:.3f} (condition {cond})"
    )
    starts = ", ".join(
        f"{k} {v['rms_px']:.2f} px" if "rms_px" in v else f"{k} refused"
        for k, v in res.start.items()
    )
    lines.append(f"start: {res.start_method} (AX=XB methods' RMS: {starts})")
    lines += [f"warning: {w}" for w in res.warnings]
    return "\n".join(lines)


def _images(args: argparse.Namespace) -> int:
    from armhand.core.output import emit
    from calib.board import Board
    from calib.from_images import calibrate_from_files

    if args.html:
        from armhand.viewer import html_output_path

        html_output_path("--html", args.html)  # a missing folder fails before the work
    board = Board.make(args.board, args.square, args.board_kind, args.marker, args.dictionary)
    res = calibrate_from_files(
        args.image_glob, args.view_poses, board, args.intrinsics, args.eye_to_hand, args.loss,
        not args.keep_outliers, not args.no_pose_errors,
    )  # fmt: skip
    emit(res.to_json(), args.json, _images_text(res))
    if args.html:
        from armhand.calib_scene import calibration_scene
        from calib.view_files import pair_views

        by_name = {p.name: g for p, g in pair_views(args.image_glob, args.view_poses)}
        G = [by_name[v.name] for v in res.views]  # the views with the board
        path = calibration_scene(res, G).to_html(args.html)
        print(f"armhand: wrote {path}", file=sys.stderr)
    return 0


def _diagnose(args: argparse.Namespace) -> int:
    from armhand.core.errors import InputError
    from armhand.core.frames import invert_transform
    from armhand.core.output import emit
    from calib.diagnosis import diagnose_motions
    from calib.view_files import load_gripper_poses

    G = load_gripper_poses(args.view_poses)
    if len(G) < 3:
        raise InputError("--poses", f"expected at least 3 poses, got {len(G)}")
    M = [g if args.eye_to_hand else invert_transform(g) for g in G]
    d = diagnose_motions(M, "base" if args.eye_to_hand else "gripper")
    cond = f"{d.condition:.1f}" if d.condition != float("inf") else "inf"
    text = (
        f"{d.n_poses} poses, {d.n_motions} motions: largest relative rotation "
        f"{d.max_rotation_deg:.1f} deg, axes up to {d.max_axis_angle_deg:.1f} deg apart, spread "
        f"{d.spread[0]:.3f} / {d.spread[1]:.3f} / {d.spread[2]:.3f} (condition {cond})\n"
        + (f"warning: {d.warning}" if d.weak else "X is well determined by these poses")
    )
    emit(d.to_json(), args.json, text)
    return 0


def _render(args: argparse.Namespace) -> int:
    import sys

    from calib.board import Board
    from calib.synthetic_views import DEFAULT_BOARD, synthetic_views, write_views

    board = DEFAULT_BOARD
    if args.board_kind == "charuco":
        board = Board.make("10x7", 0.03, "charuco", 0.022)
    views = synthetic_views(args.views, args.seed, board, eye_to_hand=args.eye_to_hand)
    out = write_views(views, args.out, args.noise, args.seed)
    size = f"{board.cols}x{board.rows}"
    extra = f" --board-kind charuco --marker {board.marker}" if board.kind == "charuco" else ""
    print(
        f"armhand: wrote {args.views} views of a {board.label()} into {out} (truth.json holds "
        f"the true X); calibrate them with:\n  armhand calib images --images '{out}/image-*.png' "
        f"--poses '{out}/pose_rPe_*.yaml' --board {size} --square {board.square} "
        f"--intrinsics {out}/camera.xml{extra}" + (" --eye-to-hand" if args.eye_to_hand else ""),
        file=sys.stderr,
    )
    return 0


def _register_images(cs: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``armhand calib images``, ``diagnose`` and ``render``."""
    _register_images_command(cs)
    _register_diagnose(cs)
    _register_render(cs)


def _register_images_command(cs: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``armhand calib images``."""
    pi = cs.add_parser(
        "images",
        synopsis="--poses GLOB|JSON --board COLSxROWS --square M --intrinsics PATH [options]",
        example="armhand calib images --images 'views/image-*.png' --poses "
        "'views/pose_rPe_*.yaml' --board 9x6 --square 0.0236 --intrinsics views/camera.xml",
        help="hand-eye from images of a calibration board and the gripper poses",
        description="Hand-eye calibration from images: the board's corners are detected "
        "(OpenCV, sub-pixel), each view's board pose found (PnP), X started by the best AX=XB "
        "method, then X and the board pose refined together on the reprojection error of every "
        "corner (robust loss; outlier views flagged and left out), with each view's robot pose "
        "corrected under a prior of the size the views show when they show pose errors. Prints "
        "X, its standard "
        "deviations, each view's residual, leverage and influence, and the diagnosis of the "
        "poses (which motion to add when X is weakly determined). Images and ViSP pose files "
        "pair by the last number in their names. Try it on synthetic views: armhand calib "
        "render --out views. Needs OpenCV: pip install 'armhand[images]'.",
        epilog='--json prints {"camera_in_gripper", "target_in_base", "setup", "status", '
        '"rms_px", "corrected_rms_px", "evaluations", "rotation_std_deg", '
        '"translation_std_mm", "rotation_std_views_deg", "translation_std_views_mm", '
        '"covariance", "views": [{"name", "corners", "corners_dropped", "pnp_rms_px", '
        '"rms_px", "leverage", "influence_rotation_deg", "influence_translation_mm", '
        '"outlier", "used", "pose_correction_deg", "pose_correction_mm", "pose_score", '
        '"target_in_camera"}, ...], '
        '"diagnosis": {"n_poses", "n_motions", "max_rotation_deg", '
        '"max_axis_angle_deg", "spread", "condition", "weak_direction", "frame", '
        '"rotation_gap", "weak", "warning", "suggestion"}, "start", "start_method", '
        '"pose_errors": {"modelled", "present", "tau_rotation_deg", "tau_translation_mm", '
        '"pnp_rotation_deg", "pnp_translation_mm"}, "warnings", "time_s", "phases", "board"} (4x4 '
        "transforms in metres; X_in_Y maps X coordinates to Y; with --eye-to-hand the first two "
        "are camera_in_base and target_in_gripper).",
    )
    pi.add_argument(
        "--images", dest="image_glob", default="", metavar="GLOB",
        help="the images, a quoted glob such as 'DIR/image-*.png' (default: the images a "
        "poses JSON names)",
    )  # fmt: skip
    pi.add_argument(
        "--poses", dest="view_poses", required=True, metavar="GLOB|JSON",
        help="gripper_in_base per image: ViSP pose files, a quoted glob such as "
        "'DIR/pose_rPe_*.yaml' (translation m, theta-u rad), or a JSON "
        '{"poses": [{"image", "gripper_in_base": {"R", "t"}}]} like the ViSP data\'s poses.json',
    )  # fmt: skip
    _images_board_arguments(pi)
    _images_fit_arguments(pi)
    pi.set_defaults(func=_images)


def _images_board_arguments(pi: argparse.ArgumentParser) -> None:
    """``calib images``'s board and camera: the board's geometry and kind, the intrinsics, and
    where the camera sits (``--eye-to-hand``)."""
    from armhand.core.output import POSITIVE

    pi.add_argument(
        "--board", required=True, metavar="COLSxROWS",
        help="chessboard: inner corners per row x per column, e.g. 9x6; ChArUco: squares",
    )  # fmt: skip
    pi.add_argument("--square", required=True, type=POSITIVE, metavar="M",
                    help="side of a board square, metres (e.g. 0.0236)")  # fmt: skip
    pi.add_argument(
        "--intrinsics", required=True, metavar="PATH",
        help="camera intrinsics: ViSP camera XML, OpenCV FileStorage YAML/XML (camera_matrix, "
        "distortion_coefficients) or JSON {fx, fy, cx, cy, distortion}",
    )  # fmt: skip
    pi.add_argument(
        "--eye-to-hand",
        action="store_true",
        help="a fixed camera and the board on the gripper (X = camera_in_base)",
    )
    pi.add_argument("--board-kind", choices=["chessboard", "charuco"], default="chessboard",
                    help="the board (default: chessboard)")  # fmt: skip
    pi.add_argument("--marker", type=POSITIVE, default=None, metavar="M",
                    help="ChArUco marker side, metres (default: 0.75 of the square)")  # fmt: skip
    pi.add_argument(
        "--dictionary",
        default="DICT_4X4_50",
        metavar="NAME",
        help="ChArUco ArUco dictionary, an OpenCV name (default: DICT_4X4_50)",
    )


def _images_fit_arguments(pi: argparse.ArgumentParser) -> None:
    """``calib images``'s refinement (loss, pose errors, outliers) and output (``--json``,
    ``--html``)."""
    pi.add_argument(
        "--loss", choices=["soft_l1", "huber", "cauchy", "arctan", "linear"], default="soft_l1",
        help="robust loss of the refinement, scale 1 px (default: soft_l1)",
    )  # fmt: skip
    pi.add_argument(
        "--no-pose-errors",
        action="store_true",
        help="never model the robot's pose errors (default: modelled when the views show them)",
    )
    pi.add_argument("--keep-outliers", action="store_true",
                    help="keep outlier views in the final fit (default: left out)")  # fmt: skip
    pi.add_argument("--json", action="store_true", help="print JSON")
    pi.add_argument(
        "--html",
        metavar="PATH",
        default=None,
        help="also write a meshcat page of the calibration: the gripper and camera frames, the "
        "board as calibrated and as each view saw it (default: none)",
    )


def _register_diagnose(cs: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``armhand calib diagnose``."""
    pd = cs.add_parser(
        "diagnose",
        synopsis="--poses GLOB|JSON [--eye-to-hand] [--json]",
        example="armhand calib diagnose --poses 'views/pose_rPe_*.yaml'",
        help="can these gripper poses determine X? (before taking images)",
        description="The spread of the relative motions of the gripper poses (their largest "
        "rotation, how far their axes are apart, the conditioning s1/s3 of the rotation and "
        "translation equations) and, when X would be weakly determined, which motion to add. "
        "The same diagnosis calib images reports; it needs the poses only.",
        epilog='--json prints {"n_poses", "n_motions", "max_rotation_deg", "max_axis_angle_deg", '
        '"spread", "condition", "weak_direction", "frame", "rotation_gap", "weak", "warning", '
        '"suggestion"} (spread: s1 >= s2 >= s3 in [0, 2]; weak when s3 < 0.1; suggestion: '
        '{"axis", "angle_deg", "spread_after", "frame"} or {}).',
    )
    pd.add_argument(
        "--poses", dest="view_poses", required=True, metavar="GLOB|JSON",
        help="gripper_in_base per pose: ViSP pose files (a quoted glob such as "
        "'DIR/pose_rPe_*.yaml') or a poses JSON with gripper_in_base entries",
    )  # fmt: skip
    pd.add_argument(
        "--eye-to-hand",
        action="store_true",
        help="a fixed camera (the motions in the base frame; default: eye-in-hand)",
    )
    pd.add_argument("--json", action="store_true", help="print JSON")
    pd.set_defaults(func=_diagnose)


def _register_render(cs: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``armhand calib render``."""
    from armhand.core.output import COUNT, SEED

    pr = cs.add_parser(
        "render",
        synopsis="--out DIR [--views N] [options]",
        example="armhand calib render --out views",
        help="write synthetic board images with a known X (to try calib images on)",
        description="Write N synthetic views of a board seen by a camera on a gripper (or fixed, "
        "--eye-to-hand) with a known X: image-K.png, pose_rPe_K.yaml (ViSP's layout), camera.xml "
        "and truth.json (the true X and board pose). Prints the calib images command that reads "
        "them. Needs OpenCV.",
    )
    pr.add_argument("--out", required=True, metavar="DIR", help="folder to write (created)")
    pr.add_argument("--views", type=COUNT, default=10, metavar="N",
                    help="number of views (default: 10)")  # fmt: skip
    pr.add_argument("--seed", type=SEED, default=0, metavar="SEED",
                    help="seed of the views (default: 0)")  # fmt: skip
    pr.add_argument("--noise", type=float, default=2.0, metavar="GREY",
                    help="image noise, grey levels (standard deviation; default: 2.0)")  # fmt: skip
    pr.add_argument(
        "--eye-to-hand",
        action="store_true",
        help="a fixed camera, the board on the gripper (default: eye-in-hand)",
    )
    pr.add_argument("--board-kind", choices=["chessboard", "charuco"], default="chessboard",
                    help="chessboard 9x6 of 23.6 mm, or ChArUco 10x7 of 30 mm (default: "
                    "chessboard)")  # fmt: skip
    pr.set_defaults(func=_render)


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``armhand calib points``, ``axxb``, ``images`` and ``render``."""
    p = sub.add_parser(
        "calib",
        synopsis="{points,axxb,images,diagnose,render} [options]",
        example="armhand calib points --camera camera_points --base base_points --json",
        help="hand-eye calibration: point sets, AX=XB / AX=YB, board images (Chapter 2)",
        description="Hand-eye calibration (Chapter 2). 'points': the rigid transform mapping "
        "camera points to base points (2.5)-(2.6), eye-to-hand camera_in_base. 'axxb': "
        "eye-in-hand camera_in_gripper from robot and camera poses (AX=XB, or AX=YB which also "
        "gives target_in_base). 'images': camera_in_gripper (or camera_in_base) from images of "
        "a board and the gripper poses, with its uncertainty and a diagnosis of the poses. "
        "'render': synthetic board images with a known X. Packaged examples: camera_points, "
        "base_points, poses (see armhand examples).",
    )
    cs = p.add_subparsers(dest="calib_command", metavar="SUBCOMMAND")
    _register_points(cs)
    _register_axxb(cs)
    _register_images(cs)


def _register_points(cs: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``armhand calib points``."""
    from armhand.core.output import COUNT, POSITIVE, SEED

    pp = cs.add_parser(
        "points",
        synopsis="--camera PATH --base PATH [--method NAME] [options]",
        example="armhand calib points --camera camera_points --base base_points --method hi --json",
        help="rigid transform mapping camera points to base points",
        description="Registration of corresponding points (files: N x 3, metres; text, CSV or "
        ".npy; row i of both files is the same physical point). Prints the transform that maps "
        "camera points to base points.",
        epilog='--json prints {"rotation", "translation", "rms_m", "iterations", "time_s", '
        '"converged", "status"} (rotation 3x3 and translation in metres: base = R camera + t; '
        "status: converged, max_iterations, max_time, diverged or local_minimum).",
    )
    pp.add_argument(
        "--camera",
        required=True,
        metavar="PATH",
        help="camera-frame points file, or a packaged example (camera_points)",
    )
    pp.add_argument(
        "--base",
        required=True,
        metavar="PATH",
        help="base-frame points file, or a packaged example (base_points)",
    )
    pp.add_argument(
        "--method",
        choices=_POINT_METHODS,
        default="kabsch",
        help="kabsch (closed form), hi (HI-SO(3)R3), gd (GD-SE(3)), icp or cpd",
    )
    pp.add_argument(
        "--init",
        choices=["svd", "random", "identity", "principal_axes"],
        default=None,
        help="initial guess of the iterative methods (default: the method's own, as in the "
        "Python API: svd for hi and gd, principal_axes multistart for icp and cpd)",
    )
    pp.add_argument(
        "--seed",
        type=SEED,
        default=0,
        metavar="SEED",
        help="seed of every random choice, >= 0 (default: 0, as the API)",
    )
    pp.add_argument(
        "--tol",
        type=POSITIVE,
        default=None,
        metavar="SIGMA",
        help="convergence tolerance sigma (default: the method's own)",
    )
    pp.add_argument(
        "--max-iterations",
        type=COUNT,
        default=None,
        metavar="N",
        help="iteration cap N (default: the method's own)",
    )
    pp.add_argument(
        "--correspondence",
        choices=["known", "nearest"],
        default="nearest",
        help="icp only: row correspondences or nearest neighbours (default: nearest, as the API)",
    )
    pp.add_argument("--json", action="store_true", help="print JSON")
    pp.set_defaults(func=_points)


def _register_axxb(cs: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``armhand calib axxb``."""
    pa = cs.add_parser(
        "axxb",
        synopsis="--poses PATH [--method NAME] [--json]",
        example="armhand calib axxb --poses poses --method tsai --json",
        help="eye-in-hand camera_in_gripper from poses (AX=XB, AX=YB)",
        description="AX=XB (tsai, park, horaud, andreff, daniilidis) or AX=YB (shah, li) from a "
        "poses.json with gripper_in_base and target_in_camera {R, t} per pose.",
        epilog='--json prints {"camera_in_gripper", "target_in_base"} (4x4 transforms, metres; '
        "target_in_base is null for the AX=XB methods).",
    )
    pa.add_argument(
        "--poses",
        required=True,
        metavar="PATH",
        help="poses.json file, or the packaged example (poses)",
    )
    pa.add_argument(
        "--method",
        choices=_AXXB_METHODS,
        default="park",
        help="AX=XB: tsai, park, horaud, andreff, daniilidis; AX=YB: shah, li",
    )
    pa.add_argument(
        "--pairing",
        choices=["all", "consecutive"],
        default="all",
        help="AX=XB motion pairs (default: all i < j, as OpenCV)",
    )
    pa.add_argument("--json", action="store_true", help="print JSON")
    pa.set_defaults(func=_axxb)
