"""Objects to grasp: triangle meshes (PLY, STL, OBJ, OFF via trimesh) and point clouds.

:func:`load_object` reads a file into an :class:`ObjectModel`: vertices and faces for a mesh, or
points only for a cloud (``.xyz``, ``.txt``, ``.csv`` with N x 3 columns, or ``.npy``), metres.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armhand.errors import InputError
from armhand.validation import as_points

__all__ = ["ObjectModel", "load_object", "MESH_SUFFIXES", "CLOUD_SUFFIXES"]

MESH_SUFFIXES = (".ply", ".stl", ".obj", ".off", ".glb", ".gltf")
CLOUD_SUFFIXES = (".xyz", ".txt", ".csv", ".npy", ".pts")


@dataclass
class ObjectModel:
    """An object: ``points`` (N, 3) and, for a mesh, ``faces`` (M, 3) indices into them."""

    name: str
    points: NDArray[np.float64]
    faces: NDArray[np.int64] | None = None

    @property
    def centroid(self) -> NDArray[np.float64]:
        """Mean of the points (the thesis' centre-of-mass estimate, erratum 7)."""
        return np.asarray(self.points.mean(axis=0))

    @property
    def bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Axis-aligned (min, max) corners."""
        return self.points.min(axis=0), self.points.max(axis=0)

    def to_coal(self) -> Any:
        """A coal geometry: the triangle mesh (BVH) or, for a point cloud, its convex hull."""
        if self.faces is not None:
            return _bvh(self.points, self.faces)
        from scipy.spatial import ConvexHull

        hull = ConvexHull(self.points)
        index = {int(v): k for k, v in enumerate(hull.vertices)}
        tris = np.array([[index[int(i)] for i in f] for f in hull.simplices], dtype=np.int64)
        return _bvh(self.points[hull.vertices], tris)

    def translated(self, offset: NDArray[np.float64]) -> ObjectModel:
        """A copy moved by ``offset``."""
        return ObjectModel(self.name, self.points + np.asarray(offset, float), self.faces)

    def resting_at(self, xy: NDArray[np.float64], z: float = 0.0) -> ObjectModel:
        """A copy whose lowest point lies on the plane ``z`` with its centre above ``xy``."""
        lo, hi = self.bounds
        centre = (lo + hi) / 2
        return self.translated(np.array([xy[0] - centre[0], xy[1] - centre[1], z - lo[2]]))


def _bvh(vertices: NDArray[np.float64], triangles: NDArray[np.int64]) -> Any:
    import coal

    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(triangles), len(vertices))
    bvh.addVertices(vertices)
    bvh.addTriangles(triangles)
    bvh.endModel()
    return bvh


def load_object(path: str | os.PathLike[str]) -> ObjectModel:
    """Read a mesh or a point cloud; a one-line :class:`InputError` for unreadable files."""
    p = os.fspath(path)
    if not os.path.isfile(p):
        raise InputError("object", f"'{p}' does not exist")
    suffix = os.path.splitext(p)[1].lower()
    name = os.path.splitext(os.path.basename(p))[0]
    if suffix in MESH_SUFFIXES:
        import trimesh

        try:
            mesh: Any = trimesh.load(p, force="mesh", process=False)
        except Exception as exc:  # trimesh raises many types for malformed files
            raise InputError("object", f"cannot read mesh '{p}': {exc}") from None
        verts = np.asarray(mesh.vertices, dtype=float)
        faces = np.asarray(mesh.faces, dtype=np.int64)
        if len(verts) < 4 or len(faces) < 1:
            raise InputError("object", f"'{p}' has no usable triangles")
        return ObjectModel(name, as_points("object vertices", verts, 4), faces)
    if suffix in CLOUD_SUFFIXES:
        try:
            pts = (
                np.load(p)
                if suffix == ".npy"
                else np.loadtxt(p, delimiter=None if suffix != ".csv" else ",")
            )
        except Exception as exc:
            raise InputError("object", f"cannot read point cloud '{p}': {exc}") from None
        pts = np.atleast_2d(pts)
        if pts.ndim != 2 or pts.shape[1] < 3:
            raise InputError("object", f"'{p}': expected N x 3 columns, got shape {pts.shape}")
        return ObjectModel(name, as_points("object points", pts[:, :3], 4))
    raise InputError(
        "object",
        f"unsupported file type '{suffix}'; expected one of {MESH_SUFFIXES + CLOUD_SUFFIXES}",
    )
