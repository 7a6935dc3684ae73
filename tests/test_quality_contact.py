import numpy as np
import pytest

from armhand.core.errors import InputError
from quality.contact import Contact, contact_frames, friction_cone_edges, in_friction_cone


@pytest.mark.parametrize("m", [3, 4, 8, 17])
def test_inscribed_edges_lie_on_the_cone(m: int) -> None:
    e = friction_cone_edges(0.3, m)
    assert e.shape == (m, 3)
    np.testing.assert_allclose(np.hypot(e[:, 0], e[:, 1]), 0.3 * e[:, 2])


@pytest.mark.parametrize("m", [3, 5, 8, 16])
def test_circumscribed_faces_touch_the_cone(m: int) -> None:
    e = friction_cone_edges(0.3, m, circumscribed=True)
    # the midpoint of each side of the polygon at fn = 1 is at radius mu (tangent to the circle)
    mid = 0.5 * (e + np.roll(e, -1, axis=0))
    np.testing.assert_allclose(np.hypot(mid[:, 0], mid[:, 1]), 0.3)


def test_soft_edges_double_with_torsion() -> None:
    e = friction_cone_edges(0.5, 6, gamma=0.2)
    assert e.shape == (12, 4)
    assert np.all(in_friction_cone(e, 0.5, 0.2))
    assert not in_friction_cone(np.array([0.0, 0.0, 1.0, 0.3]), 0.5, 0.2)
    assert not in_friction_cone(np.array([0.6, 0.0, 1.0]), 0.5)


def test_contact_frames_have_normal_as_third_column() -> None:
    rng = np.random.default_rng(0)
    n = rng.normal(size=(20, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    R = contact_frames(n)
    np.testing.assert_allclose(R[:, :, 2], n, atol=1e-12)
    np.testing.assert_allclose(
        np.einsum("nij,nik->njk", R, R), np.broadcast_to(np.eye(3), R.shape), atol=1e-12
    )
    assert np.allclose(np.linalg.det(R), 1.0)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"normal": [0, 0, 0]}, "normal"),
        ({"normal": [0, 0, 2.0]}, "normal"),
        ({"normal": [np.nan, 0, 1]}, "normal"),
        ({"mu": 0.0}, "mu"),
        ({"mu": -1.0}, "mu"),
        ({"gamma": -0.1}, "gamma"),
        ({"model": "squishy"}, "contact"),
    ],
)
def test_contact_rejects_bad_input(kwargs: dict, field: str) -> None:
    args = {"point": [0, 0, 0], "normal": [0, 0, 1], "mu": 0.5, "gamma": 0.1, "model": "hard"}
    args.update(kwargs)
    with pytest.raises(InputError) as exc:
        Contact(**args)
    assert exc.value.field == field
    assert "\n" not in str(exc.value)


def test_bad_edges_count() -> None:
    with pytest.raises(InputError, match="edges"):
        friction_cone_edges(0.3, 2)
