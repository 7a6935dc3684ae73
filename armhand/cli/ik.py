"""``armhand ik``: solve the arm-hand IK for the fingertip targets of a file, optionally with an
object and the table as constraints, and write a meshcat animation of the solve's phases.

What it reads and builds without drawing (target files, the environment) is the IK's own,
:mod:`armhand.ik.files`; the animation is :func:`armhand.ik_scene.ik_scene`.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from armhand.ik.result import IKResult

__all__ = ["register", "JSON_SHAPE", "RESULT_KEYS"]

#: keys of each ``results`` record of ``--json`` (IKResult.to_json less its ``method``)
RESULT_KEYS = (
    "success",
    "status",
    "q",
    "virtual_angle",
    "position_errors_m",
    "normal_errors_rad",
    "iterations",
    "restarts",
    "time_s",
    "within_limits",
    "min_distances",
    "reason",
    "contact_angles_rad",
    "pad_cone_rad",
)

JSON_SHAPE = (
    '--json prints {"robot", "method", "results": [{'
    + ", ".join(f'"{k}"' for k in RESULT_KEYS)
    + "}, ...]}: one record per target, in file order. q: the physical joint values (radians, "
    "the robot's joint order; the best attempt's when the target failed); virtual_angle: the "
    "virtual thumb joint (rad); position_errors_m and normal_errors_rad: per finger, thumb "
    "first (with --pad-cone: the pad centre's error and the angle beyond the cone); "
    "contact_angles_rad: per finger, the angle between the tip normal and its push direction; "
    "pad_cone_rad: the pad cone (null: point contacts); iterations over all phases and "
    "attempts; restarts: attempts after the first; "
    "time_s: the solve's wall time; within_limits: q inside every joint limit (the thesis' "
    "solvers ignore limits); min_distances: obstacle name -> the smallest signed distance (m) "
    "of a checked robot geometry to it, and self -> the smallest over the robot's own "
    "collision pairs ({} without table and object); reason: why a target "
    "failed (empty otherwise)."
)


def _text_line(k: int, res: IKResult) -> str:
    pos = " ".join(f"{1e3 * v:.2f}" for v in res.position_errors_m)
    ang = " ".join(f"{np.degrees(v):.2f}" for v in res.normal_errors_rad)
    dist = ", ".join(f"{name} {d:.3f} m" for name, d in res.min_distances.items())
    return (
        f"target {k}: {res.status}{' (solved)' if res.success else ' (failed)'}, "
        f"{res.iterations} iterations, {res.restarts} restarts, {1e3 * res.time_s:.1f} ms; "
        f"position errors {pos} mm; normal errors {ang} deg; "
        f"{'within' if res.within_limits else 'outside'} the joint limits"
        + (f"; min distances: {dist}" if dist else "")
        + (f"; {res.reason}" if res.reason and not res.success else "")
    )


def _cmd_ik(args: argparse.Namespace) -> int:
    from armhand.cli.kit import load_robot
    from armhand.core.errors import InputError
    from armhand.core.output import dumps, parse_floats
    from armhand.core.validation import as_choice, as_nonnegative, as_positive
    from armhand.ik import available_methods
    from armhand.ik.files import environment, load_targets, object_pose

    method = as_choice("--method", args.method, available_methods())
    if args.html:
        from armhand.viewer import html_output_path

        html_output_path("--html", args.html)  # a missing folder fails now, not after solving
    robot = load_robot(args.robot)
    targets = load_targets(args.targets)
    for t in targets:
        t.check_robot(robot)
    q0 = None
    if args.q0 is not None:
        q0 = robot.check_q(np.array(parse_floats("--q0", args.q0)), "--q0")
    if args.object_pose is not None and args.object is None:
        raise InputError("--object-pose", "given without --object")
    pose = None
    obj = None
    if args.object is not None:
        if args.object_pose is None:
            raise InputError("--object-pose", "required with --object: X,Y,Z,YAW (m, rad)")
        pose = object_pose(parse_floats("--object-pose", args.object_pose, 4))
        from armhand.core.objects import resolve_object

        obj = resolve_object(args.object, field="--object")  # read once: the solve's and the page's
    height = None if args.no_table else float(args.table_height)
    env = environment(obj, pose, height)
    if q0 is not None and method == "qp":  # the thesis' solvers ignore limits and obstacles
        from planning.start import check_start

        placed = None if obj is None or pose is None else obj.transformed(pose)
        q0 = check_start(robot, q0, placed, height, field="--q0")
    kwargs: dict[str, Any] = {
        "tol_position": as_positive("--tol-position", args.tol_position),
        "tol_normal": float(np.radians(as_positive("--tol-normal-deg", args.tol_normal_deg))),
        "seed": int(args.seed),
        "max_restarts": int(args.max_restarts),
        "d_min": as_nonnegative("--d-min", args.d_min),
        "trace": bool(args.html),
    }
    if args.time_budget is not None:
        kwargs["time_budget_s"] = as_positive("--time-budget", args.time_budget)
    if args.pad_cone is not None:
        from armhand.ik.contact import pad_cone_degrees

        kwargs["pad_cone"] = pad_cone_degrees(args.pad_cone, "--pad-cone")
        if method != "qp":
            raise InputError("--pad-cone", f"needs --method qp; {method} has point contacts")
    if kwargs["max_restarts"] < 0:
        raise InputError("--max-restarts", f"must be >= 0, got {args.max_restarts}")
    from armhand.ik.batch import solve_ik_batch

    results = solve_ik_batch(robot, targets, workers=int(args.workers), method=method, q0=q0,
                             environment=env, **kwargs)  # fmt: skip
    if args.html:
        from armhand.ik_scene import ik_scene

        mu = None if args.mu is None else as_nonnegative("--mu", args.mu)
        scene = ik_scene(robot, results, targets, env, obj, pose, mu=mu)
        path = scene.to_html(args.html)
        print(f"armhand: wrote {path}", file=sys.stderr)
    if args.json:
        records = []
        for r in results:
            full = r.to_json()
            records.append({k: full[k] for k in RESULT_KEYS})
        print(dumps({"robot": robot.name, "method": method, "results": records}))
    else:
        for k, r in enumerate(results):
            print(_text_line(k, r))
    return 0 if all(r.success for r in results) else 1


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``ik``."""
    from armhand.cli.kit import add_robot_argument
    from armhand.core.output import COUNT, NONNEGATIVE

    p = sub.add_parser(
        "ik",
        synopsis="--targets FILE [--object NAME|PATH --object-pose X,Y,Z,YAW] [options]",
        example="armhand ik --targets kuka_barrett_targets --json",
        help="arm-hand IK: a configuration putting every fingertip on its target contact",
        description="Solve the arm-hand inverse kinematics for each target of FILE: one "
        "configuration putting every fingertip on its contact point with its contact normal "
        "aligned (within --tol-position and --tol-normal-deg), within the joint limits and "
        "at least --d-min from the table and the object (method qp; the thesis' tfcc, hik, "
        "dls and edlm ignore limits and obstacles, as the thesis does). Exit status 0 when "
        "every target is solved, 1 when some target failed (its record says why), 2 on bad "
        "input.",
        epilog='FILE is JSON: {"targets": [{"points": [[x, y, z], ...], "normals": '
        "[[nx, ny, nz], ...]}, ...]} or one such target object; one point and one unit push "
        "direction (the inward object normal) per finger, thumb first, metres, robot base "
        "frame. Any other key is an error. --targets also takes a packaged example: "
        "kuka_barrett_targets (see armhand examples).\n\n"
        "--html writes a meshcat page replaying each solve: the target contacts, then the "
        "phases of the last attempt (Thumb-First, then the closed chain), then the result; "
        "with the object and the table.\n\n" + JSON_SHAPE,
    )
    add_robot_argument(p)
    p.add_argument(
        "--targets",
        required=True,
        metavar="FILE",
        help="target JSON file (or a packaged example name: kuka_barrett_targets)",
    )
    _solver_arguments(p)
    _scene_arguments(p)
    p.add_argument(
        "--html",
        default=None,
        metavar="PATH",
        help="write a meshcat page replaying the solves here (default: none)",
    )
    p.add_argument(
        "--mu", type=NONNEGATIVE, default=None, metavar="MU",
        help="--html: friction cones of this coefficient at the target contacts (default: none)",
    )  # fmt: skip
    p.add_argument(
        "--workers", type=COUNT, default=1, metavar="N",
        help="solve the targets on N processes (at most the cores; the results are those of "
        "one process; default 1)",
    )  # fmt: skip
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_ik)


