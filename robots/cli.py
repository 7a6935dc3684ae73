"""Command-line sub-commands of ``robots``: ``armhand robots``, ``fk``, ``urdf``, ``view``."""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

__all__ = ["register", "build_scene"]

_Q_HELP = (
    "joint values in radians, comma-separated, in the robot's joint order (see `armhand robots "
    "--json`); negative first values work as `--q -0.5,...` or `--q=-0.5,...`; default: home"
)


def _robot_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default="kuka_barrett", help="system name (default kuka_barrett)")


def _load(name: str) -> Any:
    import robots

    return robots.load(name)


def _q(robot: Any, text: str | None) -> np.ndarray:
    """``--q`` as a configuration (home when absent); warns on stderr, naming each joint, its
    value and its limits, when a value is outside the limits."""
    from armhand.cli import parse_floats

    if text is None:
        return np.asarray(robot.q_home, dtype=float)
    values = parse_floats("--q", text)
    q = robot.check_q(np.array(values), "--q")
    for v in robot.limit_violations(q):
        print(f"armhand: warning: --q: {v} rad (the pose is computed anyway)", file=sys.stderr)
    return q


def _fmt(values: Any) -> str:
    """Fixed-point, 4 decimals, without rounding noise: 4.9e-32 and -0.0 print as 0."""
    rounded = np.round(np.asarray(values, dtype=float), 4) + 0.0  # + 0.0 turns -0.0 into 0.0
    return "[" + " ".join(f"{v:.4f}" for v in rounded) + "]"


def _cmd_robots(args: argparse.Namespace) -> int:
    import robots

    if not args.json:
        for name, summary in robots.describe().items():
            print(f"{name:16s} {summary}")
        return 0
    out = []
    for name in robots.available():
        r = robots.load(name)
        out.append(
            {
                "name": name,
                "description": r.description,
                "nq": r.nq,
                "joint_names": r.joint_names,
                "fingers": [f.name for f in r.fingers],
                "thumb": r.thumb.name,
                "palm_frame": r.palm_frame,
                "lower": r.lower.tolist(),
                "upper": r.upper.tolist(),
                "q_home": r.q_home.tolist(),
            }
        )
    print(__import__("json").dumps({"robots": out}))
    return 0


def _cmd_fk(args: argparse.Namespace) -> int:
    from armhand.cli import emit

    robot = _load(args.robot)
    q = _q(robot, args.q)
    fk = robot.forward_kinematics(q)
    out = fk.to_dict(robot.name, robot.joint_names)
    text = [f"robot {robot.name}, q = {_fmt(q)} (rad)"]
    text.append(f"palm position [m]: {_fmt(fk.palm[:3, 3])}")
    for f in out["fingertips"]:
        text.append(f"{f['finger']:8s} p = {_fmt(f['position'])} m  n = {_fmt(f['normal'])}")
    emit(out, args.json, "\n".join(text))
    return 0


def _cmd_urdf(args: argparse.Namespace) -> int:
    from robots.registry import urdf

    sys.stdout.write(urdf(args.robot))
    return 0


def build_scene(
    robot: Any,
    q: np.ndarray,
    object_path: str | None = None,
    object_at: list[float] | None = None,
    live: bool = False,
    mu: float | None = None,
) -> Any:
    """A :class:`armhand.viewer.Scene` with the robot at ``q``, its fingertip contacts (with
    friction cones of coefficient ``mu``, if given) and frames, optionally an object resting on
    the ``z = 0`` plane below the home palm, a ground grid at the robot base (``z = 0``) and the
    camera framing robot and object."""
    from armhand.viewer import Scene

    scene = Scene(live=live)
    scene.add_robot("robot", robot.model, robot.visual_model, q)
    fk = robot.forward_kinematics(q)
    scene.add_contacts("fingertips", fk.positions, fk.normals, mu=mu, length=0.04)
    scene.add_frame("palm", fk.palm, scale=0.06)
    scene.add_frame("base", np.eye(4), scale=0.15)
    if object_path is not None:
        from armhand.objects import load_object

        obj = load_object(object_path)
        if object_at is None:
            home_palm = robot.palm_pose(robot.q_home)[:3, 3]
            obj = obj.resting_at(home_palm[:2], 0.0)
        else:
            obj = obj.translated(np.asarray(object_at) - obj.centroid)
        if obj.faces is not None:
            scene.add_mesh("object", obj.points, obj.faces, color=0x3070D0)
        else:
            scene.add_points("object", obj.points, color=(0.2, 0.45, 0.85))
    scene.add_ground(z=0.0)
    scene.set_camera()
    return scene


