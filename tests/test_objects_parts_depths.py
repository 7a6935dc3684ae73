"""Depths in a union of convex parts (armhand.core.objects.parts): the compiled, early-stopping
kernel against the plain formula ``max_k min_f -(a_f . p + b_f)`` written with numpy, and
against geometry that does not use the planes at all (points of a box's own parts)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from armhand.core.objects.parts import ConvexParts, union_depths


def _formula(P: np.ndarray, equations: list[np.ndarray]) -> np.ndarray:
    out = np.full(len(P), -np.inf)
    for eq in equations:
        out = np.maximum(out, -(P @ eq[:, :3].T + eq[:, 3]).max(axis=1))
    return out


def _parts(rng: np.random.Generator, k: int) -> ConvexParts:
    verts, eqs = [], []
    for _ in range(k):
        c = rng.uniform(-0.05, 0.05, 3)
        pts = c + rng.normal(scale=0.02, size=(20, 3))
        h = ConvexHull(pts)
        verts.append(pts[h.vertices])
        eqs.append(np.asarray(h.equations))
    return ConvexParts(tuple(verts), tuple(eqs), np.zeros(0, dtype=np.int64))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 12))
def test_matches_the_formula(seed: int, k: int) -> None:
    rng = np.random.default_rng(seed)
    parts = _parts(rng, k)
    P = rng.uniform(-0.1, 0.1, size=(300, 3))
    np.testing.assert_allclose(parts.depths(P), _formula(P, list(parts.equations)), atol=1e-15)


def test_box_depths_are_distances_to_the_faces() -> None:
    """One part, the unit box: inside, the depth is the distance to the nearest face."""
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    h = ConvexHull(corners)
    parts = ConvexParts((corners,), (np.asarray(h.equations),), np.zeros(0, dtype=np.int64))
    rng = np.random.default_rng(1)
    P = rng.uniform(0, 1, size=(200, 3))
    expected = np.minimum(P, 1 - P).min(axis=1)
    np.testing.assert_allclose(parts.depths(P), expected, atol=1e-12)
    outside = np.array([[2.0, 0.5, 0.5], [0.5, -0.25, 0.5]])
    np.testing.assert_allclose(parts.depths(outside), [-1.0, -0.25], atol=1e-12)


def test_no_parts_and_no_points() -> None:
    empty = np.zeros((0, 4))
    assert union_depths(np.zeros((2, 3)), empty, np.array([0])).tolist() == [-np.inf, -np.inf]
    parts = _parts(np.random.default_rng(2), 3)
    assert parts.depths(np.zeros((0, 3))).shape == (0,)


@pytest.mark.parametrize("name", ["mug", "ycb:power_drill"])
def test_real_meshes(name: str) -> None:
    """The parts of a real concave mesh (the built-in mug; the YCB drill where the shared data is
    present): the compiled depths equal the formula on its own vertices and points around it."""
    from armhand.core.errors import InputError
    from armhand.core.objects.catalogue import resolve_object

    try:
        obj = resolve_object(name)
    except (InputError, FileNotFoundError):
        pytest.skip(f"{name} is not available here")
    if not obj.has_parts:
        pytest.skip(f"{name} is not seen as parts")
    parts = obj.convex_parts()
    rng = np.random.default_rng(3)
    lo, hi = obj.points.min(axis=0), obj.points.max(axis=0)
    P = np.vstack([obj.points[:2000], rng.uniform(lo - 0.01, hi + 0.01, size=(2000, 3))])
    np.testing.assert_allclose(parts.depths(P), _formula(P, list(parts.equations)), atol=1e-15)
