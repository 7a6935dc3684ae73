"""What the command modules share: the ``--robot`` and ``--q`` options, and fixed-point vectors."""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

__all__ = ["add_robot_argument", "load_robot", "q_from_text", "fmt", "Q_HELP"]

Q_HELP = (
    "joint values in radians, comma-separated, in the robot's joint order (see `armhand robots "
    "--json`); negative first values work as `--q -0.5,...` or `--q=-0.5,...`; default: home"
)


def add_robot_argument(p: argparse.ArgumentParser) -> None:
    """Add ``--robot`` (a system name, :func:`robots.available`) to a sub-command."""
    p.add_argument(
        "--robot", default="kuka_barrett", metavar="ROBOT",
        help="system name, as armhand robots lists them (default kuka_barrett)",
    )  # fmt: skip


def load_robot(name: str) -> Any:
    """The system ``name`` (:func:`robots.load`; imported here so ``--help`` stays light)."""
    import robots

    return robots.load(name)


def q_from_text(robot: Any, text: str | None) -> np.ndarray:
    """``--q`` as a configuration (home when absent); warns on stderr, naming each joint, its
    value and its limits, when a value is outside the limits."""
    from armhand.core.output import parse_floats

    if text is None:
        return np.asarray(robot.q_home, dtype=float)
    values = parse_floats("--q", text)
    q = robot.check_q(np.array(values), "--q")
    for v in robot.limit_violations(q):
        print(f"armhand: warning: --q: {v} rad (the pose is computed anyway)", file=sys.stderr)
    return q


def fmt(values: Any) -> str:
    """Fixed-point, 4 decimals, without rounding noise: 4.9e-32 and -0.0 print as 0."""
    rounded = np.round(np.asarray(values, dtype=float), 4) + 0.0  # + 0.0 turns -0.0 into 0.0
    return "[" + " ".join(f"{v:.4f}" for v in rounded) + "]"