def _stop_on_sigterm() -> None:
    """Turn SIGTERM (and SIGHUP) into ``SystemExit``, so ``finally`` blocks and ``atexit`` run
    (the default action ends the process at once and leaves the meshcat server running)."""
    import signal

    def _exit(signum: int, _frame: Any) -> None:
        raise SystemExit(128 + signum)

    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), _exit)


def _cmd_view(args: argparse.Namespace) -> int:
    from armhand.cli import parse_floats
    from armhand.errors import InputError
    from armhand.validation import as_nonnegative
    from armhand.viewer import html_output_path

    if not args.html and not args.live:
        raise InputError("--html", "give --html OUT.html (static page) or --live (meshcat server)")
    if args.html:
        html_output_path("--html", args.html)  # a missing folder fails now, not after the scene
    mu = None if args.mu is None else as_nonnegative("--mu", args.mu)
    robot = _load(args.robot)
    q = _q(robot, args.q)
    at = parse_floats("--object-at", args.object_at, 3) if args.object_at else None
    if args.live:
        _stop_on_sigterm()  # before the server starts
    scene = build_scene(robot, q, args.object, at, live=args.live, mu=mu)
    try:
        if args.html:
            path = scene.to_html(args.html)
            print(f"wrote {path}", flush=True)
        if args.live:
            import time

            print(f"meshcat scene at {scene.url} (Ctrl-C to stop)", flush=True)
            while True:
                time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    finally:
        scene.close()
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``robots``, ``fk``, ``urdf`` and ``view``."""
    p = sub.add_parser(
        "robots",
        help="list the arm-hand systems",
        description="List the arm-hand systems (names for --robot) with their degrees of freedom.",
        epilog='--json prints {"robots": [{"name", "description", "nq", "joint_names", '
        '"fingers", "thumb", "palm_frame", "lower", "upper", "q_home"}, ...]} (joint limits '
        "and the home configuration in radians, in joint_names order).",
    )
    p.add_argument("--json", action="store_true", help="JSON with joints, fingers and limits")
    p.set_defaults(func=_cmd_robots)

    p = sub.add_parser(
        "fk",
        help="forward kinematics: palm pose, fingertip positions and contact normals",
        description="Forward kinematics in the robot base frame (metres; q in radians): the "
        "palm pose and each fingertip's contact point and inward contact normal.",
        epilog='--json prints {"robot", "joint_names", "q", "palm": {"position", "rotation"}, '
        '"fingertips": [{"finger", "position", "normal"}, ...]} (base frame, metres; rotation '
        "is 3x3, row-major).",
    )
    _robot_arg(p)
    p.add_argument("--q", help=_Q_HELP)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_fk)

    p = sub.add_parser(
        "urdf",
        help="print the URDF of a system",
        description="Print the URDF of a system to stdout (e.g. armhand urdf > kuka_barrett.urdf).",
    )
    _robot_arg(p)
    p.set_defaults(func=_cmd_urdf)

    p = sub.add_parser(
        "view",
        help="meshcat view of a robot (and an object): static HTML or a live server",
        description="A meshcat scene of a robot at q with its fingertip contacts and frames, "
        "and optionally an object: written as a self-contained HTML page (--html) or served "
        "live (--live, until Ctrl-C or SIGTERM).",
    )
    _robot_arg(p)
    p.add_argument("--q", help=_Q_HELP)
    p.add_argument(
        "--object",
        help="mesh (.ply/.stl/.obj) or point cloud (.xyz/.txt/.npy) file, or a packaged example "
        "(mug); default: no object",
    )
    p.add_argument(
        "--object-at", help="x,y,z of the object's centroid (default: on z=0 under the palm)"
    )
    p.add_argument(
        "--mu",
        type=float,
        help="draw friction cones of this coefficient, e.g. 0.5 (default: no cones)",
    )
    p.add_argument(
        "--html",
        help="write a self-contained HTML page here (default: none; give --html or --live)",
    )
    p.add_argument(
        "--live",
        action="store_true",
        help="start a meshcat server and print its URL; Ctrl-C or SIGTERM stops it",
    )
    p.set_defaults(func=_cmd_view)
