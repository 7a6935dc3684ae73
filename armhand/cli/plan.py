"""``armhand plan``: plan a fingertip grasp of an object placed on the table before a robot
(issue 12, item 7), print its :class:`planning.result.PlanResult`, and draw it in meshcat.

The planning itself is :func:`planning.plan_grasp` and the objects
:func:`armhand.core.objects.resolve_object`.
:func:`armhand.plan_scene.plan_scene` draws the page (for the demo and the notebooks too).
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from armhand.core.objects import ObjectModel
    from planning.result import PlanResult

__all__ = ["register", "JSON_SHAPE"]

JSON_SHAPE = (
    '--json prints {"success", "status", "reason", "method", "robot", "object", "q", "grasp":'
    ' {"points", "normals", "fingers"}, "q_unscaled", "q_scaled", "position_errors_m", '
    '"normal_errors_rad", "object_pose", "collision_free", "min_distance_m", "min_distances",'
    ' "approach", "time_s", "phases", "stages", "rejections", "candidates", "iterations",'
    ' "seed", "verdict": {"success", "failed", "reason", "fingers": [{"finger", "touch_point",'
    ' "normal", "gap_m", "angle_rad", "ok", "failed"}], "q_exact", ...}, "contact_model":'
    ' {"model", ...}} '
    "(PlanResult.to_json()). q: the physical joint values (radians, the robot's joint order: "
    "the thesis' for kuka_barrett; null without a grasp); grasp: one contact per finger, "
    "thumb first (m, base frame; normals are the inward push directions); q_unscaled: the "
    "grasp's exact Q; q_scaled: (5.3) from the IK's errors; object_pose: 4x4, the object's "
    "model frame in the base frame; contact_model: how q touches the grasp: "
    '{"model": "pad", "pad_cone_rad", "pad_radii_m"} (rolling contacts on the fingertip '
    "pads, the default: each pad sphere touches its contact with the contact normal as its "
    'own, the tip normal within the cone of it) or {"model": "point"} (the thesis\' '
    "tip points on the contacts); min_distance_m: the smallest clearance (object, table, "
    "self; m) by an independent coal check of q; approach: the approach motion's record (null"
    " with --no-approach); phases: phase name -> wall time (s); stages: stage name -> its "
    "configuration (ours: initial_grasp, grasp); reason: why it failed (empty "
    'on success). With --viewpoint also "sensor": {"points_seen", "points_inferred", '
    '"completion"} (the hidden back completed by symmetry, or why not).'
)


def _summary(res: PlanResult) -> str:
    """The human-readable lines: outcome, status, reason, Q, clearance, times."""

    def num(x: float | None, fmt: str) -> str:
        return "-" if x is None else format(x, fmt)

    lines = [
        f"{res.method} plan of {res.object_name} with {res.robot}: "
        f"{'success' if res.success else 'failed'} ({res.status})",
    ]
    if res.reason:
        lines.append(f"reason: {res.reason}")
    lines.append(f"Q unscaled {num(res.q_unscaled, '.3g')}, Q scaled {num(res.q_scaled, '.3g')}")
    if res.q is not None:
        lines.append(
            f"collision free: {'yes' if res.collision_free else 'no'}; "
            f"min distance {1e3 * res.min_distance_m:.1f} mm"
        )
    if res.verdict is not None:
        v = res.verdict
        per = "; ".join(f"{f.finger} gap {1e3 * f.gap_m:+.2f} mm, {np.degrees(f.angle_rad):.1f} deg"
                        for f in v.fingers)  # fmt: skip
        lines.append(
            f"true surface: {'held' if v.success else v.reason} (Q {v.q_exact:.3g}; {per})"
        )
    if res.approach is not None:
        a = res.approach
        what = f"{len(a.path)} states" if a.success else f"failed: {a.reason}"
        lines.append(f"approach: {what}")
    phases = ", ".join(f"{k} {v:.2f} s" for k, v in res.phases.items())
    lines.append(f"time {res.time_s:.2f} s" + (f" ({phases})" if phases else ""))
    return "\n".join(lines)


def _sensor_json(obj: ObjectModel) -> dict[str, Any]:
    """A sensor cloud's part of ``--json``: its points seen and inferred, and the completion."""
    seen = len(obj.points) if obj.n_seen is None else int(obj.n_seen)
    return {"points_seen": seen, "points_inferred": len(obj.points) - seen,
            "completion": obj.completion_note}  # fmt: skip


