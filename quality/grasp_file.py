"""Grasp files: the JSON of ``armhand quality --grasp`` and of the packaged examples.

``{"mu": 0.5, "gamma": 0.2, "contact": "hard"|"soft", "metric": "linf"|"l1", "center": [x, y, z],
"grasps": [{"points": [[x, y, z], ...], "normals": [[nx, ny, nz], ...]}, ...]}`` (a single grasp
object without ``"grasps"`` is accepted too; a grasp may override the file-level keys). Normals
are inward unit normals (the direction the finger pushes), metres.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from armhand.core.errors import InputError

__all__ = ["load_grasp_file", "EXAMPLES_DIR"]

#: Keys of a grasp file (a single-grasp file also has "points" and "normals").
_FILE_KEYS = ("mu", "gamma", "contact", "metric", "center", "grasps")

#: Packaged example grasp files.
EXAMPLES_DIR = Path(__file__).resolve().parent / "examples"


def _resolve(path_text: str) -> Path:
    """A grasp file's path, or the packaged grasp example of that name (the one resolver)."""
    from armhand.core.examples import resolve_file

    return resolve_file("--grasp", path_text, "grasp")


def load_grasp_file(path_text: str) -> tuple[list[Any], str | None]:
    """Read a grasp file: the grasps (in order) and the file's ``metric`` (or ``None``).

    Raises:
        InputError: naming ``--grasp`` (unreadable file, malformed JSON) or the offending key.
    """
    from quality.grasp import Grasp

    path = _resolve(path_text)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise InputError(
            "--grasp", f"{path}: malformed JSON at line {exc.lineno} column {exc.colno}: {exc.msg}"
        ) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError("--grasp", f"{path}: cannot read ({exc})") from None
    if not isinstance(data, dict):
        raise InputError("--grasp", f"expected a JSON object, got {type(data).__name__}")
    unknown = sorted(
        set(data) - set(_FILE_KEYS) - ({"points", "normals"} if "grasps" not in data else set())
    )
    if unknown:
        raise InputError(
            "--grasp", f"{path}: unknown keys {unknown}; expected some of {list(_FILE_KEYS)}"
        )
    defaults = {k: data[k] for k in ("mu", "gamma", "contact", "center") if k in data}
    metric = data.get("metric")
    if "grasps" in data:
        items = data["grasps"]
        if not isinstance(items, list) or not items:
            raise InputError("grasps", "expected a non-empty list of grasp objects")
        grasps = [Grasp.from_dict(g, defaults, f"grasps[{i}]") for i, g in enumerate(items)]
    else:
        grasps = [Grasp.from_dict(data, None, "grasp")]
    return grasps, metric
