"""The meshcat scene: recorded commands, static HTML, and a real headless-browser render."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import robots
from armhand.viewer import Scene, color_hex

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(html: Path, png: Path) -> None:
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu",
             "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
             "--disable-background-networking", "--disable-component-update", "--no-first-run",
             f"--user-data-dir={profile}", "--window-size=800,600",
             "--virtual-time-budget=8000", f"--screenshot={png}", html.as_uri()],
            check=True, capture_output=True, timeout=120,
        )  # fmt: skip


def orange_pixels(png: Path) -> int:
    from PIL import Image

    img = np.asarray(Image.open(png).convert("RGB")).astype(int)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return int(np.sum((r > 170) & (g > 50) & (g < 170) & (b < 90)))


def test_color_hex():
    assert color_hex(0x123456) == 0x123456
    assert color_hex("#ff8000") == 0xFF8000
    assert color_hex((1.0, 0.5, 0.0)) == 0xFF8000


def test_scene_records_latest_state_and_exports_html(tmp_path):
    s = Scene()
    s.add_points("cloud", np.random.default_rng(0).normal(size=(50, 3)))
    s.add_contacts("c", [[0.05, 0, 0], [-0.05, 0, 0]], [[-1, 0, 0], [1, 0, 0]], mu=0.5)
    n_before = len(s._window.commands())
    s.add_frame("f", np.eye(4))
    s.add_frame("f", np.eye(4))  # re-setting a path replaces, does not duplicate
    assert len(s._window.commands()) == n_before + 2
    s.delete("c")
    assert all(b"/meshcat/c/" not in c for c in s._window.commands())
    page = s.to_html(tmp_path / "s.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and "handle_command_bytearray" in page
    assert "http://" not in page.split("<script>")[0]  # self-contained head


def test_scene_rejects_bad_input():
    s = Scene()
    with pytest.raises(ValueError, match="normals: expected 2 normals"):
        s.add_contacts("c", [[0, 0, 0], [1, 0, 0]], [[0, 0, 1]])
    with pytest.raises(ValueError, match="points: contains NaN"):
        s.add_points("p", [[0, 0, np.nan]])


def test_robot_animation_is_recorded():
    kb = robots.load("kuka_barrett")
    s = Scene()
    s.add_robot("kb", kb.model, kb.visual_model, kb.q_home)
    s.animate_robot("kb", [kb.q_home, np.zeros(14)], fps=5)
    kinds = {k[0] for k in s._window.entries}
    assert "set_animation" in kinds


@pytest.mark.browser
def test_kuka_barrett_scene_renders_in_headless_chromium(tmp_path):
    from armhand.viewer import build_scene

    if CHROMIUM is None:
        if os.environ.get("ARMHAND_REQUIRE_BROWSER"):
            pytest.fail("ARMHAND_REQUIRE_BROWSER is set but no chromium is installed")
        pytest.skip("headless Chromium is not installed (Debian package `chromium`)")

    kb = robots.load("kuka_barrett")
    scene = build_scene(kb, kb.q_home)
    html = scene.to_html(tmp_path / "kb.html")
    empty = Scene().to_html(tmp_path / "empty.html")
    screenshot(html, tmp_path / "kb.png")
    screenshot(empty, tmp_path / "empty.png")
    assert orange_pixels(tmp_path / "empty.png") == 0
    assert orange_pixels(tmp_path / "kb.png") > 2000  # the KUKA's orange links are on screen


def test_live_scene_starts_a_server_and_streams(capsys):
    s = Scene(live=True)
    try:
        assert s.url is not None and s.url.startswith("http://127.0.0.1:")
        s.add_points("p", np.zeros((3, 3)))  # goes through the zmq server without blocking
        assert s._window.commands()
    finally:
        s.close()


def _collision_points(robot, q):
    """World bounding-box corners of every collision object (Pinocchio placements, coal AABBs):
    an outline of the robot independent of the visual model the scene draws."""
    out = []
    for obj, M in zip(robot.collision_model.geometryObjects, robot.geometry_placements(q)):
        obj.geometry.computeLocalAABB()
        lo, hi = np.asarray(obj.geometry.aabb_local.min_), np.asarray(obj.geometry.aabb_local.max_)
        box = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])  # fmt: skip
        out.append(box @ M[:3, :3].T + M[:3, 3])
    return np.vstack(out)


@pytest.mark.parametrize("name", ["kuka_barrett", "panda_allegro"])
def test_the_camera_frames_robot_and_object(name, tmp_path):
    """Issue 10 item 11: the robot and the object fill the middle of the view (they covered the
    upper half before): projected with the camera the page starts from, the robot's collision
    geometry and the object are all in view, centred, and span most of one axis."""
    import trimesh

    from armhand.viewer import build_scene

    robot = robots.load(name)
    trimesh.creation.box(extents=[0.08, 0.08, 0.12]).export(tmp_path / "box.stl")
    scene = build_scene(robot, robot.q_home, str(tmp_path / "box.stl"))
    cam = scene.camera
    home_palm = robot.palm_pose(robot.q_home)[:3, 3]
    box = np.array([[x, y, z] for x in (-0.04, 0.04) for y in (-0.04, 0.04) for z in (0, 0.12)])
    pts = np.vstack([_collision_points(robot, robot.q_home), box + [*home_palm[:2], 0.0]])
    assert np.all(cam.depths(pts) > 0)
    ndc = cam.project(pts)
    lo, hi = ndc.min(axis=0), ndc.max(axis=0)
    assert np.all(lo >= -1) and np.all(hi <= 1), (lo, hi)  # everything in view
    assert np.all(np.abs((lo + hi) / 2) < 0.15), (lo, hi)  # centred
    assert np.max(hi - lo) > 1.2 and np.min(hi - lo) > 0.5, (lo, hi)  # 60 % / 25 % of the axes


def test_camera_view_projection_is_a_pinhole():
    """Points on the view axis project to the centre; a point at the edge of the vertical field
    of view projects to y = 1; x scales with 1/aspect."""
    from armhand.viewer import CameraView

    cam = CameraView(np.zeros(3), np.array([2.0, 0, 0]), fov_deg=90.0, aspect=2.0)
    np.testing.assert_allclose(cam.project([[0, 0, 0], [-3, 0, 0]]), 0, atol=1e-12)
    np.testing.assert_allclose(cam.project([[0, 0, 2.0]]), [[0, 1]], atol=1e-12)  # tan 45 = 1
    np.testing.assert_allclose(cam.project([[0, 2.0, 0]]), [[0.5, 0]], atol=1e-12)  # +y: right
    np.testing.assert_allclose(cam.pixels([[0, 0, 2.0]], 800, 600), [[400, 0]], atol=1e-9)


def test_ground_grid_lies_at_the_base_under_the_robot():
    import umsgpack

    from armhand.viewer import build_scene

    kb = robots.load("kuka_barrett")
    scene = build_scene(kb, kb.q_home)
    grid = umsgpack.unpackb(scene._window.entries[("set_object", "/meshcat/ground/grid")])
    packed = grid["object"]["geometries"][0]["data"]["attributes"]["position"]["array"]
    pts = np.frombuffer(packed.data, dtype=np.float32).reshape(-1, 3)  # a msgpack typed array
    np.testing.assert_allclose(pts[:, 2], 0.0)
    lo, hi = scene.bounds()
    assert np.all(pts[:, :2].min(axis=0) <= lo[:2]) and np.all(pts[:, :2].max(axis=0) >= hi[:2])


def test_friction_cones_have_half_angle_atan_mu():
    import umsgpack

    from armhand.viewer import build_scene

    kb = robots.load("kuka_barrett")
    scene = build_scene(kb, kb.q_home, mu=0.5)
    for i in range(len(kb.fingers)):
        key = ("set_object", f"/meshcat/fingertips/cone_{i}")
        cmd = umsgpack.unpackb(scene._window.entries[key])
        g = cmd["object"]["geometries"][0]
        assert g["radiusTop"] == 0 and g["radiusBottom"] / g["height"] == pytest.approx(0.5)
    assert not any("cone" in k[1] for k in build_scene(kb, kb.q_home)._window.entries)


def test_html_to_a_missing_folder_names_the_folder(tmp_path):
    from armhand.core.errors import InputError

    with pytest.raises(InputError, match=r"path: cannot write .* the folder '.*nope' does not"):
        Scene().to_html(tmp_path / "nope" / "x.html")
    with pytest.raises(InputError, match="is a folder; expected a file name"):
        Scene().to_html(tmp_path)


def _render_page(scene: Scene, tmp_path: Path, stem: str) -> np.ndarray:
    from PIL import Image

    html = scene.to_html(tmp_path / f"{stem}.html")
    screenshot(html, tmp_path / f"{stem}.png")
    return np.asarray(Image.open(tmp_path / f"{stem}.png").convert("RGB")).astype(int)


def _require_browser():
    if CHROMIUM is None:
        if os.environ.get("ARMHAND_REQUIRE_BROWSER"):
            pytest.fail("ARMHAND_REQUIRE_BROWSER is set but no chromium is installed")
        pytest.skip("headless Chromium is not installed (Debian package `chromium`)")


@pytest.mark.browser
def test_the_browser_draws_points_where_the_camera_view_projects_them(tmp_path):
    """Chromium's render is the reference for :class:`CameraView`: coloured balls land within a
    few pixels of their projected positions (800 x 600 page)."""
    _require_browser()
    pts = np.array([[0.3, -0.2, 0.1], [0.5, 0.4, 0.9], [0.2, 0.3, 0.0]])
    colors = [(255, 0, 0), (0, 255, 0), (255, 0, 255)]
    s = Scene()
    for i, (p, c) in enumerate(zip(pts, colors)):
        s.add_sphere(f"s{i}", p, 0.02, color=tuple(v / 255 for v in c))
    cam = s.set_camera(azimuth_deg=150.0, elevation_deg=40.0)
    img = _render_page(s, tmp_path, "balls")
    expected = cam.pixels(pts, img.shape[1], img.shape[0])
    chroma = img - img.mean(axis=2, keepdims=True)
    for c, (ex, ey) in zip(colors, expected):
        ref = np.array(c) - np.mean(c)
        cos = (chroma @ ref) / (np.linalg.norm(ref) * np.maximum(np.linalg.norm(chroma, axis=2), 1))
        ys, xs = np.nonzero((cos > 0.9) & (np.linalg.norm(chroma, axis=2) > 60))
        assert len(xs) > 20
        assert abs(xs.mean() - ex) < 4 and abs(ys.mean() - ey) < 4, (xs.mean(), ys.mean(), ex, ey)


@pytest.mark.browser
@pytest.mark.parametrize("name", ["kuka_barrett", "panda_allegro"])
def test_the_rendered_robot_fills_the_middle_of_the_page(name, tmp_path):
    """Issue 10 item 11 in the browser: the pixels that differ from the empty page's background
    (ground hidden) span more than half the height and are centred (the KUKA spanned rows
    125-340 of 600 before: the lower 45 % was empty)."""
    from armhand.viewer import build_scene

    _require_browser()
    robot = robots.load(name)
    scene = build_scene(robot, robot.q_home)
    scene.delete("ground")
    img = _render_page(scene, tmp_path, name)
    empty = _render_page(Scene(), tmp_path, "empty")
    ys, xs = np.nonzero(np.abs(img - empty).sum(axis=2) > 60)
    ys = ys[ys > 30]  # below meshcat's "Open Controls" bar
    h, w = img.shape[:2]
    assert (ys.max() - ys.min()) > 0.5 * h, (ys.min(), ys.max())
    assert abs((ys.max() + ys.min()) / 2 - h / 2) < 0.15 * h
    assert abs((xs.max() + xs.min()) / 2 - w / 2) < 0.15 * w


@pytest.mark.browser
def test_a_plan_page_shows_the_grasp_at_a_glance(tmp_path):
    """Issue 21 item 2 in the browser: the page of a plan of the built-in can opens on the
    grasp. The object's pixels (those that change when it is removed from the page) take at
    least 4 % of the 800 x 600 screenshot and the contacts' marks (those that change when the
    grasp is removed) at least 1000 pixels, near where the camera projects each contact
    (measured at this commit: 6.6 % and 5160; framing the whole robot instead, 0.26 % and 191)."""
    from armhand.core.objects import builtin_object
    from armhand.plan_scene import plan_scene
    from planning.planner import plan_ours

    _require_browser()
    kb = robots.load("kuka_barrett")
    obj = builtin_object("can").placed(0.6, 0.0)
    res = plan_ours(kb, obj, time_budget_s=30.0, approach=False)
    assert res.success, res.reason
    imgs = {}
    for dropped in (None, "object", "grasp"):
        scene = plan_scene(kb, res, obj)
        if dropped is not None:
            scene.delete(dropped)
        imgs[dropped] = _render_page(scene, tmp_path, f"plan_{dropped}")
    on_object = np.abs(imgs[None] - imgs["object"]).sum(axis=2) > 40
    on_contacts = np.abs(imgs[None] - imgs["grasp"]).sum(axis=2) > 40
    assert on_object.mean() >= 0.04, on_object.mean()
    assert on_contacts.sum() >= 1000, on_contacts.sum()
    ys, xs = np.nonzero(on_contacts)
    for x, y in scene.camera.pixels(res.grasp.points, 800, 600):
        assert np.min(np.hypot(xs - x, ys - y)) < 30  # a mark within 30 px of each contact


@settings(max_examples=40)
@given(
    pts=arrays(np.float64, st.tuples(st.integers(2, 40), st.just(3)),
               elements=st.floats(-2, 2, allow_nan=False)),
    az=st.floats(-180, 180),
    el=st.floats(-60, 80),
    fill=st.floats(0.3, 1.0),
)  # fmt: skip
@example(pts=np.array([[1.0, 1.0, 1.0]] * 12 + [[1.0, 1.0, 0.0]]), az=0.0, el=76.0, fill=0.5625)
def test_default_camera_fits_everything_drawn_tightly(pts, az, el, fill):
    """For any drawn points and view direction, the default camera puts every point in front
    of it and inside ``fill`` of the view, and one point on that border (the nearest such
    camera), or, where no camera puts one there (points nearly along the line of sight: seen
    from just beside the near one, the far one still projects inside ``fill``; hypothesis found
    12 points at (1, 1, 1) and one at (1, 1, 0) seen from 76 degrees up, whose extent cannot
    exceed 0.32 of the view), the camera at its closest allowed approach, 1 % of the scene's
    size from the nearest point."""
    from hypothesis import assume

    a, e = np.radians(az), np.radians(el)
    view_dir = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    across = (pts - pts.mean(axis=0)) - np.outer((pts - pts.mean(axis=0)) @ view_dir, view_dir)
    assume(np.linalg.norm(across, axis=1).max() > 1e-3)  # not all on one line of sight
    s = Scene()
    s.add_points("p", pts)
    cam = s.set_camera(azimuth_deg=az, elevation_deg=el, fill=fill)
    ndc = cam.project(pts)
    assert np.all(cam.depths(pts) > 0)
    assert np.abs(ndc).max() <= fill + 1e-9
    size = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
    at_closest = cam.depths(pts).min() <= 0.01 * size * (1 + 1e-6)
    assert np.abs(ndc).max() >= fill * (1 - 1e-6) or at_closest
