"""IK target files and the surroundings of a solve, as the command line reads them.

A target file is JSON, either ``{"targets": [TARGET, ...]}`` or one ``TARGET``, where ``TARGET``
is ``{"points": [[x, y, z], ...], "normals": [[nx, ny, nz], ...]}``: one contact point (metres,
robot base frame) and one push direction (the inward object normal, unit length) per finger,
thumb first (:class:`armhand.ik.targets.GraspTarget`). Any other key is an error naming it.

The packaged example ``kuka_barrett_targets`` (``armhand/ik/examples/kuka_barrett_targets.json``)
is ``target_file(example_configurations(robots.load("kuka_barrett")))``: the forward kinematics
of :data:`EXAMPLE_COUNT` seeded random configurations within the joint limits whose every robot
geometry stays at least :data:`EXAMPLE_CLEARANCE` above the table top ``z = 0`` (so each target
is reachable, also with the table as a constraint). ``tests/test_ik_cli.py`` regenerates it.

:func:`environment` builds the :class:`robots.environment.Environment` of the options
``--object PATH --object-pose X,Y,Z,YAW`` and ``--table-height H`` / ``--no-table``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armhand.core.errors import InputError
from armhand.ik.targets import GraspTarget

if TYPE_CHECKING:
    from armhand.core.objects import ObjectModel
    from robots.arm_hand import ArmHand
    from robots.environment import Environment

__all__ = [
    "load_targets",
    "parse_targets",
    "target_file",
    "example_configurations",
    "environment",
    "object_pose",
    "EXAMPLE_SEED",
    "EXAMPLE_COUNT",
    "EXAMPLE_CLEARANCE",
]

_TARGET_KEYS = ("points", "normals")

#: seed, number and table clearance (m) of the packaged example's configurations
EXAMPLE_SEED = 2021
EXAMPLE_COUNT = 3
EXAMPLE_CLEARANCE = 0.05


def parse_targets(data: Any, field: str = "--targets") -> list[GraspTarget]:
    """The targets of a parsed target file (module docstring), each validated.

    Raises:
        InputError: naming ``field`` (not an object, unknown keys, an empty list) or the entry
            (``targets[2].normals[0]``: a zero normal, NaN, a wrong shape, ...).
    """
    if not isinstance(data, dict):
        raise InputError(field, f"expected a JSON object, got {type(data).__name__}")
    if "targets" in data:
        unknown = sorted(set(data) - {"targets"})
        if unknown:
            raise InputError(field, f"unknown keys {unknown}; expected only 'targets'")
        items = data["targets"]
        if not isinstance(items, list) or not items:
            raise InputError("targets", "expected a non-empty list of target objects")
        names = [f"targets[{i}]" for i in range(len(items))]
    else:
        items, names = [data], ["targets"]
    out = []
    for item, name in zip(items, names):
        if isinstance(item, dict):
            unknown = sorted(set(item) - set(_TARGET_KEYS))
            if unknown:
                raise InputError(name, f"unknown keys {unknown}; expected {list(_TARGET_KEYS)}")
        out.append(GraspTarget.from_dict(item, name))
    return out


def load_targets(path: str | Path, field: str = "--targets") -> list[GraspTarget]:
    """Read a target file (module docstring); errors name ``field`` or the entry."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise InputError(
            field, f"{p}: malformed JSON at line {exc.lineno} column {exc.colno}: {exc.msg}"
        ) from None
    except FileNotFoundError:
        raise InputError(field, f"{p}: file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(field, f"{p}: cannot read ({exc})") from None
    return parse_targets(data, field)


def target_file(robot: ArmHand, configurations: ArrayLike) -> dict[str, Any]:
    """``{"targets": [...]}``: the contacts of ``robot`` at each configuration (forward
    kinematics, rounded to 1e-9 m and 1e-12; normals re-normalised after rounding)."""
    out = []
    for q in np.atleast_2d(np.asarray(configurations, dtype=float)):
        t = GraspTarget.from_configuration(robot, q)
        n = np.round(t.normals, 12)
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        out.append({"points": np.round(t.points, 9).tolist(), "normals": n.tolist()})
    return {"targets": out}


def example_configurations(
    robot: ArmHand,
    count: int = EXAMPLE_COUNT,
    seed: int = EXAMPLE_SEED,
    clearance: float = EXAMPLE_CLEARANCE,
) -> NDArray[np.float64]:
    """``count`` configurations drawn uniformly within the limits by ``default_rng(seed)``,
    keeping those whose every checked robot geometry is ``>= clearance`` above the table
    (:class:`robots.environment.Environment`'s default table, top at z = 0); at most 1000
    draws."""
    from robots.configuration import Configuration
    from robots.environment import Environment

    rng = np.random.default_rng(seed)
    env = Environment()
    kept: list[NDArray[np.float64]] = []
    for _ in range(1000):
        q = robot.random_configuration(rng)
        if env.min_distance(Configuration(robot, q)) >= clearance:
            kept.append(q)
            if len(kept) == count:
                return np.array(kept)
    raise InputError("count", f"found only {len(kept)} configurations clear of the table")


def object_pose(values: ArrayLike) -> NDArray[np.float64]:
    """The 4x4 pose of ``X, Y, Z, YAW``: the object's file coordinates rotated by ``YAW`` (rad)
    about z, then moved by ``(X, Y, Z)`` (base frame)."""
    x, y, z, yaw = (float(v) for v in np.asarray(values, dtype=float).reshape(4))
    c, s = np.cos(yaw), np.sin(yaw)
    T = np.eye(4)
    T[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    T[:3, 3] = [x, y, z]
    return T


def environment(
    object_path: str | os.PathLike[str] | ObjectModel | None = None,
    pose: ArrayLike | None = None,
    table_height: float | None = 0.0,
) -> Environment | None:
    """The surroundings of a solve: a table with its top at ``table_height`` (``None``: no
    table) and the object ``object_path`` (an :class:`~armhand.core.objects.ObjectModel`, or a
    file, a built-in or a YCB name: :func:`armhand.core.objects.resolve_object`) placed at
    ``pose`` (:func:`object_pose`'s 4x4, or the 4 values; the convex hull of its points is the
    obstacle). ``None`` when both are absent."""
    from armhand.core.objects import ObjectModel, resolve_object
    from robots.environment import Environment, Obstacle, Table

    if object_path is None and table_height is None:
        return None
    objects = []
    if object_path is not None:
        if pose is None:
            raise InputError("--object-pose", "required with --object: X,Y,Z,YAW (m, rad)")
        P = np.asarray(pose, dtype=float)
        T = object_pose(P) if P.size == 4 else P
        obj = (
            object_path
            if isinstance(object_path, ObjectModel)
            else resolve_object(object_path, field="--object")
        )
        objects.append(Obstacle.from_object(obj, T))
    table = None if table_height is None else Table(height=float(table_height))
    return Environment(table=table, objects=objects)
