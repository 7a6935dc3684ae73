"""Reading objects from files and writing meshes: :func:`load_object`, :func:`write_ply`.

Meshes: PLY, OBJ, STL, OFF, glTF (trimesh, ``process=False`` so that the file's vertex order is
kept; exactly repeated vertices, as STL stores them, are merged in first-seen order). Point
clouds: a PLY or OBJ without faces, ``.npy`` (an ``(N, 3)`` or ``(N, 6)`` array), ``.xyz``,
``.txt``, ``.pts`` (whitespace) or ``.csv`` (commas) with 3 columns (x y z) or 6 (x y z nx ny nz,
outward normals); a PLY's ``nx ny nz`` vertex properties are read too. Metres. Every problem is
a one-line :class:`~armhand.core.errors.InputError` with the field ``object`` naming the file and
what is wrong (missing, unknown type, unparsable, NaN, too few points, all the same point, on
a line or in a plane, smaller than 1 mm: :func:`~armhand.core.objects.model.check_spread`).
"""

from __future__ import annotations

import os
import warnings
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.objects.model import MIN_CLOUD_POINTS, ObjectModel

__all__ = ["load_object", "write_ply", "MESH_SUFFIXES", "CLOUD_SUFFIXES", "MIN_CLOUD_POINTS"]


MESH_SUFFIXES = (".ply", ".stl", ".obj", ".off", ".glb", ".gltf")
CLOUD_SUFFIXES = (".xyz", ".txt", ".csv", ".npy", ".pts")


def load_object(
    path: str | os.PathLike[str], orient: str | None = None, k: int = 12
) -> ObjectModel:
    """Read a mesh or a point cloud (module docstring) into an :class:`ObjectModel`.

    Args:
        path: the file; its stem becomes the object's name.
        orient: a mesh's outward side (``"winding"``/``"centroid"``); ``None``: ``"winding"``
            when trimesh finds the winding consistent, else ``"centroid"``.
        k: neighbours for a cloud's normal estimation.
    """
    p = os.fspath(path)
    if not os.path.isfile(p):
        raise InputError("object", f"'{p}' does not exist")
    suffix = os.path.splitext(p)[1].lower()
    name = os.path.splitext(os.path.basename(p))[0]
    if suffix in MESH_SUFFIXES:
        return _load_mesh_file(p, name, orient, k)
    if suffix in CLOUD_SUFFIXES:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # an empty file: reported below by its shape
                arr = (
                    np.load(p, allow_pickle=False)
                    if suffix == ".npy"
                    else np.loadtxt(p, delimiter="," if suffix == ".csv" else None, ndmin=2)
                )
        except Exception as exc:  # numpy raises ValueError, OSError, EOFError, ...
            raise InputError("object", f"cannot read point cloud '{p}': {exc}") from None
        arr = np.asarray(arr)
        if arr.ndim != 2 or arr.shape[1] not in (3, 6) or arr.dtype.kind not in "iuf":
            raise InputError(
                "object",
                f"'{p}': expected N x 3 (x y z) or N x 6 (x y z nx ny nz) numbers, "
                f"got shape {arr.shape} ({arr.dtype})",
            )
        normals = arr[:, 3:6] if arr.shape[1] == 6 else None
        return _cloud(p, name, arr[:, :3], normals, k)
    raise InputError(
        "object",
        f"'{p}': unsupported file type '{suffix}'; expected one of "
        f"{', '.join(MESH_SUFFIXES + CLOUD_SUFFIXES)}",
    )


