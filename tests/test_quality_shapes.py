import numpy as np
import pytest

from quality.shapes import Box, Cylinder, Ellipsoid, MeshObject, Sphere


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


def test_mesh_object_normals_point_inwards_on_a_cube_mesh() -> None:
    v = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float) * 0.05
    f = np.array(
        [
            [0, 1, 3],
            [0, 3, 2],
            [4, 6, 7],
            [4, 7, 5],
            [0, 4, 5],
            [0, 5, 1],
            [2, 3, 7],
            [2, 7, 6],
            [0, 2, 6],
            [0, 6, 4],
            [1, 5, 7],
            [1, 7, 3],
        ]
    )
    for faces in (f, f[:, ::-1]):  # either winding: the signed volume fixes the orientation
        for orient in ("winding", "centroid"):
            m = MeshObject(v, faces, orient=orient)
            p, n = m.sample(300, np.random.default_rng(1))
            assert np.all(np.max(np.abs(p), axis=1) == pytest.approx(0.05))
            assert np.all(np.sum(n * (m.center - p), axis=1) > 0)


@pytest.mark.shared
def test_ycb_meshes_load(shared_data) -> None:  # type: ignore[no-untyped-def]
    m = MeshObject.load(shared_data / "objects" / "ycb" / "banana.ply")
    p, n = m.sample(100, np.random.default_rng(0))
    assert p.shape == (100, 3) and np.allclose(np.linalg.norm(n, axis=1), 1.0)
    assert np.ptp(m.vertices, axis=0).max() < 0.3  # metres
    # inward: stepping 1 mm along the normal from a sampled point enters the closed-ish scan,
    # i.e. the ray from there against the normal leaves through the sampled face's side
    assert np.mean(np.sum(n * (m.center - p), axis=1) > 0) > 0.7  # mostly towards the middle