def _cmd_plan(args: argparse.Namespace) -> int:
    """Run ``armhand plan``: check the flags (in the order the errors are reported), place the
    object, plan, then write the page and print the result (``--json``: :data:`JSON_SHAPE`)."""
    from armhand.cli.kit import load_robot
    from armhand.core.output import parse_floats
    from armhand.core.validation import as_choice, as_opacity, as_positive
    from planning.planner import PLAN_METHODS, plan_grasp

    method = as_choice("--method", args.method, PLAN_METHODS)
    xy, yaw, viewpoint = _placement(args)
    budget = None if args.time_budget is None else as_positive("--time-budget", args.time_budget)
    if args.html:
        from armhand.viewer import html_output_path

        html_output_path("--html", args.html)  # a missing folder fails now, not after planning
    opacity = as_opacity("--robot-opacity", args.robot_opacity)
    settings, workers = _planner_options(args, method)
    robot = load_robot(args.robot)
    q0 = None
    if args.q0 is not None:
        q0 = robot.check_q(np.array(parse_floats("--q0", args.q0)), "--q0")
    obj = _placed_object(args, xy, yaw, viewpoint)
    if q0 is not None:  # within the limits, clear of the table, the object and itself
        from planning.start import check_start

        q0 = check_start(robot, q0, obj, field="--q0")
    res = plan_grasp(
        robot,
        obj,
        method=method,
        q0=q0,
        seed=int(args.seed),
        time_budget_s=budget,
        approach=not args.no_approach,
        settings=settings,
        workers=workers,
    )
    if args.html:
        from armhand.plan_scene import plan_scene

        page = plan_scene(robot, res, obj, q_start=q0, robot_opacity=opacity).to_html(args.html)
        print(f"armhand: wrote {page}", file=sys.stderr)
    _print_plan(args, res, obj)
    return 0


def _placement(args: argparse.Namespace) -> tuple[tuple[float, float] | None, float, Any]:
    """Where the object goes: its table position ``(x, y)`` (m; ``None``: used where its file,
    or the sensor, has it), ``--yaw`` (rad) and the ``--viewpoint`` (or ``None``)."""
    from armhand.core.errors import InputError
    from armhand.core.output import parse_floats
    from armhand.core.validation import as_array

    in_base = args.in_base or args.viewpoint is not None
    if in_base and args.position is not None:
        flag = "--in-base" if args.in_base else "--viewpoint"
        raise InputError("--position", f"not with {flag}: the cloud is used where it is")
    if args.no_complete and args.viewpoint is None:
        raise InputError("--no-complete", "is a sensor cloud's: give --viewpoint")
    if in_base and args.yaw != "0":
        raise InputError("--yaw", "not with --in-base: the cloud is used where it is")
    if not in_base and args.position is None:
        raise InputError("--position", "required (or --in-base: the object where its file has it)")
    xy = None
    if not in_base:
        x, y = parse_floats("--position", args.position, 2)
        xy = (x, y)
    yaw = float(np.radians(float(as_array("--yaw", args.yaw, ()))))
    viewpoint = None if args.viewpoint is None else parse_floats("--viewpoint", args.viewpoint, 3)
    return xy, yaw, viewpoint


