"""Named objects: the built-in shapes, the YCB scans of the shared data, and files, by one name.

:data:`BUILTIN_OBJECTS` is the one registry of the objects that need no files; each entry has a
description and a factory that builds a fresh :class:`~armhand.core.objects.model.ObjectModel`.
:func:`resolve_object` turns what a user types (``--object NAME|PATH``) into an object:

1. a built-in name (:func:`builtin_object`);
2. else a YCB scan ``<shared>/data/objects/ycb/<name>.ply`` (``ycb:<name>`` forces the scan where
   a built-in has the same name, as ``apple`` and ``mug`` do); ``<shared>`` is
   :func:`shared_dir`: ``$ARMHAND_SHARED``, else ``../shared`` beside the repository;
3. else an existing file, read by :func:`~armhand.core.objects.io.load_object`;
4. anything else: one-line :class:`~armhand.core.errors.InputError` naming ``object`` and listing
   the valid names.

**The built-ins** (sizes in metres). The thesis tests its planner on four objects (Section 5.3,
Fig. 5.7: "an apple, a speaker box, a wine bottle, and a cup") but gives no dimensions: the
sizes below are OUR choice, realistic everyday sizes that a Barrett hand (fingertip span up to
about 0.2 m) can hold in a fingertip grasp. ``box``, ``can``, ``sphere`` and ``ellipsoid`` are the
plain shapes of the issue; ``mug`` is the packaged mug (:func:`~armhand.core.objects.shapes.mug`).
The analytic ones (apple, speaker, box, can, sphere, ellipsoid) are
:class:`~armhand.core.objects.shapes.Primitive` subclasses: exact surface sampling and exact coal
geometry. The bottle and the cup are closed surfaces of revolution (meshes).

Object frames: every built-in's model frame has z up (the object stands upright as modelled), so
``builtin_object(name).placed(x, y, yaw)`` rests upright on the table top ``z = 0``
(:meth:`~armhand.core.objects.model.ObjectModel.placed` puts the lowest model point on the table
whatever the model frame's origin: the primitives are centred on it, the bottle, the cup and the
mug stand on ``z = 0``).
"""

from __future__ import annotations

import difflib
import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from armhand.core.errors import InputError
from armhand.core.objects.io import CLOUD_SUFFIXES, MESH_SUFFIXES, load_object
from armhand.core.objects.meshing import revolve
from armhand.core.objects.model import ObjectModel
from armhand.core.objects.shapes import Box, Cylinder, Ellipsoid, Sphere, mug
from armhand.core.validation import as_vector

__all__ = [
    "BuiltinObject",
    "BUILTIN_OBJECTS",
    "builtin_object",
    "resolve_object",
    "resolve_in_base",
    "is_object_name",
    "describe_objects",
    "shared_dir",
    "ycb_dir",
    "wine_bottle",
    "cup",
]

#: The prefix that selects a YCB scan by name (``ycb:apple``).
YCB_PREFIX = "ycb:"


def wine_bottle(
    radius: float = 0.038,
    body: float = 0.19,
    shoulder: float = 0.045,
    neck_radius: float = 0.0145,
    height: float = 0.30,
    segments: int = 32,
    shoulder_steps: int = 8,
) -> ObjectModel:
    """A wine bottle standing on ``z = 0``: one closed surface of revolution about z.

    The profile ``r(z)`` is a cylinder ``r = radius`` for ``0 <= z <= body``, a shoulder
    ``r = neck_radius + (radius - neck_radius) (1 + cos(pi s)) / 2`` with
    ``s = (z - body) / shoulder`` in ``[0, 1]`` (``shoulder_steps`` rings), and a neck
    ``r = neck_radius`` up to ``height``; flat bottom and top. The defaults (our choice; the thesis
    gives no size) are a 750 ml Bordeaux bottle: 76 mm across, 0.30 m tall, a 29 mm neck.
    """
    s = np.arange(1, shoulder_steps + 1) / shoulder_steps
    r_sh = neck_radius + (radius - neck_radius) * (1 + np.cos(np.pi * s)) / 2
    z_sh = body + shoulder * s
    profile = [(0.0, 0.0), (radius, 0.0), (radius, body)]
    profile += [(float(r), float(z)) for r, z in zip(r_sh, z_sh)]
    profile += [(neck_radius, height), (0.0, height)]
    v, f = revolve(profile, segments)
    return ObjectModel("bottle", v, f)


