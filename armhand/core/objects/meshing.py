"""Triangle meshes of the built-in shapes, all with outward (counter-clockwise from outside) faces.

* :func:`box_mesh`: the 8 corners and 12 triangles of an axis-aligned box;
* :func:`revolve`: a closed surface of revolution about z from an ``(r, z)`` profile (spheres,
  cylinders, the mug's body); a regular ``segments``-gon in every section;
* :func:`tube`: a closed tube along a circular arc (the mug's handle);
* :func:`coal_mesh_arrays`: the vertices and triangles of a coal mesh or convex polytope.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray, IntArray

__all__ = ["box_mesh", "revolve", "tube", "sphere_profile", "coal_mesh_arrays"]


def box_mesh(half: FloatArray) -> tuple[FloatArray, IntArray]:
    """The box ``|x_i| <= half_i``: vertex ``4 i + 2 j + k`` is ``((-1)^(i+1) a, (-1)^(j+1) b,
    (-1)^(k+1) c)``; two outward triangles per face."""
    v = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    faces = np.array(
        [
            [0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
            [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3],
        ],
        dtype=np.int64,
    )  # fmt: skip
    return v * np.asarray(half, float), faces


def sphere_profile(radius: float, rings: int) -> list[tuple[float, float]]:
    """The meridian ``(r sin t, -r cos t)``, ``t = k pi / rings``, from the south to the north
    pole (the outside on its right), for :func:`revolve`."""
    t = np.pi * np.arange(rings + 1) / rings
    prof = [(float(radius * np.sin(a)), float(-radius * np.cos(a))) for a in t]
    prof[0], prof[-1] = (0.0, -radius), (0.0, radius)
    return prof


def revolve(profile: list[tuple[float, float]], segments: int) -> tuple[FloatArray, IntArray]:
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


def tube(
    centre: FloatArray,
    radius: float,
    tube_radius: float,
    half_angle: float,
    along: int,
    around: int,
) -> tuple[FloatArray, IntArray]:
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


def coal_mesh_arrays(geometry: Any) -> tuple[FloatArray, IntArray]:
    """The vertices ``(V, 3)`` and triangles ``(T, 3)`` of a coal BVH mesh, or of a
    ``coal.Convex`` (its polygons, triangles when built by Qhull's ``Qt``)."""
    if hasattr(geometry, "vertices") and callable(geometry.vertices):
        verts = np.asarray(geometry.vertices(), dtype=float)
    else:
        verts = np.array([geometry.vertices(i) for i in range(geometry.num_vertices)], dtype=float)
    if hasattr(geometry, "num_tris"):
        tris = [geometry.tri_indices(i) for i in range(geometry.num_tris)]
        faces = np.array([[t[0], t[1], t[2]] for t in tris], dtype=np.int64)
    else:
        polys = [geometry.polygons(i) for i in range(geometry.num_polygons)]
        faces = np.array([[p[0], p[1], p[2]] for p in polys], dtype=np.int64)
    return verts, faces