def _planner_options(args: argparse.Namespace, method: str) -> tuple[Any, int]:
    """The :class:`planning.planner.PlannerSettings` of ``--point-contacts``/``--pad-cone``
    (``None``: the defaults) and the ``--workers`` (1 by default): method ours's flags."""
    from armhand.core.errors import InputError
    from armhand.core.validation import as_count
    from armhand.ik.contact import pad_cone_degrees
    from planning.planner import PlannerSettings

    settings = None
    if args.point_contacts or args.pad_cone is not None:
        if method != "ours":
            flag = "--point-contacts" if args.point_contacts else "--pad-cone"
            raise InputError(flag, f"is method ours's; method {method} has point contacts")
        if args.point_contacts and args.pad_cone is not None:
            raise InputError("--pad-cone", "expected either --pad-cone or --point-contacts")
        cone = None if args.pad_cone is None else pad_cone_degrees(args.pad_cone, "--pad-cone")
        settings = PlannerSettings(pad_cone=cone)
    workers = 1
    if args.workers is not None:
        if method != "ours":
            raise InputError("--workers", f"is method ours's; method {method} runs in one process")
        workers = as_count("--workers", args.workers)
    return settings, workers


def _placed_object(
    args: argparse.Namespace, xy: tuple[float, float] | None, yaw: float, viewpoint: Any
) -> ObjectModel:
    """The ``--object`` in the base frame: placed at ``xy`` with ``yaw`` on the table, or
    (``xy`` ``None``) where its file, or the sensor at ``viewpoint``, has it."""
    from armhand.core.objects import resolve_object
    from armhand.core.objects.catalogue import resolve_in_base

    if xy is None:
        return resolve_in_base(args.object_text, viewpoint, field="--object",
                               viewpoint_field="--viewpoint",
                               complete=not args.no_complete)  # fmt: skip
    x, y = xy
    return resolve_object(args.object_text, field="--object").placed(x, y, yaw)