def cup(
    top_radius: float = 0.04,
    bottom_radius: float = 0.03,
    height: float = 0.10,
    wall: float = 0.003,
    base: float = 0.005,
    segments: int = 32,
) -> ObjectModel:
    """A cup without a handle (a tapered tumbler) standing on ``z = 0``, open at the top.

    One closed surface of revolution: the outer wall a cone frustum from ``bottom_radius`` at
    ``z = 0`` to ``top_radius`` at ``height``, a rim of width ``wall``, the inner wall parallel to
    the outer one (``wall`` inside it, horizontally) down to the inner floor at ``z = base``. The
    defaults (our choice) are a 0.3 l tumbler: 80 mm across the rim, 60 mm at the foot, 0.10 m
    tall. Its volume is the polygonal factor ``(segments / 2 pi) sin(2 pi / segments)`` times
    ``pi/3 (H (R^2 + R r + r^2) - (H - b)(R_i^2 + R_i r_i + r_i^2))`` (outer frustum minus the
    cavity's, ``R_i = R - w``, ``r_i`` the inner radius at ``z = b``).
    """
    taper = (top_radius - bottom_radius) / height
    r_floor = bottom_radius - wall + taper * base
    profile = [
        (0.0, 0.0),
        (bottom_radius, 0.0),
        (top_radius, height),
        (top_radius - wall, height),
        (r_floor, base),
        (0.0, base),
    ]
    v, f = revolve(profile, segments)
    return ObjectModel("cup", v, f)


@dataclass(frozen=True)
class BuiltinObject:
    """A built-in object: its registry ``name``, a one-line ``description`` (with its size) and
    the ``factory`` that builds it (a fresh object each call)."""

    name: str
    description: str
    factory: Callable[[], ObjectModel]


#: Every built-in object, by name (sizes are our choice; see the module docstring).
BUILTIN_OBJECTS: dict[str, BuiltinObject] = {
    b.name: b
    for b in (
        BuiltinObject(
            "apple",
            "thesis Fig. 5.7: an apple, an oblate ellipsoid 75 mm across and 70 mm tall (our size; "
            "the YCB plastic apple is 75 x 75 x 72 mm)",
            lambda: Ellipsoid(0.0375, 0.0375, 0.035, name="apple"),
        ),
        BuiltinObject(
            "speaker",
            "thesis Fig. 5.7: a speaker box, 100 x 80 x 160 mm (our size: a small bookshelf "
            "speaker)",
            lambda: Box(0.05, 0.04, 0.08, name="speaker"),
        ),
        BuiltinObject(
            "bottle",
            "thesis Fig. 5.7: a wine bottle, body 76 mm across, neck 29 mm, 0.30 m tall (our "
            "size: 750 ml Bordeaux; revolved profile: body, shoulder, neck)",
            wine_bottle,
        ),
        BuiltinObject(
            "cup",
            "thesis Fig. 5.7: a cup without a handle, 80 mm across the rim, 60 mm at the foot, "
            "0.10 m tall, 3 mm wall (our size)",
            cup,
        ),
        BuiltinObject(
            "box",
            "a box, 60 x 50 x 120 mm (our size)",
            lambda: Box(0.03, 0.025, 0.06, name="box"),
        ),
        BuiltinObject(
            "can",
            "a drink can, a cylinder 66 mm across and 115 mm tall (a 330 ml can)",
            lambda: Cylinder(0.033, 0.0575, name="can"),
        ),
        BuiltinObject(
            "sphere",
            "a ball, 70 mm across (our size)",
            lambda: Sphere(0.035, name="sphere"),
        ),
        BuiltinObject(
            "ellipsoid",
            "an ellipsoid, 120 x 80 x 60 mm (semi-axes 60, 40, 30 mm; our size)",
            lambda: Ellipsoid(0.06, 0.04, 0.03, name="ellipsoid"),
        ),
        BuiltinObject(
            "mug",
            "a mug, 80 mm across (106 mm with its handle) and 95 mm tall (the packaged mug)",
            mug,
        ),
    )
}