def _solver_arguments(p: argparse.ArgumentParser) -> None:
    """The solver's options: ``--method``, the tolerances, ``--q0``, ``--seed``,
    ``--time-budget``, ``--max-restarts``, ``--pad-cone``."""
    from armhand.core.output import FINITE, NONNEGATIVE_INT, POSITIVE, SEED

    p.add_argument(
        "--method",
        default="qp",
        metavar="METHOD",
        help="qp (ours, default), tfcc, hik, dls or edlm (the thesis')",
    )
    p.add_argument(
        "--tol-position",
        type=POSITIVE,
        default=0.005,
        metavar="M",
        help="success tolerance per finger, m",
    )
    p.add_argument(
        "--tol-normal-deg",
        type=POSITIVE,
        default=3.0,
        metavar="DEG",
        help="success tolerance per normal, degrees",
    )
    p.add_argument(
        "--q0",
        default=None,
        metavar="RAD,...",
        help="start configuration, comma-separated radians; with --method qp refused when "
        "outside the joint limits or in collision with the table, the object's convex hull or "
        "itself (default: home)",
    )
    p.add_argument("--seed", type=SEED, default=0, metavar="SEED",
                   help="seed of the random restarts (>= 0)")  # fmt: skip
    p.add_argument(
        "--time-budget",
        type=POSITIVE,
        default=None,
        metavar="S",
        help="seconds per target, restarts included (default: the method's own: qp 1, the "
        "thesis' solvers 30)",
    )
    p.add_argument(
        "--max-restarts",
        type=NONNEGATIVE_INT,
        default=50,
        metavar="N",
        help="random restarts after the first attempt",
    )
    p.add_argument(
        "--pad-cone",
        type=FINITE,
        default=None,
        metavar="DEG",
        help="rolling contacts on the fingertip pads (qp): each pad sphere touches its point "
        "with the push direction as its own normal, its axis within DEG of it; --tol-position "
        "is then on the pad centre (default: the thesis' point contacts)",
    )


