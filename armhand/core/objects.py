"""Objects to grasp: triangle meshes (PLY, STL, OBJ, OFF via trimesh) and point clouds.

:func:`load_object` reads a file into an :class:`ObjectModel`: vertices and faces for a mesh, or
points only for a cloud (``.xyz``, ``.txt``, ``.csv`` with N x 3 columns, or ``.npy``), metres.
:func:`mug` builds the packaged example mesh procedurally (``armhand/data/mug.ply`` is its output,
written by :func:`write_ply`; a test checks the two agree).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armhand.core.errors import InputError
from armhand.core.validation import as_points

__all__ = ["ObjectModel", "load_object", "mug", "write_ply", "MESH_SUFFIXES", "CLOUD_SUFFIXES"]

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


def _revolve(
    profile: list[tuple[float, float]], segments: int
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """A closed surface of revolution about z from a profile ``(r, z)`` that starts and ends on
    the axis (``r = 0``), traversed so that the outside lies to its right in the (r, z) plane;
    faces are counter-clockwise seen from outside (outward normals)."""
    inner = profile[1:-1]
    phi = 2 * np.pi * np.arange(segments) / segments
    c, s = np.cos(phi), np.sin(phi)
    verts = [np.array([0.0, 0.0, profile[0][1]])]
    for r, z in inner:
        verts.extend(np.column_stack([r * c, r * s, np.full(segments, z)]))
    verts.append(np.array([0.0, 0.0, profile[-1][1]]))
    last = 1 + len(inner) * segments
    faces: list[list[int]] = []
    for k in range(segments):
        k1 = (k + 1) % segments
        faces.append([0, 1 + k1, 1 + k])  # the fan at the start point
        for ring in range(len(inner) - 1):
            a, b = 1 + ring * segments, 1 + (ring + 1) * segments
            faces.append([a + k, a + k1, b + k1])
            faces.append([a + k, b + k1, b + k])
        e = 1 + (len(inner) - 1) * segments
        faces.append([e + k, e + k1, last])  # the fan at the end point
    return np.array(verts), np.array(faces, dtype=np.int64)


def _tube(
    centre: NDArray[np.float64],
    radius: float,
    tube_radius: float,
    half_angle: float,
    along: int,
    around: int,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """A closed tube (capped torus sector) in the xz-plane: its centre line is the arc
    ``centre + radius (cos t, 0, sin t)``, ``|t| <= half_angle``; outward-facing triangles."""
    t = np.linspace(-half_angle, half_angle, along + 1)
    u = 2 * np.pi * np.arange(around) / around
    verts = []
    for tk in t:
        radial = np.array([np.cos(tk), 0.0, np.sin(tk)])
        for uj in u:
            offset = tube_radius * (np.cos(uj) * radial + np.sin(uj) * np.array([0.0, 1.0, 0.0]))
            verts.append(centre + radius * radial + offset)
    n = len(verts)
    verts.append(centre + radius * np.array([np.cos(t[0]), 0.0, np.sin(t[0])]))
    verts.append(centre + radius * np.array([np.cos(t[-1]), 0.0, np.sin(t[-1])]))
    faces: list[list[int]] = []
    for i in range(along):
        for j in range(around):
            j1 = (j + 1) % around
            a, b = i * around, (i + 1) * around
            faces.append([a + j, b + j1, b + j])
            faces.append([a + j, a + j1, b + j1])
    last = along * around
    for j in range(around):
        j1 = (j + 1) % around
        faces.append([n, j1, j])
        faces.append([n + 1, last + j, last + j1])
    return np.array(verts), np.array(faces, dtype=np.int64)


def mug(
    radius: float = 0.04,
    height: float = 0.095,
    wall: float = 0.004,
    segments: int = 32,
) -> ObjectModel:
    """A mug: a hollow cylinder with a bottom (one closed surface of revolution, a regular
    ``segments``-gon in section) and a C-shaped handle on the +x side (a closed tube whose ends lie
    inside the wall), standing on ``z = 0`` with its axis on z; metres, outward normals.

    The body's volume is ``(segments / 2) sin(2 pi / segments) (radius^2 height - (radius -
    wall)^2 (height - wall))`` (a polygonal cylinder minus its polygonal cavity).
    """
    ri = radius - wall
    profile = [(0.0, 0.0), (radius, 0.0), (radius, height), (ri, height), (ri, wall), (0.0, wall)]
    v_body, f_body = _revolve(profile, segments)
    arc, tube_r, inset = 0.03, 0.006, 0.01
    # the handle's ends sit at mid-wall: radius - inset + arc cos(t0) = radius - wall / 2
    half_angle = float(np.arccos((inset - wall / 2) / arc))
    v_h, f_h = _tube(np.array([radius - inset, 0.0, height / 2]), arc, tube_r, half_angle, 16, 12)
    points = np.vstack([v_body, v_h])
    faces = np.vstack([f_body, f_h + len(v_body)])
    return ObjectModel("mug", points, faces)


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
