"""robots.composed.convex_collision_meshes: the Panda's link meshes become coal.Convex (the
same solid: distances to spheres outside agree with example-robot-data's own BVH meshes, and a
sphere inside a link now has a negative distance, which the BVH's surface distance cannot
give), and a mesh that is not convex stays a BVH."""

from __future__ import annotations

from typing import Any

import coal
import numpy as np
import pytest

from robots.composed import convex_collision_meshes


def _distance(a: Any, Ta: Any, b: Any, Tb: Any) -> float:
    return float(coal.distance(a, Ta, b, Tb, coal.DistanceRequest(), coal.DistanceResult()))


@pytest.fixture(scope="module")
def panda_meshes() -> list[tuple[str, Any, Any]]:
    """``(name, BVH, Convex)`` of every Panda link mesh: example-robot-data's collision model
    loaded afresh, and the same model converted."""
    import example_robot_data as erd

    raw = erd.load("panda").collision_model
    converted = erd.load("panda").collision_model
    names = convex_collision_meshes(converted)
    out = []
    for name in names:
        bvh = raw.geometryObjects[raw.getGeometryId(name)].geometry
        cvx = converted.geometryObjects[converted.getGeometryId(name)].geometry
        out.append((name, bvh, cvx))
    return out


def test_the_panda_links_are_convex_and_keep_their_distances(panda_meshes: Any) -> None:
    assert len(panda_meshes) >= 8  # panda_link0 .. panda_link7 (and the hand's)
    rng = np.random.default_rng(0)
    I = coal.Transform3s()
    ball = coal.Sphere(0.01)
    for name, bvh, cvx in panda_meshes:
        assert isinstance(cvx, coal.Convex), name
        V = np.asarray(bvh.vertices(), dtype=float)
        centre, size = V.mean(axis=0), np.ptp(V, axis=0).max()
        for _ in range(10):  # spheres 1-10 cm beyond the link's bounding radius
            u = rng.normal(size=3)
            u /= np.linalg.norm(u)
            T = coal.Transform3s(np.eye(3), centre + u * (size + rng.uniform(0.01, 0.1)))
            d_bvh, d_cvx = _distance(bvh, I, ball, T), _distance(cvx, I, ball, T)
            assert d_cvx == pytest.approx(d_bvh, abs=2e-5), name
        inside = coal.Transform3s(np.eye(3), centre)
        assert _distance(cvx, I, coal.Sphere(1e-3), inside) < 0.0, name


def test_a_mesh_that_is_not_convex_stays_a_bvh() -> None:
    """An L of two boxes meeting along a face (its hull a quarter bigger) is left as it is; a
    single box mesh is made convex."""
    import pinocchio as pin
    import trimesh

    def bvh(mesh: Any) -> Any:
        m = coal.BVHModelOBBRSS()
        m.beginModel(len(mesh.faces), len(mesh.vertices))
        m.addVertices(np.asarray(mesh.vertices, dtype=float))
        m.addTriangles(np.asarray(mesh.faces, dtype=np.int64))
        m.endModel()
        return m

    a = trimesh.creation.box([0.02, 0.01, 0.01])
    b = trimesh.creation.box([0.01, 0.02, 0.01])
    b.apply_translation([-0.005, 0.015, 0.0])
    ell = trimesh.util.concatenate([a, b])  # the two boxes meet along a face
    gm = pin.GeometryModel()
    for name, mesh in (("ell", ell), ("box", a)):
        gm.addGeometryObject(pin.GeometryObject(name, 0, pin.SE3.Identity(), bvh(mesh)))
    assert convex_collision_meshes(gm) == ["box"]
    assert isinstance(gm.geometryObjects[0].geometry, coal.BVHModelBase)
    assert isinstance(gm.geometryObjects[1].geometry, coal.Convex)
