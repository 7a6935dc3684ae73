"""``armhand robots | fk | urdf | view`` as a user runs them."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from armhand.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_robots_lists_both(capsys):
    code, out, _ = run(capsys, "robots")
    assert code == 0 and "kuka_barrett" in out and "panda_allegro" in out
    code, out, _ = run(capsys, "robots", "--json")
    data = json.loads(out)
    kb = next(r for r in data["robots"] if r["name"] == "kuka_barrett")
    assert kb["nq"] == 14 and kb["thumb"] == "thumb" and len(kb["joint_names"]) == 14
    from armhand.ik.contact import PAD_CONE
    from robots.panda_allegro import PAD_CONE as ALLEGRO_CONE

    pa = next(r for r in data["robots"] if r["name"] == "panda_allegro")
    assert kb["pad_cone_rad"] == PAD_CONE and pa["pad_cone_rad"] == ALLEGRO_CONE < PAD_CONE


def test_fk_json_schema_and_values(capsys):
    q = np.zeros(14)
    code, out, err = run(capsys, "fk", "--robot", "kuka_barrett", "--q", ",".join(map(str, q)),
                         "--json")  # fmt: skip
    assert code == 0, err
    data = json.loads(out)
    assert data["robot"] == "kuka_barrett"
    assert data["joint_names"][:3] == ["a1", "a2", "a3"] and len(data["joint_names"]) == 14
    assert np.allclose(data["palm"]["position"], [0, 0, 1.2575])
    assert np.array(data["palm"]["rotation"]).shape == (3, 3)
    assert [f["finger"] for f in data["fingertips"]] == ["thumb", "finger2", "finger3"]
    assert np.allclose(data["fingertips"][0]["position"], [0, 0.178, 1.2575])
    assert np.allclose(data["fingertips"][0]["normal"], [0, 0, 1])


@pytest.mark.parametrize("form", ["space", "equals"])
def test_fk_accepts_a_negative_first_value(capsys, form):
    q = "-0.5," + ",".join(["0.1"] * 13)
    argv = ["fk", "--q", q] if form == "space" else ["fk", f"--q={q}"]
    code, out, err = run(capsys, *argv, "--json")
    assert code == 0, err
    assert json.loads(out)["q"][0] == -0.5


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["fk", "--q", "0,0,0"], "--q: expected shape (14,), the 14 joint values"),
        (["fk", "--q", ",".join(["0"] * 13 + ["nan"])], "--q[13]: 'nan' is not a finite number"),
        (["fk", "--q", ",".join(["0"] * 13 + ["abc"])], "--q[13]: 'abc' is not a number"),
        (["fk", "--robot", "ur99"], "unknown robot 'ur99'"),
    ],
)
def test_fk_bad_input_is_one_line_error(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("armhand: error: ") and needle in lines[0]


def test_urdf_prints_the_generated_file(capsys):
    from robots.kuka_barrett import kuka_barrett_urdf

    code, out, _ = run(capsys, "urdf", "--robot", "kuka_barrett")
    assert code == 0 and out == kuka_barrett_urdf()
    code, out, _ = run(capsys, "urdf", "--robot", "panda_allegro")
    assert code == 0 and "thumb_virtual" in out and "panda_link8_to_palm_link" in out


def test_view_writes_html(capsys, tmp_path):
    out_html = tmp_path / "scene.html"
    code, out, err = run(capsys, "view", "--robot", "kuka_barrett", "--html", str(out_html))
    assert code == 0, err
    assert out_html.stat().st_size > 100_000 and "MeshCat.Viewer" in out_html.read_text()
    assert out == "" and err.strip() == f"armhand: wrote {out_html}"  # messages on stderr
    code, _, err = run(capsys, "view", "--object", str(tmp_path / "missing.ply"), "--html",
                       str(out_html))  # fmt: skip
    assert code == 2 and "object: " in err and "does not exist" in err


def test_view_takes_a_built_in_object(capsys, tmp_path, monkeypatch):
    """``--object cup`` names the built-in (no file needed): the page is written from an empty
    folder and the scene holds the object's mesh, the built-in's own triangles."""
    from armhand.core.objects import builtin_object
    from armhand.viewer import build_scene

    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, "view", "--object", "cup", "--html", "scene.html")
    assert code == 0, err
    assert (tmp_path / "scene.html").stat().st_size > 100_000
    kb = __import__("robots").load("kuka_barrett")
    scene = build_scene(kb, kb.q_home, "cup")
    assert ("set_object", "/meshcat/object") in scene._window.entries
    assert builtin_object("cup").faces is not None


def _subcommands():
    import argparse

    from armhand.cli import build_parser

    def walk(parser, prefix):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    yield [*prefix, name]
                    yield from walk(sub, [*prefix, name])

    return list(walk(build_parser(), []))


@pytest.mark.slow
def test_every_subcommand_has_help():
    cmds = _subcommands()
    assert {"robots", "fk", "urdf", "view", "bench"} <= {c[0] for c in cmds}
    for cmd in cmds:
        r = subprocess.run([sys.executable, "-m", "armhand", *cmd, "--help"], capture_output=True,
                           text=True, timeout=60)  # fmt: skip
        assert r.returncode == 0 and "usage:" in r.stdout, (cmd, r.stderr)


def test_view_to_a_missing_folder_says_the_folder_is_missing(capsys, tmp_path):
    """Issue 10 item 9: it said "file not found"; the folder is what is missing."""
    missing = tmp_path / "nonexistent" / "dir"
    code, out, err = run(capsys, "view", "--html", str(missing / "x.html"))
    assert code == 2 and out == ""
    assert (
        f"--html: cannot write '{missing / 'x.html'}': the folder '{missing}' does not exist" in err
    )
    code, _, err = run(capsys, "view", "--html", str(tmp_path))
    assert code == 2 and "--html: " in err and "is a folder" in err


@pytest.mark.parametrize("cmd", ["fk", "view"])
def test_out_of_range_q_warns_naming_joint_value_and_limits(capsys, tmp_path, cmd):
    """Issue 10 item 9: the warning named no joint (view gave none at all)."""
    from robots.kuka_barrett import LOWER_LIMITS, UPPER_LIMITS

    q = np.zeros(14)
    q[0], q[13] = 5.0, -1.0
    extra = ["--html", str(tmp_path / "s.html")] if cmd == "view" else []
    code, _, err = run(capsys, cmd, "--q=" + ",".join(map(str, q)), *extra)
    assert code == 0
    lines = [ln for ln in err.splitlines() if "warning" in ln]
    assert len(lines) == 2
    assert f"a1 = 5 is outside [{LOWER_LIMITS[0]:.4g}, {UPPER_LIMITS[0]:.4g}]" in lines[0]
    assert f"f33 = -1 is outside [{LOWER_LIMITS[13]:.4g}, {UPPER_LIMITS[13]:.4g}]" in lines[1]


def test_fk_text_has_no_rounding_noise(capsys):
    """Issue 10 item 11: the text showed -6.2986e-17 (and 4.9e-32) for zeros; it now prints the
    JSON's values rounded to 4 decimals, fixed point, with no negative zero."""
    q = ",".join(["0"] * 14)
    code, text, _ = run(capsys, "fk", "--q", q)
    code2, js, _ = run(capsys, "fk", "--q", q, "--json")
    assert code == code2 == 0
    assert "e-" not in text and "e+" not in text and "-0.0000" not in text
    data = json.loads(js)
    for f in data["fingertips"]:
        line = next(ln for ln in text.splitlines() if ln.startswith(f["finger"]))
        p, n = (np.array(part.split("]")[0].split(), dtype=float)
                for part in line.split("[")[1:])  # fmt: skip
        np.testing.assert_allclose(p, f["position"], atol=5e-5)
        np.testing.assert_allclose(n, f["normal"], atol=5e-5)


