"""Reading calibration input: N x 3 point files (text, CSV, ``.npy``) and ``poses.json``.

``poses.json`` is the format of ``shared/data/handeye/visp_franka_eye_in_hand/poses.json``:
``{"poses": [{"gripper_in_base": {"R": 3x3, "t": 3}, "target_in_camera": {"R", "t"},
"corners_in_camera": [[x, y, z], ...]?}, ...], "board": {"corners_in_target": [...]}?}``
(``X_in_Y`` maps coordinates in X to Y; metres).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.frames import make_transform
from armhand.core.validation import as_array, as_points, as_rotation
from calib.poses import HandEyePoses

__all__ = ["load_points", "load_poses", "save_points"]


def load_points(path: str | Path, field: str = "points") -> FloatArray:
    """Read an ``(N, 3)`` array of points (metres) from ``.npy``, ``.csv`` or whitespace text.

    Lines starting with ``#`` are comments; a first line that is not numeric is taken as a header
    in CSV files.

    Raises:
        InputError: naming ``field`` (and the file) when unreadable or not N x 3 finite numbers.
        FileNotFoundError: the file does not exist.
    """
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(2, "No such file", str(p))
    label = f"{field} ({p.name})"
    try:
        if p.suffix.lower() == ".npy":
            arr = np.load(p, allow_pickle=False)
        else:
            text = p.read_text(encoding="utf-8")
            rows = []
            for k, line in enumerate(text.splitlines()):
                s = line.strip()
                if not s or s.startswith("#"):
                    continue
                parts = [x for x in s.replace(",", " ").replace(";", " ").split() if x]
                try:
                    rows.append([float(x) for x in parts])
                except ValueError:
                    if not rows and k == 0:  # a header line
                        continue
                    raise InputError(f"{label} line {k + 1}", f"not numbers: '{s[:40]}'") from None
            if not rows:
                raise InputError(label, "no points found")
            if len({len(r) for r in rows}) != 1:
                raise InputError(label, "rows have different numbers of columns")
            arr = np.array(rows)
    except (OSError, ValueError) as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(label, f"cannot read ({exc})") from None
    return as_points(label, arr, min_count=1)


def save_points(path: str | Path, points: Any) -> None:
    """Write ``(N, 3)`` points as ``.npy`` or whitespace text (by suffix)."""
    p = Path(path)
    arr = as_points("points", points)
    if p.suffix.lower() == ".npy":
        np.save(p, arr)
    else:
        np.savetxt(p, arr, fmt="%.9f")


def _pose(entry: Any, name: str) -> FloatArray:
    if not isinstance(entry, dict) or "R" not in entry or "t" not in entry:
        raise InputError(name, 'expected an object {"R": 3x3, "t": [3]}')
    R = as_rotation(f"{name}.R", entry["R"], tol=1e-5)
    t = as_array(f"{name}.t", entry["t"]).reshape(-1)
    if t.shape != (3,):
        raise InputError(f"{name}.t", f"expected 3 numbers, got {t.size}")
    return make_transform(R, t)


def load_poses(path: str | Path) -> HandEyePoses:
    """Read ``poses.json`` into :class:`HandEyePoses` (validated: >= 3 poses).

    Raises:
        InputError: malformed JSON or entries (the message names the entry, e.g.
            ``poses[2].target_in_camera.R``).
        FileNotFoundError: the file does not exist.
    """
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(2, "No such file", str(p))
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(f"poses ({p.name})", f"not valid JSON ({exc})") from None
    entries = data.get("poses") if isinstance(data, dict) else data
    if not isinstance(entries, list):
        raise InputError("poses", "expected a list of poses (or an object with a 'poses' list)")
    G, T, corners = [], [], []
    for i, e in enumerate(entries):
        if not isinstance(e, dict):
            raise InputError(f"poses[{i}]", "expected an object")
        for key in ("gripper_in_base", "target_in_camera"):
            if key not in e:
                raise InputError(f"poses[{i}].{key}", "missing")
        G.append(_pose(e["gripper_in_base"], f"poses[{i}].gripper_in_base"))
        T.append(_pose(e["target_in_camera"], f"poses[{i}].target_in_camera"))
        if "corners_in_camera" in e:
            corners.append(as_points(f"poses[{i}].corners_in_camera", e["corners_in_camera"]))
    board = data.get("board", {}) if isinstance(data, dict) else {}
    cit = board.get("corners_in_target") if isinstance(board, dict) else None
    cit_arr = None if cit is None else as_points("board.corners_in_target", cit)
    if corners and len(corners) != len(G):
        corners = []
    return HandEyePoses.make(G, T, corners, cit_arr)
