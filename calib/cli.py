"""Command-line sub-commands of ``calib`` (registered by :mod:`armhand.cli`).

* ``armhand calib points --camera FILE --base FILE --method kabsch|hi|gd|icp|cpd [--json]``:
  the transform mapping camera points to base points (2.5)-(2.6) (eye-to-hand ``camera_in_base``).
* ``armhand calib axxb --poses FILE.json --method tsai|park|horaud|andreff|daniilidis|shah|li
  [--json]``: eye-in-hand ``camera_in_gripper`` (plus ``target_in_base`` for shah/li).

Bundled examples: ``calib/examples/camera_points.txt``, ``base_points.txt`` and ``poses.json``.
"""

from __future__ import annotations

import argparse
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


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``armhand calib points`` and ``armhand calib axxb``."""
    from armhand.core.output import COUNT, POSITIVE, SEED

    p = sub.add_parser(
        "calib",
        help="hand-eye calibration: point-set matching and AX=XB / AX=YB (Chapter 2)",
        description="Hand-eye calibration (Chapter 2). 'points': the rigid transform mapping "
        "camera points to base points (2.5)-(2.6), eye-to-hand camera_in_base. 'axxb': "
        "eye-in-hand camera_in_gripper from robot and camera poses (AX=XB, or AX=YB which also "
        "gives target_in_base). Packaged examples: camera_points, base_points, poses "
        "(see armhand examples).",
    )
    cs = p.add_subparsers(dest="calib_command", metavar="SUBCOMMAND")
    pp = cs.add_parser(
        "points",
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
        help="camera-frame points file, or a packaged example (camera_points)",
    )
    pp.add_argument(
        "--base", required=True, help="base-frame points file, or a packaged example (base_points)"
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
        help="seed of every random choice, >= 0 (default: 0, as the API)",
    )
    pp.add_argument(
        "--tol",
        type=POSITIVE,
        default=None,
        help="convergence tolerance sigma (default: the method's own)",
    )
    pp.add_argument(
        "--max-iterations",
        type=COUNT,
        default=None,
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
    pa = cs.add_parser(
        "axxb",
        help="eye-in-hand camera_in_gripper from poses (AX=XB, AX=YB)",
        description="AX=XB (tsai, park, horaud, andreff, daniilidis) or AX=YB (shah, li) from a "
        "poses.json with gripper_in_base and target_in_camera {R, t} per pose.",
        epilog='--json prints {"camera_in_gripper", "target_in_base"} (4x4 transforms, metres; '
        "target_in_base is null for the AX=XB methods).",
    )
    pa.add_argument(
        "--poses", required=True, help="poses.json file, or the packaged example (poses)"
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
