"""Sensor clouds (armhand/core/objects/sensor.py, normals.py, ObjectModel.from_sensor) and the IK's
convex parts of a mesh (armhand/core/objects/parts.py), against closed forms and ray geometry.

Independent references: a box's faces are planes written out by hand; a sphere's true normal at
``p`` is ``(p - c) / |p - c|``; the hidden volume's content is decided by the box's own extent.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from test_core_objects import _l_prism  # the L-shaped prism of the hull-depth tests

from armhand.core.errors import InputError
from armhand.core.objects import ObjectModel
from armhand.core.objects.catalogue import resolve_in_base
from armhand.core.objects.sensor import (
    SIDE_CAMERA,
    TOP_CAMERA,
    DepthCamera,
    camera_looking_at,
    render_cloud,
)

BOX = (0.06, 0.08, 0.10)  # x, y, z extents (m)


def _box(x: float = 0.6, y: float = 0.0, yaw: float = 0.0) -> ObjectModel:
    m = trimesh.creation.box(BOX)
    return ObjectModel("box", m.vertices, m.faces).placed(x, y, yaw)


def _sphere(r: float = 0.04) -> tuple[ObjectModel, np.ndarray]:
    m = trimesh.creation.icosphere(subdivisions=5, radius=r)
    obj = ObjectModel("sphere", m.vertices, m.faces).placed(0.6, 0.0)
    lo, hi = obj.bounds
    return obj, (lo + hi) / 2


def test_a_box_seen_from_the_side_gives_points_on_its_visible_faces() -> None:
    """SIDE_CAMERA at x = 1.1 sees the box's +x face (x = 0.63) and its top (z = 0.10); the true
    hits lie on those planes, the noisy points on their rays at the drawn noise, none on the
    table."""
    obj = _box()
    cam = camera_looking_at(SIDE_CAMERA, obj)
    cloud = render_cloud(obj, cam, np.random.default_rng(0))
    T = cloud.true_points
    on_front = np.abs(T[:, 0] - 0.63) < 1e-9
    on_top = np.abs(T[:, 2] - 0.10) < 1e-9
    assert (on_front | on_top).all() and on_front.sum() > 500 and on_top.sum() > 100
    v = np.asarray(SIDE_CAMERA)
    # each point on its ray, moved by its noise along the ray
    assert np.allclose(cloud.points, T + cloud.noise[:, None] * cloud.directions, atol=1e-12)
    d = (T - v) / np.linalg.norm(T - v, axis=1, keepdims=True)
    assert np.allclose(d, cloud.directions, atol=1e-9)
    assert 0.0013 < cloud.noise.std() < 0.0017 and (cloud.points[:, 2] > 0.002).all()
    # the ray spacing: 2 mm where the rays pass the target, so ~ (60 x 100 mm) / 4 mm^2 on the face
    assert 1200 < on_front.sum() < 1800


def test_a_render_reproduces_bit_for_bit_from_its_seed() -> None:
    obj = _box(0.55, 0.1, 0.7)
    cam = camera_looking_at(TOP_CAMERA, obj)
    a = render_cloud(obj, cam, np.random.default_rng([0, 1, 2]))
    b = render_cloud(obj, cam, np.random.default_rng([0, 1, 2]))
    assert a.points.tobytes() == b.points.tobytes()


def test_viewpoint_normals_on_a_ray_cast_sphere() -> None:
    """On a noisy single-view cloud of a sphere: every normal turned toward the camera; their
    error against the true normals small at the noise (1.5 mm), and the stated uncertainty
    covers the true error at most points."""
    obj, c = _sphere()
    cloud = render_cloud(obj, camera_looking_at(SIDE_CAMERA, obj), np.random.default_rng(3))
    s = cloud.to_object(complete=False)
    n = s.outward_normals
    assert (np.einsum("ij,ij->i", n, np.asarray(SIDE_CAMERA) - s.points) >= 0).all()
    truth = (cloud.true_points - c) / np.linalg.norm(cloud.true_points - c, axis=1, keepdims=True)
    err = np.arccos(np.clip(np.einsum("ij,ij->i", n, truth), -1, 1))
    assert np.degrees(np.median(err)) < 6.0
    covered = (err <= s.normal_uncertainty).mean()
    assert covered > 0.8, covered


def test_a_sensor_cloud_stays_where_it_is_and_hides_its_back() -> None:
    """from_sensor keeps the points where they are (no re-seating; ``smooth=False``: as given;
    smoothed, each moves less than the noise and the cloud's lowest point stays); the volume
    behind the seen surface, down to the table, is occupied: the box's back-bottom corner
    (unseen from the side camera) lies inside the collision hull, a point beside it does not."""
    obj = _box()
    cloud = render_cloud(obj, camera_looking_at(SIDE_CAMERA, obj), np.random.default_rng(0))
    raw = ObjectModel.from_sensor(cloud.points, SIDE_CAMERA, smooth=False, complete=False)
    assert np.array_equal(raw.points, cloud.points)
    s = ObjectModel.from_sensor(cloud.points, SIDE_CAMERA, complete=False)
    moved = np.linalg.norm(s.points - cloud.points, axis=1)
    assert s.is_sensor and np.median(moved) < 0.0015 and moved.max() < 0.006
    assert abs(s.points[:, 2].min() - cloud.points[:, 2].min()) < 0.003
    # smoothing brings the points nearer the true faces than the raw noise
    err = lambda P: np.minimum(np.abs(P[:, 0] - 0.63), np.abs(P[:, 2] - 0.10))  # noqa: E731
    assert np.median(err(s.points)) < 0.5 * np.median(err(cloud.points))
    hidden = np.array([[0.575, 0.0, 0.005], [0.59, 0.03, 0.05]])  # behind the front face
    assert (s.hull_depths(hidden) > 0).all()
    assert (s.hull_depths(np.array([[0.6, 0.09, 0.05], [0.66, 0.0, 0.05]])) < 0).all()


def test_resolve_in_base_names_a_bad_viewpoint(tmp_path: Any) -> None:
    obj = _box()
    cloud = render_cloud(obj, camera_looking_at(SIDE_CAMERA, obj), np.random.default_rng(0))
    path = tmp_path / "cloud.xyz"
    np.savetxt(path, cloud.points)
    s = resolve_in_base(str(path), SIDE_CAMERA)
    direct = ObjectModel.from_sensor(np.loadtxt(path), SIDE_CAMERA)
    assert np.array_equal(s.points, direct.points) and s.is_sensor
    with pytest.raises(InputError, match="viewpoint"):
        resolve_in_base(str(path), (0.6, 0.0, 0.05))  # inside the cloud's box
    with pytest.raises(InputError, match="camera target"):
        DepthCamera((1.0, 0.0, 0.5), (1.0, 0.0, 0.5))


# --------------------------------------------------------------------------- convex parts
@settings(max_examples=25, deadline=None)
@given(st.floats(0.45, 0.7), st.floats(-0.3, 0.3), st.floats(0, 2 * np.pi), st.integers(0, 99))
def test_parts_cover_the_surface_inside_the_hull(x: float, y: float, yaw: float, s: int) -> None:
    """Every surface point lies in the union of the parts (depth >= 0 up to rounding) and no
    deeper in it than in the hull (the parts lie inside the hull), wherever the L is placed."""
    obj = _l_prism().placed(x, y, yaw)
    P, _ = obj.sample(300, np.random.default_rng(s))
    d = obj.model_depths(P)
    assert (d >= -1e-9).all()
    assert (d <= obj.hull_depths(P) + 1e-9).all()


def test_parts_open_the_notch_the_hull_bridges() -> None:
    """In the L's notch (the faces x = 0.02 and y = 0.02 beyond the corner) the hull lies up to
    42 mm off the surface (its facet x + y = 0.10); the parts lie on it (within their 2 mm
    thickness)."""
    obj = _l_prism()
    notch = np.array([[0.02, 0.06, 0.025], [0.05, 0.02, 0.025], [0.02, 0.04, 0.025]])
    hull = obj.hull_depths(notch)
    assert (hull > 0.01).all()
    assert (obj.model_depths(notch) <= 0.002 + 1e-9).all()
