"""Tests of armhand/core/objects/completion.py: a single view's hidden back completed by the
half-turn symmetry, checked against the closed-form surfaces of the built-in box and can it was
ray-cast from (their exact distance functions), and refused for an object it does not fit.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_core_objects import _l_prism  # the L-shaped prism of the hull-depth tests

from armhand.core.objects import ObjectModel
from armhand.core.objects.catalogue import builtin_object
from armhand.core.objects.completion import (
    LINE_FIT_M,
    NormalLines,
    ViewImage,
    complete_by_symmetry,
    half_turn,
    on_the_body,
)
from armhand.core.objects.sensor import SIDE_CAMERA, TOP_CAMERA, camera_looking_at, render_cloud

CAMERAS = {"side": SIDE_CAMERA, "top": TOP_CAMERA}


def _box_distance(box: Any, p: np.ndarray) -> np.ndarray:
    """Unsigned distance of ``p`` to the surface of the placed box (closed form, box frame)."""
    T = box.object_in_base
    local = np.abs((p - T[:3, 3]) @ T[:3, :3])
    half = np.array([box.a, box.b, box.c])
    out = np.linalg.norm(np.maximum(local - half, 0.0), axis=1)
    inside = np.all(local <= half, axis=1)
    out[inside] = np.min(half - local[inside], axis=1)
    return out


def _can_distance(can: Any, p: np.ndarray) -> np.ndarray:
    """Unsigned distance of ``p`` to the placed can's surface (its 32-gon prism's inscribed
    radius and circumradius bound the mesh; this is the distance to the mean-radius cylinder)."""
    T = can.object_in_base
    local = (p - T[:3, 3]) @ T[:3, :3]
    rho = np.linalg.norm(local[:, :2], axis=1)
    radial, axial = rho - can.r, np.abs(local[:, 2]) - can.h
    outside = np.hypot(np.maximum(radial, 0.0), np.maximum(axial, 0.0))
    inside = np.minimum(-radial, -axial)
    return np.where((radial > 0) | (axial > 0), outside, inside)


def _seen(obj: ObjectModel, camera: str, seed: int = 0) -> Any:
    return render_cloud(obj, camera_looking_at(CAMERAS[camera], obj), np.random.default_rng(seed))


@pytest.mark.parametrize("camera", ["side", "top"])
@pytest.mark.parametrize("name,x,y,yaw", [("box", 0.62, 0.08, 0.7), ("can", 0.55, -0.2, 0.0),
                                          ("box", 0.5, -0.15, 2.1)])  # fmt: skip
def test_the_completed_back_lies_on_the_true_surface(
    camera: str, name: str, x: float, y: float, yaw: float
) -> None:
    truth = builtin_object(name).placed(x, y, yaw)
    distance = _box_distance if name == "box" else _can_distance
    cloud = _seen(truth, camera)
    obj = ObjectModel.from_sensor(cloud.points, cloud.viewpoint)
    assert obj.is_completed and obj.completion_note.startswith("half-turn completion")
    inferred = obj.points[obj.n_seen :]
    assert len(inferred) > 0.3 * obj.n_seen  # the back is new surface, not the seen one again
    d = distance(truth, inferred)
    # the copies carry the seen points' noise (p90 0.9-1.4 mm here) and twice the axis' error
    assert np.percentile(d, 90) < 0.003 and np.median(d) < 0.0025
    # the hidden back was not seen: every inferred point faces away from the camera
    n = obj.outward_normals[obj.n_seen :]
    facing = np.einsum("ij,ij->i", n, cloud.viewpoint - inferred)
    assert np.mean(facing < 0) > 0.8
    # their uncertainty is the source's plus the symmetry's
    assert np.all(obj.normal_uncertainty[obj.n_seen :] > 0)
    # the occupied volume is the completed hull, not the shadow to the table behind it
    behind = truth.centroid + 0.6 * (truth.centroid - cloud.viewpoint) * [1, 1, 0]
    behind[2] = 0.01
    assert obj.hull_depths(behind[None])[0] < 0


@pytest.mark.parametrize("camera", ["side", "top"])
@pytest.mark.parametrize("yaw", [0.0, 1.0, 3.0, 4.0, 5.0])
def test_a_handle_is_not_copied_to_the_far_side(camera: str, yaw: float) -> None:
    """The built-in mug seen from either camera at five yaws: every inferred point lies within
    5 mm of the true mesh (without :func:`on_the_body` the half-turned handle stood 20-25 mm off
    it at yaws 0, 1, 3, 4 and 5)."""
    from planning.true_surface import nearest_surface

    truth = builtin_object("mug").placed(0.55, 0.2, yaw)
    cloud = _seen(truth, camera)
    obj = ObjectModel.from_sensor(cloud.points, cloud.viewpoint)
    assert obj.is_completed
    inferred = obj.points[obj.n_seen :]
    d = np.abs(nearest_surface(truth, inferred).signed_distances)
    assert d.max() < 0.005, d.max()


def test_the_body_of_revolution_leaves_out_what_stands_out_of_its_profile() -> None:
    """A cylinder's points (radius 40 mm) with a handle beside them (radius 50-60 mm): the
    handle is off the body, the cylinder and a smaller inner wall on it; a box's points
    (corners 41 % beyond its faces) outline no body of revolution."""
    rng = np.random.default_rng(0)
    t, z = rng.uniform(0, np.pi, 600), rng.uniform(0, 0.1, 600)
    wall = np.column_stack([0.04 * np.cos(t), 0.04 * np.sin(t), z])
    inner = np.column_stack([0.037 * np.cos(t[:100]), 0.037 * np.sin(t[:100]), z[:100]])
    handle = np.column_stack([rng.uniform(0.05, 0.06, 60), rng.uniform(-0.005, 0.005, 60),
                              rng.uniform(0.02, 0.08, 60)])  # fmt: skip
    body = on_the_body(np.vstack([wall, inner, handle]) + [0.5, 0.1, 0.0], np.array([0.5, 0.1]))
    assert body is not None
    assert body[:700].all() and not body[700:].any()
    u = rng.uniform(-0.05, 0.05, (800, 2))
    side = rng.integers(0, 2, 800).astype(bool)
    u[side, 0] = np.sign(u[side, 0]) * 0.05
    u[~side, 1] = np.sign(u[~side, 1]) * 0.05  # the faces of a 10 cm square
    box = np.column_stack([u, rng.uniform(0, 0.1, 800)])
    assert on_the_body(box, np.zeros(2)) is None


def test_an_object_the_half_turn_does_not_fit_is_refused() -> None:
    truth = _l_prism().placed(0.58, 0.05, 0.4)
    cloud = _seen(truth, "side")
    obj = ObjectModel.from_sensor(cloud.points, cloud.viewpoint)
    assert not obj.is_completed and obj.completion_note.startswith("no completion")
    assert "seen free space" in obj.completion_note
    strict = ObjectModel.from_sensor(cloud.points, cloud.viewpoint, complete=False)
    np.testing.assert_array_equal(obj.points, strict.points)


def test_seen_points_do_not_violate_and_points_in_front_do() -> None:
    truth = builtin_object("box").placed(0.6, 0.0, 0.3)
    cloud = _seen(truth, "side")
    image = ViewImage.of(cloud.points, cloud.viewpoint)
    assert np.all(image.violations(cloud.points) == 0.0)
    toward = cloud.points - 0.01 * (cloud.points - cloud.viewpoint) / np.linalg.norm(
        cloud.points - cloud.viewpoint, axis=1, keepdims=True
    )
    v = image.violations(toward)
    assert np.median(v) == pytest.approx(0.01 * np.median(
        (cloud.points - cloud.viewpoint) @ image.axes[0]
        / np.linalg.norm(cloud.points - cloud.viewpoint, axis=1)), rel=0.05)  # fmt: skip
    beside = cloud.points + [0.0, 0.0, 0.3]  # far above the object: in the seen free space
    assert np.all(image.violations(beside) > 0.05)
    # a point hidden behind the seen surface is consistent
    behind = cloud.points + 0.01 * (cloud.points - cloud.viewpoint) / np.linalg.norm(
        cloud.points - cloud.viewpoint, axis=1, keepdims=True
    )
    assert np.mean(image.violations(behind) == 0.0) > 0.99


@settings(max_examples=30, deadline=None)
@given(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1))
def test_the_half_turn_is_an_involution_fixing_its_axis(
    cx: float, cy: float, px: float, py: float, pz: float
) -> None:
    c = np.array([cx, cy])
    p = np.array([[px, py, pz], [cx, cy, pz]])
    np.testing.assert_allclose(half_turn(half_turn(p, c), c), p, atol=1e-12)
    np.testing.assert_allclose(half_turn(p, c)[1], p[1], atol=1e-12)
    q = half_turn(p, c)
    assert q[0, 2] == p[0, 2]
    assert np.linalg.norm(q[0, :2] - c) == pytest.approx(np.linalg.norm(p[0, :2] - c), abs=1e-12)


@pytest.mark.parametrize("camera", ["side", "top"])
def test_the_normal_lines_of_a_seen_can_meet_on_its_axis(camera: str) -> None:
    truth = builtin_object("can").placed(0.57, -0.12, 0.4)
    cloud = _seen(truth, camera)
    obj = ObjectModel.from_sensor(cloud.points, cloud.viewpoint, complete=False)
    lines = NormalLines.of(obj.points, obj.outward_normals)
    c = lines.meeting_point()
    assert c is not None and lines.meet()
    # the can's axis is its placement (the closed form): the plain least-squares point, its
    # tilted rim normals included, within 3 mm (1.6 mm seen from the side)
    assert np.linalg.norm(c - [0.57, -0.12]) < 0.003


@pytest.mark.slow
@pytest.mark.parametrize("camera", ["side", "top"])
def test_the_completed_back_of_a_scanned_can_lies_on_its_mesh(
    shared_data: Any, camera: str
) -> None:
    from armhand.core.objects.catalogue import resolve_object
    from planning.true_surface import nearest_surface

    truth = resolve_object("ycb:master_chef_can", str(shared_data.parent)).placed(0.6, 0.2, 1.0)
    cloud = _seen(truth, camera, seed=3)
    obj = ObjectModel.from_sensor(cloud.points, cloud.viewpoint)
    assert obj.is_completed
    # measured against the true mesh: 0.7-1.3 mm median on the benchmark's placements with the
    # normal lines, 1.6-4.7 mm by the visibility term alone
    d = np.abs(nearest_surface(truth, obj.points[obj.n_seen :]).signed_distances)
    assert np.median(d) < 0.0015


def test_the_normal_lines_of_a_box_do_not_meet() -> None:
    truth = builtin_object("box").placed(0.6, 0.05, 0.6)
    cloud = _seen(truth, "side")
    obj = ObjectModel.from_sensor(cloud.points, cloud.viewpoint, complete=False)
    assert not NormalLines.of(obj.points, obj.outward_normals).meet()
    assert not NormalLines(np.zeros((0, 2)), np.zeros((0, 2))).meet()  # no lines at all


@settings(max_examples=30, deadline=None)
@given(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(0.01, 0.2), st.floats(0, 6.2))
def test_exact_normal_lines_meet_at_their_centre(
    cx: float, cy: float, r: float, start: float
) -> None:
    # normals of a circle's arc (any arc of 60 deg or more) all pass through its centre
    phi = start + np.linspace(0.0, np.pi / 3, 40)
    n = np.column_stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)])
    p = np.column_stack([cx + r * n[:, 0], cy + r * n[:, 1], np.full_like(phi, 0.05)])
    lines = NormalLines.of(p, n)
    c = lines.meeting_point()
    assert c is not None
    np.testing.assert_allclose(c, [cx, cy], atol=1e-9)
    assert lines.costs(c[None])[0] < 1e-18 and LINE_FIT_M > 0


def test_completion_is_deterministic() -> None:
    truth = builtin_object("can").placed(0.6, 0.1, 0.0)
    cloud = _seen(truth, "top")
    a = ObjectModel.from_sensor(cloud.points, cloud.viewpoint)
    b = ObjectModel.from_sensor(cloud.points, cloud.viewpoint)
    np.testing.assert_array_equal(a.points, b.points)
    c = complete_by_symmetry(a.points[: a.n_seen], a.outward_normals[: a.n_seen],
                             a.normal_uncertainty[: a.n_seen], cloud.viewpoint)  # fmt: skip
    np.testing.assert_array_equal(c.points, a.points[a.n_seen :])


def test_plan_cli_reports_the_completion(tmp_path: Any, capsys: Any) -> None:
    """``armhand plan --viewpoint``: the JSON's ``sensor`` part counts the seen and inferred
    points as the Python API does; ``--no-complete`` plans on the seen points alone and is
    refused without a viewpoint."""
    import json

    from armhand.cli import main

    truth = builtin_object("can").placed(0.6, 0.1, 0.0)
    cloud = _seen(truth, "side")
    path = tmp_path / "can.xyz"
    np.savetxt(path, cloud.points)
    view = ",".join(str(v) for v in SIDE_CAMERA)
    base = ["plan", "--object", str(path), "--viewpoint", view, "--no-approach",
            "--time-budget", "0.5", "--json"]  # fmt: skip
    main(base)
    out = json.loads(capsys.readouterr().out)
    api = ObjectModel.from_sensor(np.loadtxt(path), SIDE_CAMERA)
    assert out["sensor"]["points_seen"] == api.n_seen
    assert out["sensor"]["points_inferred"] == len(api.points) - api.n_seen > 0
    assert out["sensor"]["completion"] == api.completion_note
    main(base + ["--no-complete"])
    out = json.loads(capsys.readouterr().out)
    assert out["sensor"]["points_inferred"] == 0 and out["sensor"]["completion"] == ""
    rc = main(["plan", "--object", "can", "--position", "0.6,0", "--no-complete"])
    assert rc == 2 and "--no-complete" in capsys.readouterr().err