def _print_plan(args: argparse.Namespace, res: PlanResult, obj: ObjectModel) -> None:
    """Print the plan: ``--json``'s object (with the sensor's part for a sensor cloud) or the
    summary lines."""
    from armhand.core.output import dumps

    if args.json:
        out = res.to_json()
        if obj.is_sensor:
            out["sensor"] = _sensor_json(obj)
        print(dumps(out))
    else:
        print(_summary(res))
        if obj.is_sensor:
            print(f"sensor cloud: {obj.completion_note or 'seen surface only (--no-complete)'}")


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``plan``."""
    from armhand.cli.kit import add_robot_argument

    p = sub.add_parser(
        "plan",
        synopsis="--object NAME|PATH (--position X,Y | --in-base) [options]",
        example="armhand plan --object can --position 0.6,0 --html plan.html",
        help="plan a fingertip grasp of an object on the table: contacts, configuration, approach",
        description="Place the object upright on the table (z = 0) at --position, turned by "
        "--yaw about the vertical, and plan a force-closure fingertip grasp of it with the "
        "arm-hand system: the contacts, a configuration reaching them within the limits and "
        "clear of the object, the table and itself (re-checked by coal), and an approach "
        "motion from the start configuration. Methods: ours (the thesis' structure with "
        "collision constraints in the IK, the exact Q), thesis (Alg. 5.1-5.5 as published) "
        "and brute (Alg. 5.6); the thesis' two plan no approach. Exit status 0 when the "
        "planner ran (whether or not it found a grasp: see success and reason), 2 on bad "
        "input.",
        epilog="--object takes a built-in shape (box, can, sphere, ...; `armhand objects` lists "
        "them), a YCB scan name from $ARMHAND_SHARED/data/objects/ycb (ycb:NAME "
        "where a built-in has the same name) or a mesh (.ply/.obj/.stl) or point-cloud "
        "(.ply/.npy/.xyz) file.\n\n"
        "--html writes a meshcat page: the table, the object, the contacts (green balls, push "
        "arrows and friction cones), and the robot at the grasp (at the start when none was "
        "found), replaying the approach when there is one, the palm's path drawn; it opens on "
        "the grasp, seen from across it on the side away from the palm.\n\n" + JSON_SHAPE,
    )
    add_robot_argument(p)
    _object_arguments(p)
    _planner_arguments(p)
    p.add_argument(
        "--html",
        default=None,
        metavar="PATH",
        help="write a meshcat page of the plan here (default: none)",
    )
    p.add_argument(
        "--robot-opacity",
        metavar="A",
        type=float,
        default=1.0,
        help="with --html: draw the robot at opacity A in (0, 1], e.g. 0.5 to see the contacts "
        "through the hand (default: 1.0)",
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_plan)


def _object_arguments(p: argparse.ArgumentParser) -> None:
    """``--object`` and where it stands: ``--position``, ``--in-base``, ``--viewpoint``,
    ``--no-complete``, ``--yaw``."""
    p.add_argument(
        "--object",
        dest="object_text",
        required=True,
        metavar="NAME|PATH",
        help="a built-in object, a YCB scan name or a mesh/point-cloud file",
    )
    p.add_argument(
        "--position",
        default=None,
        metavar="X,Y",
        help="where the object stands on the table, m (base frame; no default: required "
        "unless --in-base)",
    )
    p.add_argument(
        "--in-base",
        action="store_true",
        help="use the object where its file puts it (already in the base frame: a sensor's "
        "cloud), not re-seated on the table; no --position",
    )
    p.add_argument(
        "--viewpoint",
        default=None,
        metavar="X,Y,Z",
        help="the cloud is a depth camera's, seen from X,Y,Z (m, base frame; implies "
        "--in-base): normals toward it, the volume hidden behind the cloud occupied (default: "
        "none, not a sensor cloud)",
    )
    p.add_argument(
        "--no-complete",
        action="store_true",
        help="with --viewpoint: plan on the seen surface alone (default: the hidden back is "
        "completed by the half-turn symmetry where the view supports it, "
        "armhand.core.objects.completion; one view alone rarely allows force closure)",
    )
    p.add_argument("--yaw", default="0", metavar="DEG", help="the object's turn about z, degrees")


def _planner_arguments(p: argparse.ArgumentParser) -> None:
    """The planner's options: ``--method``, ``--q0``, ``--seed``, ``--time-budget``,
    ``--no-approach``, ``--pad-cone``, ``--point-contacts``, ``--workers``."""
    from armhand.core.output import SEED

    p.add_argument("--method", default="ours", metavar="METHOD", help="ours, thesis or brute")
    p.add_argument(
        "--q0",
        metavar="RAD,...",
        default=None,
        help="start configuration, comma-separated radians; refused when outside the joint "
        "limits or in collision with the table, the object's convex hull or itself "
        "(default: home)",
    )
    p.add_argument(
        "--seed",
        type=SEED,
        default=0,
        metavar="SEED",
        help="seeds the sampling and the IK restarts (>= 0)",
    )
    p.add_argument(
        "--time-budget",
        default=None,
        metavar="S",
        help="the planner's wall-time cap, s (default: ours 30, thesis and brute 600)",
    )
    p.add_argument(
        "--no-approach", action="store_true", help="skip the approach motion (method ours)"
    )
    p.add_argument(
        "--pad-cone",
        default=None,
        metavar="DEG",
        help="method ours: the fingertips are rolling contacts on their pad spheres, each "
        "pad axis within DEG of its contact normal (default 30)",
    )
    p.add_argument(
        "--point-contacts",
        action="store_true",
        help="method ours: the thesis' point contacts instead (each tip point on its contact, "
        "its normal along the contact normal)",
    )
    p.add_argument(
        "--workers",
        default=None,
        metavar="N",
        help="method ours: judge N thumb contacts side by side on a pool of N processes (the "
        "same plan as 1, the default; the pool's start costs about a second)",
    )