def _load_mesh_file(p: str, name: str, orient: str | None, k: int) -> ObjectModel:
    import trimesh

    try:
        loaded: Any = trimesh.load(p, process=False)
    except Exception as exc:  # trimesh raises many types for malformed files
        raise InputError("object", f"cannot read '{p}': {exc}") from None
    if isinstance(loaded, trimesh.Scene):
        geoms = list(loaded.geometry.values())
        meshes = [g for g in geoms if isinstance(g, trimesh.Trimesh) and len(g.faces)]
        if meshes:
            loaded = trimesh.util.concatenate(meshes) if len(meshes) > 1 else meshes[0]
        elif geoms:
            loaded = geoms[0]
        else:
            raise InputError("object", f"'{p}' holds no geometry")
    verts = np.asarray(getattr(loaded, "vertices", np.zeros((0, 3))), dtype=float)
    faces = np.asarray(getattr(loaded, "faces", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
    if len(faces) == 0:  # a PLY/OBJ of vertices only: a point cloud
        return _cloud(p, name, verts, _ply_normals(loaded, len(verts)), k)
    _check_finite(p, "vertices", verts)
    verts, faces = _merge_repeated(verts, faces)
    if orient is None:
        consistent = bool(trimesh.Trimesh(verts, faces, process=False).is_winding_consistent)
        orient = "winding" if consistent else "centroid"
    try:
        return ObjectModel(name, verts, faces, orient=orient)
    except InputError as exc:
        raise InputError("object", f"'{p}': {exc}") from None


def _ply_normals(loaded: Any, n: int) -> FloatArray | None:
    """A PLY's ``nx ny nz`` vertex properties, if present."""
    raw = getattr(loaded, "metadata", {}).get("_ply_raw", {})
    props = raw.get("vertex", {}).get("data", None)
    if props is None or not all(c in props.dtype.names for c in ("nx", "ny", "nz")):
        return None
    out = np.column_stack([props["nx"], props["ny"], props["nz"]]).astype(float)
    return out if len(out) == n else None


def _check_finite(p: str, what: str, arr: FloatArray) -> None:
    bad = np.flatnonzero(~np.isfinite(arr).all(axis=1)) if arr.ndim == 2 else np.zeros(0, int)
    if len(bad):
        raise InputError(
            "object", f"'{p}': {what}[{bad[0]}] is not finite ({len(bad)} rows with NaN/inf)"
        )


def _cloud(p: str, name: str, pts: FloatArray, normals: FloatArray | None, k: int) -> ObjectModel:
    pts = np.asarray(pts, dtype=float).reshape(-1, 3)
    _check_finite(p, "points", pts)
    if len(pts) < MIN_CLOUD_POINTS:
        raise InputError(
            "object", f"'{p}': a point cloud needs >= {MIN_CLOUD_POINTS} points, got {len(pts)}"
        )
    if normals is not None:
        _check_finite(p, "normals", normals)
    else:
        distinct = len(np.unique(pts, axis=0))
        if 1 < distinct < MIN_CLOUD_POINTS:  # one point: check_spread names it
            raise InputError(
                "object",
                f"'{p}': normal estimation needs >= {MIN_CLOUD_POINTS} distinct points, got "
                f"{distinct} ({len(pts)} in all)",
            )
    try:
        return ObjectModel(name, pts, normals=normals, k=k)
    except InputError as exc:
        raise InputError("object", f"'{p}': {exc}") from None


def _merge_repeated(verts: FloatArray, faces: NDArray[np.int64]) -> tuple[FloatArray, Any]:
    """Merge exactly repeated vertices (first occurrence kept, in order); faces re-indexed."""
    _, first, inverse = np.unique(verts, axis=0, return_index=True, return_inverse=True)
    if len(first) == len(verts):
        return verts, faces
    order = np.argsort(first)  # unique rows in first-seen order
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return verts[first[order]], rank[np.asarray(inverse).ravel()][faces]


def write_ply(path: str | os.PathLike[str], obj: ObjectModel, digits: int = 6) -> None:
    """Write a mesh as ASCII PLY (fixed ``digits`` decimals, so the file is reproducible)."""
    if obj.faces is None:
        raise InputError("object", "write_ply needs a mesh (faces), got a point cloud")
    lines = [
        "ply",
        "format ascii 1.0",
        f"comment {obj.name}: written by armhand.core.objects.write_ply (metres)",
        f"element vertex {len(obj.points)}",
        "property float x",
        "property float y",
        "property float z",
        f"element face {len(obj.faces)}",
        "property list uchar int vertex_indices",
        "end_header",
    ]
    lines += [" ".join(f"{v:.{digits}f}" for v in p) for p in obj.points]
    lines += ["3 " + " ".join(str(int(i)) for i in f) for f in obj.faces]
    with open(path, "w", encoding="ascii", newline="\n") as fh:
        fh.write("\n".join(lines) + "\n")