def builtin_object(name: str) -> ObjectModel:
    """A fresh built-in object (:data:`BUILTIN_OBJECTS`), in its model frame (z up).

    Raises:
        InputError: ``object``, listing the built-in names.
    """
    entry = BUILTIN_OBJECTS.get(name) if isinstance(name, str) else None
    if entry is None:
        raise InputError(
            "object", f"{name!r} is not a built-in object (built-in: {', '.join(BUILTIN_OBJECTS)})"
        )
    return entry.factory()


def shared_dir() -> Path:
    """The project's shared data folder: ``$ARMHAND_SHARED``, else ``../shared`` beside the
    repository (the convention of ``tests/conftest.py``; ``quality.bench`` and
    ``planning.bench`` read it here); it may not exist (a user's clone)."""
    env = os.environ.get("ARMHAND_SHARED")
    return Path(env) if env else Path(__file__).resolve().parents[4] / "shared"


def ycb_dir(shared: str | os.PathLike[str] | None = None) -> Path:
    """The folder of the YCB scans, ``<shared>/data/objects/ycb`` (``shared``: :func:`shared_dir`
    by default)."""
    base = shared_dir() if shared is None else Path(shared)
    return base / "data" / "objects" / "ycb"


def _ycb_names(folder: Path) -> list[str]:
    return sorted(p.stem for p in folder.glob("*.ply")) if folder.is_dir() else []


def is_object_name(text: str, shared_dir: str | os.PathLike[str] | None = None) -> bool:
    """Whether ``text`` names an object rather than a file: a built-in, or a YCB scan
    (``ycb:<name>``, or a scan's bare name present in the shared data). :func:`resolve_object`
    resolves it (a ``ycb:`` name without the scan gives its one-line error there)."""
    if text in BUILTIN_OBJECTS or text.startswith(YCB_PREFIX):
        return True
    if os.sep in text or "/" in text:
        return False
    return (ycb_dir(shared_dir) / f"{text}.ply").is_file()


def resolve_object(
    text: str | os.PathLike[str],
    shared_dir: str | os.PathLike[str] | None = None,
    field: str = "object",
) -> ObjectModel:
    """The object named by ``text``: a built-in, a YCB scan or a file (module docstring).

    Args:
        text: a built-in name, a YCB name (``ycb:<name>`` to prefer the scan over a built-in of
            the same name) or a path (a string or a path object) to a mesh or point-cloud file.
        shared_dir: the shared data folder holding ``data/objects/ycb`` (default:
            :func:`shared_dir`).
        field: the input's name in the errors (a command's ``--object``).

    Raises:
        InputError: ``field``, one line: what is wrong and the valid names; a file that does not
            parse gives :func:`~armhand.core.objects.io.load_object`'s error (its own field
            kept in the message).
    """
    try:
        return _resolve_object(text, shared_dir)
    except InputError as exc:
        if field == "object":
            raise
        raise InputError(field, exc.problem if exc.field == "object" else str(exc)) from None


def resolve_in_base(
    text: str | os.PathLike[str],
    viewpoint: object = None,
    table_height: float = 0.0,
    field: str = "object",
    viewpoint_field: str = "viewpoint",
    complete: bool = True,
) -> ObjectModel:
    """The object named by ``text`` (:func:`resolve_object`) where its file puts it, already in
    the base frame: not re-seated on the table (a command's ``--in-base``).

    With a ``viewpoint`` (3,) it is a sensor cloud seen from there
    (:meth:`~armhand.core.objects.model.ObjectModel.from_sensor`: normals toward the viewpoint,
    unless the file gives them, the hidden back completed by symmetry where it fits
    (``complete``), else the hidden volume occupied); a mesh takes no viewpoint.

    Raises:
        InputError: ``field`` as :func:`resolve_object`; ``viewpoint_field`` for a viewpoint
            given with a mesh, not 3 finite numbers, or inside the cloud's bounding box.
    """
    obj = resolve_object(text, shared_dir=None, field=field)
    if viewpoint is None:
        return obj
    v = as_vector(viewpoint_field, viewpoint, 3)
    if obj.faces is not None:
        raise InputError(
            viewpoint_field,
            f"is a sensor cloud's; '{os.fspath(text)}' is a mesh ({len(obj.faces)} faces)",
        )
    try:
        return ObjectModel.from_sensor(
            obj.points,
            v,
            name=obj.name,
            table_height=table_height,
            normals=obj.normals,
            k=obj.k,
            complete=complete,
        )
    except InputError as exc:
        if exc.field.endswith("viewpoint"):
            raise InputError(viewpoint_field, exc.problem) from None
        raise


