"""``armhand robots``, ``fk``, ``urdf``: the arm-hand systems, their kinematics and URDFs."""

from __future__ import annotations

import argparse
import sys

from armhand.cli.kit import Q_HELP, add_robot_argument, fmt, load_robot, q_from_text

__all__ = ["register"]


def _cmd_robots(args: argparse.Namespace) -> int:
    import robots
    from armhand.core.output import dumps
    from planning.planner import PlannerSettings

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
                "pad_cone_rad": PlannerSettings.for_robot(r).pad_cone,
            }
        )
    print(dumps({"robots": out}))
    return 0


def _cmd_fk(args: argparse.Namespace) -> int:
    from armhand.core.output import emit

    robot = load_robot(args.robot)
    q = q_from_text(robot, args.q)
    fk = robot.forward_kinematics(q)
    out = fk.to_dict(robot.name, robot.joint_names)
    text = [f"robot {robot.name}, q = {fmt(q)} (rad)"]
    text.append(f"palm position [m]: {fmt(fk.palm[:3, 3])}")
    for f in out["fingertips"]:
        text.append(f"{f['finger']:8s} p = {fmt(f['position'])} m  n = {fmt(f['normal'])}")
    emit(out, args.json, "\n".join(text))
    return 0


def _cmd_urdf(args: argparse.Namespace) -> int:
    from robots.registry import urdf

    sys.stdout.write(urdf(args.robot))
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``robots``, ``fk`` and ``urdf`` (``view`` is :mod:`armhand.cli.view`)."""
    p = sub.add_parser(
        "robots",
        synopsis="[--json]",
        example="armhand robots --json",
        help="list the arm-hand systems",
        description="List the arm-hand systems (names for --robot) with their degrees of freedom.",
        epilog='--json prints {"robots": [{"name", "description", "nq", "joint_names", '
        '"fingers", "thumb", "palm_frame", "lower", "upper", "q_home", "pad_cone_rad"}, ...]} '
        "(joint limits and the home configuration in radians, in joint_names order; "
        "pad_cone_rad: the pad cone its planner uses by default).",
    )
    p.add_argument("--json", action="store_true", help="JSON with joints, fingers and limits")
    p.set_defaults(func=_cmd_robots)

    p = sub.add_parser(
        "fk",
        synopsis="[--robot ROBOT] [--q RAD,...] [--json]",
        example="armhand fk --robot kuka_barrett --q -0.5,0.3,0,0,0,0,0,0,0,0,0,0,0,0 --json",
        help="forward kinematics: palm pose, fingertip positions and contact normals",
        description="Forward kinematics in the robot base frame (metres; q in radians): the "
        "palm pose and each fingertip's contact point and inward contact normal.",
        epilog='--json prints {"robot", "joint_names", "q", "palm": {"position", "rotation"}, '
        '"fingertips": [{"finger", "position", "normal"}, ...]} (base frame, metres; rotation '
        "is 3x3, row-major).",
    )
    add_robot_argument(p)
    p.add_argument("--q", metavar="RAD,...", help=Q_HELP)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_fk)

    p = sub.add_parser(
        "urdf",
        synopsis="[--robot ROBOT] > FILE",
        example="armhand urdf --robot kuka_barrett > kuka_barrett.urdf",
        help="print the URDF of a system",
        description="Print the URDF of a system to stdout (e.g. armhand urdf > kuka_barrett.urdf).",
    )
    add_robot_argument(p)
    p.set_defaults(func=_cmd_urdf)
