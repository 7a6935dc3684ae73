"""``armhand aperture``: the widths each pair of a robot's fingers can hold between facing pads
(:func:`armhand.ik.aperture.opposition_widths`)."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["register", "JSON_SHAPE"]

JSON_SHAPE = (
    '--json prints {"robot", "pad_cone_rad", "starts", "seed", "pairs": [{"fingers", "min_m", '
    '"max_m", "q_min", "q_max", "starts", "converged"}, ...]}: per pair of fingers the '
    "narrowest and widest object width (m) between their facing pads, each pad's axis within "
    "the cone of the line between the pads, the best of the seeded SLSQP starts (finger-palm "
    "contacts not modelled); q_min/q_max: configurations reaching them (the arm at home); "
    "converged: starts that converged inside the cone, for the min and the max (a pair with "
    "none gets null widths)."
)


def _cmd(args: argparse.Namespace) -> int:
    from armhand.cli.kit import load_robot
    from armhand.core.errors import InputError
    from armhand.core.output import dumps
    from armhand.ik.aperture import opposition_widths
    from armhand.ik.contact import pad_cone_degrees
    from planning.planner import PlannerSettings

    if args.starts < 1:
        raise InputError("--starts", f"expected at least 1, got {args.starts}")
    robot = load_robot(args.robot)
    if args.pad_cone is None:  # the robot's own, as its planner uses it
        default = PlannerSettings.for_robot(robot).pad_cone
        assert default is not None  # the planner's default contacts are pads
        cone = float(default)
    else:
        cone = pad_cone_degrees(args.pad_cone, "--pad-cone")
    if len(robot.fingers) < 2:
        raise InputError("--robot", f"{robot.name} has fewer than two fingers")
    try:
        pairs = opposition_widths(robot, cone, starts=args.starts, seed=args.seed)
    except InputError as exc:
        if exc.field == "cone":
            raise InputError("--robot", exc.problem) from None
        raise
    if args.json:
        out: dict[str, Any] = {
            "robot": robot.name,
            "pad_cone_rad": cone,
            "starts": int(args.starts),
            "seed": int(args.seed),
            "pairs": [p.to_json() for p in pairs],
        }
        print(dumps(out))
        return 0
    for p in pairs:
        a, b = p.fingers
        print(
            f"{a}-{b}: {1e3 * p.min_m:.1f} mm to {1e3 * p.max_m:.1f} mm "
            f"({p.converged[0]}/{p.starts} and {p.converged[1]}/{p.starts} starts in the cone)"
        )
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``aperture``."""
    from armhand.cli.kit import add_robot_argument
    from armhand.core.output import COUNT, FINITE, SEED

    p = sub.add_parser(
        "aperture",
        synopsis="[--robot ROBOT] [--pad-cone DEG] [options]",
        example="armhand aperture --robot kuka_barrett --starts 5",
        help="the object widths each pair of fingers holds between facing pads",
        description="For each pair of the robot's fingers, the narrowest and the widest "
        "object they can hold between their fingertip pads facing each other (rolling pad "
        "contacts: each pad's axis within --pad-cone of the line between the pads), over the "
        "hand's joints within their limits, by SLSQP from seeded random starts. Contacts "
        "between the fingers and the palm are not modelled: an object narrower than a pair's "
        "minimum cannot be held by that pair.",
        epilog=JSON_SHAPE,
    )
    add_robot_argument(p)
    p.add_argument(
        "--pad-cone", type=FINITE, default=None, metavar="DEG",
        help="the pad cone, degrees in [0, 90) (default: the robot's, as its planner uses it: "
        "30 on the KUKA-Barrett, 27 on the Panda-Allegro)",
    )  # fmt: skip
    p.add_argument(
        "--starts",
        type=COUNT,
        default=20,
        metavar="N",
        help="SLSQP starts per extreme (default 20)",
    )
    p.add_argument(
        "--seed", type=SEED, default=0, metavar="SEED", help="seed of the starts, >= 0 (default 0)"
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd)