def test_the_demo_page_is_ignored_by_git():
    """``.gitignore`` covers the page ``armhand demo`` writes (read as git does for a file name
    at the root: a pattern without a slash matches the name; CI's copy has no .git to ask)."""
    import fnmatch
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    patterns = [
        line.strip().lstrip("/")
        for line in (root / ".gitignore").read_text(encoding="utf-8").splitlines()
        if line.strip() and not line.startswith("#") and not line.strip().endswith("/")
    ]
    assert any(fnmatch.fnmatch("armhand_demo.html", p) for p in patterns)
    assert not any(fnmatch.fnmatch("README.md", p) for p in patterns)


def _children(pid):
    """Live descendants of ``pid`` (psutil if installed, else /proc)."""
    try:
        import psutil
    except ImportError:  # pragma: no cover - psutil is a test dependency here
        psutil = None
    if psutil is not None:
        try:
            kids = psutil.Process(pid).children(recursive=True)
        except psutil.NoSuchProcess:
            return []
        return [k.pid for k in kids if k.status() != psutil.STATUS_ZOMBIE]
    from pathlib import Path

    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(stat.parent.name))
    return out


def _alive(pid):
    from pathlib import Path

    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(sys.platform != "linux", reason="reads /proc")
def test_sigterm_stops_the_live_meshcat_server(tmp_path):
    """Issue 10 item 10: ``view --live`` killed by SIGTERM left its meshcat server running."""
    import os
    import selectors
    import signal
    import time

    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "armhand", "view", "--live"], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)  # fmt: skip
    servers = []
    try:
        sel = selectors.DefaultSelector()
        sel.register(proc.stdout, selectors.EVENT_READ)
        deadline, seen = time.monotonic() + 90, b""
        while b"meshcat scene at" not in seen and time.monotonic() < deadline:
            if sel.select(timeout=1.0):
                chunk = os.read(proc.stdout.fileno(), 4096)
                if not chunk:
                    break
                seen += chunk
        assert b"meshcat scene at" in seen, (seen, proc.poll())
        servers = _children(proc.pid)
        assert servers, "the live view started no server process"
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
        deadline = time.monotonic() + 10
        while any(_alive(s) for s in servers) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not [s for s in servers if _alive(s)], "meshcat server survived SIGTERM"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
        for s in servers:  # never leave a server behind, even when the test fails
            if _alive(s):
                os.kill(s, signal.SIGKILL)
