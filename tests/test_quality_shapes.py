"""quality's sampling on the one object type: built-in shapes, meshes and clouds give surface
points with INWARD unit normals (the push direction) and random grasps about the centroid."""

import numpy as np
import pytest

from armhand.core.objects import ObjectModel, load_object
from quality.shapes import Box, Cylinder, Ellipsoid, Sphere, random_grasp


@pytest.mark.parametrize(
    "shape",
    [Box(0.05, 0.03, 0.08), Cylinder(0.03, 0.05), Sphere(0.04), Ellipsoid(0.06, 0.04, 0.03)],
)
def test_points_on_surface_and_normals_inward(shape) -> None:  # type: ignore[no-untyped-def]
    p, n = shape.sample(500, np.random.default_rng(0))
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)
    # inward: a small step along the normal stays inside, a step against it leaves
    inside = _implicit(shape)
    assert np.all(inside(p + 1e-4 * n) < 0)
    assert np.all(inside(p - 1e-4 * n) > 0)
    assert np.all(np.abs(inside(p)) < 1e-9)


def _implicit(shape):  # type: ignore[no-untyped-def]
    if isinstance(shape, Box):
        return lambda x: np.max(np.abs(x) - shape.half, axis=1)
    if isinstance(shape, Sphere):
        return lambda x: np.linalg.norm(x, axis=1) - shape.r
    if isinstance(shape, Ellipsoid):
        return lambda x: np.linalg.norm(x / shape.axes, axis=1) - 1.0
    return lambda x: np.maximum(np.hypot(x[:, 0], x[:, 1]) - shape.r, np.abs(x[:, 2]) - shape.h)


def test_mesh_normals_point_inwards_on_a_cube_mesh() -> None:
    cube = Box(0.05, 0.05, 0.05)
    for faces in (cube.faces, cube.faces[:, ::-1]):  # either winding: the signed volume decides
        for orient in ("winding", "centroid"):
            m = ObjectModel("cube", cube.points, faces, orient=orient)
            p, n = m.sample(300, np.random.default_rng(1))
            assert np.all(np.max(np.abs(p), axis=1) == pytest.approx(0.05))
            assert np.all(np.sum(n * (m.centroid - p), axis=1) > 0)


def test_random_grasp_on_a_mesh_and_a_cloud_is_about_the_centroid() -> None:
    sphere = Sphere(0.05).translated([0.3, 0.1, 0.2])
    mesh = ObjectModel("mesh", sphere.points, sphere.faces)
    cloud = ObjectModel("cloud", sphere.sample(400, np.random.default_rng(2))[0])
    for obj in (sphere, mesh, cloud):
        g = random_grasp(obj, 4, np.random.default_rng(3))
        np.testing.assert_allclose(g.c, obj.centroid)
        radial = (g.points - [0.3, 0.1, 0.2]) / 0.05
        assert np.all(np.sum(g.normals * radial, axis=1) < -0.9)  # inward on the sphere


@pytest.mark.shared
def test_ycb_meshes_load(shared_data) -> None:  # type: ignore[no-untyped-def]
    m = load_object(shared_data / "objects" / "ycb" / "banana.ply")
    p, n = m.sample(100, np.random.default_rng(0))
    assert p.shape == (100, 3) and np.allclose(np.linalg.norm(n, axis=1), 1.0)
    assert np.ptp(m.points, axis=0).max() < 0.3  # metres
    assert np.mean(np.sum(n * (m.centroid - p), axis=1) > 0) > 0.7  # mostly towards the middle