def _resolve_object(
    text: str | os.PathLike[str], shared_dir: str | os.PathLike[str] | None
) -> ObjectModel:
    """:func:`resolve_object` with its errors named ``object``."""
    if isinstance(text, os.PathLike):
        text = os.fspath(text)
    if not isinstance(text, str) or not text:
        raise InputError("object", f"expected a name or a file path, got {text!r}")
    if text in BUILTIN_OBJECTS:
        return builtin_object(text)
    ycb = ycb_dir(shared_dir)
    name = text[len(YCB_PREFIX) :] if text.startswith(YCB_PREFIX) else text
    if os.sep not in name and "/" not in name and (ycb / f"{name}.ply").is_file():
        return load_object(ycb / f"{name}.ply")
    path = Path(text)
    if path.is_file():
        return load_object(path)
    if path.is_dir():
        raise InputError("object", f"'{text}' is a folder; expected a file or an object name")
    names = list(BUILTIN_OBJECTS) + [_ycb_label(n) for n in _ycb_names(ycb)]
    near = difflib.get_close_matches(text, names, n=1, cutoff=0.6)
    hint = f"; did you mean {near[0]!r}?" if near else ""
    if text.startswith(YCB_PREFIX):
        what = f"no YCB scan '{name}.ply' in {ycb}"
    elif path.suffix.lower() in MESH_SUFFIXES + CLOUD_SUFFIXES or path.parent != Path("."):
        what = f"file '{text}' not found"
    else:
        what = f"'{text}' is not a built-in object, a YCB scan or a file"
    ycb_names = ", ".join(_ycb_names(ycb)) or f"none (no {ycb}; set ARMHAND_SHARED)"
    raise InputError(
        "object",
        f"{what} (built-in: {', '.join(BUILTIN_OBJECTS)}; YCB: {ycb_names}; or a mesh/cloud "
        f"file {'/'.join(MESH_SUFFIXES + CLOUD_SUFFIXES)}){hint}",
    )


def _ycb_label(stem: str) -> str:
    """The name that selects a YCB scan: its stem, or ``ycb:<stem>`` where a built-in has it."""
    return f"{YCB_PREFIX}{stem}" if stem in BUILTIN_OBJECTS else stem


def describe_objects(shared_dir: str | os.PathLike[str] | None = None) -> list[dict[str, Any]]:
    """One entry per object :func:`resolve_object` knows by name, for a listing (a CLI's
    ``objects --json``): ``name`` (what ``--object`` takes), ``kind`` (``"builtin"`` or
    ``"ycb"``), ``description`` and ``size_m``, the extents ``[dx, dy, dz]`` (metres) of its
    axis-aligned bounding box in its model frame (z up).

    A YCB scan's size is the ``extents_m`` of the folder's ``index.json`` where it lists the
    file (the index's own measurement, checked against the meshes by the test suite), else
    measured on the loaded mesh.
    """
    out: list[dict[str, Any]] = []
    for entry in BUILTIN_OBJECTS.values():
        obj = entry.factory()
        lo, hi = obj.bounds
        out.append(
            {
                "name": entry.name,
                "kind": "builtin",
                "description": entry.description,
                "size_m": [float(v) for v in hi - lo],
            }
        )
    ycb = ycb_dir(shared_dir)
    index: dict[str, Any] = {}
    if (ycb / "index.json").is_file():
        try:
            index = json.loads((ycb / "index.json").read_text())
        except (OSError, ValueError):
            index = {}
    by_file = {e.get("file"): (k, e) for k, e in index.items() if isinstance(e, dict)}
    for stem in _ycb_names(ycb):
        key, meta = by_file.get(f"{stem}.ply", (stem, {}))
        size = meta.get("extents_m")
        if not (isinstance(size, list) and len(size) == 3):
            lo, hi = load_object(ycb / f"{stem}.ply").bounds
            size = hi - lo
        source = meta.get("source_repo")
        description = f"YCB scan '{key}'" + (
            f" ({source}, {meta.get('licence', 'licence unknown')})" if source else ""
        )
        out.append(
            {
                "name": _ycb_label(stem),
                "kind": "ycb",
                "description": description,
                "size_m": [float(v) for v in size],
            }
        )
    return out
