import numpy as np
import pytest

from armhand.core.errors import InputError
from armhand.core.frames import make_transform, random_rotation
from quality.grasp import Grasp

P = [[0.05, 0, 0], [-0.05, 0, 0], [0, 0.05, 0]]
N = [[-1.0, 0, 0], [1.0, 0, 0], [0, -1.0, 0]]


def test_center_defaults() -> None:
    g = Grasp.create(P, N)
    np.testing.assert_allclose(g.c, np.mean(P, axis=0))
    cloud = np.array([[0, 0, 0], [0.2, 0.0, 0.0]])
    g2 = Grasp.create(P, N, object_points=cloud)
    np.testing.assert_allclose(g2.c, [0.1, 0, 0])
    g3 = Grasp.create(P, N, center=[1, 2, 3], object_points=cloud)
    np.testing.assert_allclose(g3.c, [1, 2, 3])


@pytest.mark.parametrize(
    ("points", "normals", "kw", "field"),
    [
        (P, [[0, 0, 0]] + N[1:], {}, "normals[0]"),
        (P, [[np.nan, 0, 1]] + N[1:], {}, "normals"),
        (P, [[2.0, 0, 0]] + N[1:], {}, "normals[0]"),
        (P, N[:2], {}, "normals"),
        (P[:1], N[:1], {}, "points"),
        (P, N, {"mu": 0.0}, "mu"),
        (P, N, {"mu": -0.3}, "mu"),
        (P, N, {"gamma": -1.0}, "gamma"),
        (P, N, {"contact": "rigid"}, "contact"),
        (P, N, {"center": [0, 0]}, "center"),
        ([[0, 0]] * 3, N, {}, "points"),
    ],
)
def test_bad_input_names_the_field(points, normals, kw, field) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InputError) as exc:
        Grasp.create(points, normals, **kw)
    assert exc.value.field == field
    assert "\n" not in str(exc.value)


def test_from_dict_prefixes_field() -> None:
    with pytest.raises(InputError) as exc:
        Grasp.from_dict({"points": P, "normals": N[:2]}, where="grasps[3]")
    assert exc.value.field == "grasps[3].normals"
    with pytest.raises(InputError, match=r"grasps\[0\].normals: missing"):
        Grasp.from_dict({"points": P}, where="grasps[0]")


def test_transformed_moves_everything() -> None:
    rng = np.random.default_rng(1)
    T = make_transform(random_rotation(rng), rng.normal(size=3))
    g = Grasp.create(P, N, center=[0.01, 0.02, 0.03])
    h = g.transformed(T)
    np.testing.assert_allclose(h.points, np.asarray(P) @ T[:3, :3].T + T[:3, 3])
    np.testing.assert_allclose(h.normals, np.asarray(N) @ T[:3, :3].T, atol=1e-12)
    np.testing.assert_allclose(h.c, T[:3, :3] @ [0.01, 0.02, 0.03] + T[:3, 3])
    assert Grasp.from_dict(g.to_dict()).to_dict() == g.to_dict()
