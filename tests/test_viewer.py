"""The meshcat scene: recorded commands, static HTML, and a real headless-browser render."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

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
    from robots.cli import build_scene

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
