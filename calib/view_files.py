"""Reading hand-eye views from disk: images and gripper poses, paired by the number in their names.

* **ViSP's pose files** (``franka_pose_rPe_K.yaml`` of the shared ``visp_franka_eye_in_hand``, and
  what :func:`calib.synthetic_views.write_views` writes): ``rows: 6``, ``cols: 1``, ``data:`` six
  numbers, the translation (m) then the theta-u rotation vector (rad) of ``gripper_in_base``.
* **Our poses file** (JSON, the layout of the shared ``poses.json``): ``{"poses": [{"image":
  "image-1.png", "gripper_in_base": {"R": 3x3, "t": [3]} or a 4x4}, ...]}``; each pose names its
  image (relative to the JSON's folder).

:func:`pair_views` matches images and pose files by the last number in their names
(``image-3.png`` with ``pose_rPe_3.yaml``), so a missing file on either side is reported by number.
"""

from __future__ import annotations

import glob
import json
import re
from pathlib import Path
from typing import Any

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.frames import make_transform, so3_exp
from armhand.core.validation import as_array, as_transform

__all__ = [
    "read_visp_pose",
    "expand",
    "pair_views",
    "load_view_poses",
    "load_gripper_poses",
    "number_in",
]


def number_in(path: str | Path) -> int | None:
    """The last integer in a file's name (``image-12.png`` -> 12), or ``None``."""
    found = re.findall(r"\d+", Path(path).stem)
    return int(found[-1]) if found else None


def expand(pattern: str, field: str) -> list[Path]:
    """Files matching a glob ``pattern`` (or one file), sorted by :func:`number_in`."""
    paths = [Path(p) for p in glob.glob(str(Path(pattern).expanduser()))]
    if not paths:
        raise InputError(field, f"no file matches '{pattern}'")
    return sorted(paths, key=lambda p: (number_in(p) is None, number_in(p) or 0, p.name))


def read_visp_pose(path: str | Path) -> FloatArray:
    """``gripper_in_base`` from a ViSP pose file (translation then theta-u; module docstring)."""
    p = Path(path)
    label = f"pose ({p.name})"
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(label, f"cannot read ({exc})") from None
    body = text.split("data:", 1)
    if len(body) != 2:
        raise InputError(label, "expected ViSP's 'rows: 6, cols: 1, data:' layout")
    nums = re.findall(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?", body[1])
    if len(nums) != 6:
        raise InputError(
            label, f"expected 6 numbers (t then theta-u) after 'data:', got {len(nums)}"
        )
    v = as_array(label, [float(x) for x in nums])
    return make_transform(so3_exp(v[3:]), v[:3])


def _json_pose(entry: Any, label: str) -> FloatArray:
    if isinstance(entry, dict) and "R" in entry and "t" in entry:
        R = as_array(f"{label}.R", entry["R"], (3, 3))
        t = as_array(f"{label}.t", entry["t"]).reshape(-1)
        if t.shape != (3,):
            raise InputError(f"{label}.t", f"expected 3 numbers, got {t.size}")
        return as_transform(label, make_transform(R, t), tol=1e-5)
    return as_transform(label, entry, tol=1e-5)


def _json_entries(p: Path, keys: tuple[str, ...], expected: str, missing: str) -> list[Any]:
    """The ``poses`` entries of a poses JSON, each an object holding ``keys``."""
    label = f"poses ({p.name})"
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(label, f"not valid JSON ({exc})") from None
    entries = data.get("poses") if isinstance(data, dict) else data
    if not isinstance(entries, list):
        raise InputError(label, expected)
    for i, e in enumerate(entries):
        if not isinstance(e, dict) or any(k not in e for k in keys):
            raise InputError(f"{label} poses[{i}]", missing)
    return entries


def load_view_poses(path: str | Path) -> list[tuple[Path, FloatArray]]:
    """``(image path, gripper_in_base)`` pairs from our JSON poses file (module docstring)."""
    p = Path(path)
    shape = 'expected {"image", "gripper_in_base"}'
    entries = _json_entries(
        p, ("image", "gripper_in_base"), 'expected {"poses": [{"image", "gripper_in_base"}, ...]}',
        shape,
    )  # fmt: skip
    return [
        (p.parent / str(e["image"]), _json_pose(e["gripper_in_base"], f"poses[{i}]"))
        for i, e in enumerate(entries)
    ]


def pair_views(images: str, poses: str) -> list[tuple[Path, FloatArray]]:
    """``(image, gripper_in_base)`` per view from an image glob and a pose glob (ViSP YAML) or
    our JSON file (then ``images`` may be ``""``: the JSON names them).

    Raises:
        InputError: no files, unnumbered names, or a number present on one side only.
    """
    if poses.lower().endswith(".json") and Path(poses).is_file():
        pairs = load_view_poses(poses)
        if images:
            wanted = {p.resolve() for p in expand(images, "--images")}
            pairs = [(im, g) for im, g in pairs if im.resolve() in wanted]
            if not pairs:
                raise InputError("--images", "none of the images is named in the poses file")
        for im, _ in pairs:
            if not im.exists():
                raise InputError("--poses", f"names an image that does not exist: {im}")
        return pairs
    imgs = expand(images, "--images")
    pose_files = expand(poses, "--poses")
    by_num: dict[int, Path] = {}
    for pf in pose_files:
        n = number_in(pf)
        if n is None:
            raise InputError("--poses", f"'{pf.name}' has no number to pair it with an image")
        by_num[n] = pf
    out, missing = [], []
    for im in imgs:
        n = number_in(im)
        if n is None:
            raise InputError("--images", f"'{im.name}' has no number to pair it with a pose")
        if n not in by_num:
            missing.append(n)
            continue
        out.append((im, read_visp_pose(by_num.pop(n))))
    if missing or by_num:
        raise InputError(
            "--poses",
            f"images and poses do not pair up: images without a pose {missing or 'none'}, "
            f"poses without an image {sorted(by_num) or 'none'}",
        )
    return out


def load_gripper_poses(poses: str) -> list[FloatArray]:
    """The gripper poses alone (no images needed): ViSP pose files matching a glob, in the order
    of their numbers, or the ``gripper_in_base`` entries of a poses JSON (our format, or
    ``calib axxb``'s with ``target_in_camera`` too)."""
    if poses.lower().endswith(".json") and Path(poses).is_file():
        entries = _json_entries(
            Path(poses), ("gripper_in_base",), 'expected {"poses": [{"gripper_in_base"}, ...]}',
            "has no gripper_in_base",
        )  # fmt: skip
        return [
            _json_pose(e["gripper_in_base"], f"poses[{i}].gripper_in_base")
            for i, e in enumerate(entries)
        ]
    return [read_visp_pose(f) for f in expand(poses, "--poses")]