def _scene_arguments(p: argparse.ArgumentParser) -> None:
    """The surroundings as constraints: ``--object``, ``--object-pose``, the table,
    ``--d-min``."""
    from armhand.core.output import FINITE, NONNEGATIVE

    p.add_argument(
        "--object",
        default=None,
        metavar="NAME|PATH",
        help="mesh (.ply/.stl/.obj) or point cloud file of an obstacle, a packaged example "
        "(mug), a built-in object (can, box, bottle, ...) or a YCB scan (ycb:NAME); its convex "
        "hull is kept --d-min away (default: none)",
    )
    p.add_argument(
        "--object-pose",
        default=None,
        metavar="X,Y,Z,YAW",
        help="X,Y,Z,YAW: the object's own coordinates turned by YAW (rad) about z and moved "
        "to X,Y,Z (m, base frame); required with --object (default: none)",
    )
    group = p.add_mutually_exclusive_group()
    group.add_argument(
        "--table-height",
        type=FINITE,
        default=0.0,
        metavar="M",
        help="z of the table top, a constraint for every robot geometry but the base, m",
    )
    group.add_argument("--no-table", action="store_true", help="no table constraint")
    p.add_argument(
        "--d-min",
        type=NONNEGATIVE,
        default=0.005,
        metavar="M",
        help="smallest allowed robot-obstacle distance, m",
    )
