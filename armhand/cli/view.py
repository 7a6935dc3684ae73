"""``armhand view``: a meshcat scene of a robot (and an object) as a static page or a live server.

The scene is :mod:`armhand.viewer`'s; the robot arguments are :mod:`armhand.cli.kit`'s.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from armhand.cli.kit import Q_HELP, add_robot_argument, load_robot, q_from_text

__all__ = ["register"]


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
    from armhand.core.errors import InputError
    from armhand.core.output import parse_floats
    from armhand.core.validation import as_nonnegative
    from armhand.viewer import build_scene, html_output_path

    if not args.html and not args.live:
        raise InputError("--html", "give --html OUT.html (static page) or --live (meshcat server)")
    if args.html:
        html_output_path("--html", args.html)  # a missing folder fails now, not after the scene
    mu = None if args.mu is None else as_nonnegative("--mu", args.mu)
    robot = load_robot(args.robot)
    q = q_from_text(robot, args.q)
    at = parse_floats("--object-at", args.object_at, 3) if args.object_at else None
    if args.live:
        _stop_on_sigterm()  # before the server starts
    scene = build_scene(robot, q, args.object, at, live=args.live, mu=mu)
    try:
        if args.html:
            path = scene.to_html(args.html)
            print(f"armhand: wrote {path}", file=sys.stderr, flush=True)  # a message, as ik's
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
    """Add ``view``."""
    from armhand.core.output import NONNEGATIVE

    p = sub.add_parser(
        "view",
        synopsis="[--q RAD,...] [--object NAME|PATH] (--html PATH | --live) [options]",
        example="armhand view --robot kuka_barrett --object mug --mu 0.5 --html scene.html",
        help="meshcat view of a robot (and an object): static HTML or a live server",
        description="A meshcat scene of a robot at q with its fingertip contacts and frames, "
        "and optionally an object: written as a self-contained HTML page (--html) or served "
        "live (--live, until Ctrl-C or SIGTERM).",
    )
    add_robot_argument(p)
    p.add_argument("--q", metavar="RAD,...", help=Q_HELP)
    p.add_argument(
        "--object",
        metavar="NAME|PATH",
        help="mesh (.ply/.stl/.obj) or point cloud (.xyz/.txt/.npy) file, a packaged example "
        "(mug), a built-in object (can, box, bottle, ...) or a YCB scan (ycb:NAME); default: "
        "no object",
    )
    p.add_argument(
        "--object-at",
        metavar="X,Y,Z",
        help="x,y,z (m, base frame) of the object's centroid (default: on z=0 under the palm)",
    )
    p.add_argument(
        "--mu",
        type=NONNEGATIVE,
        metavar="MU",
        help="draw friction cones of this coefficient, e.g. 0.5 (default: no cones)",
    )
    p.add_argument(
        "--html",
        metavar="PATH",
        help="write a self-contained HTML page here (default: none; give --html or --live)",
    )
    p.add_argument(
        "--live",
        action="store_true",
        help="start a meshcat server and print its URL; Ctrl-C or SIGTERM stops it",
    )
    p.set_defaults(func=_cmd_view)
