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
    code, _, err = run(capsys, "view", "--object", str(tmp_path / "missing.ply"), "--html",
                       str(out_html))  # fmt: skip
    assert code == 2 and "object: " in err and "does not exist" in err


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


def test_every_subcommand_has_help():
    cmds = _subcommands()
    assert {"robots", "fk", "urdf", "view", "bench"} <= {c[0] for c in cmds}
    for cmd in cmds:
        r = subprocess.run([sys.executable, "-m", "armhand", *cmd, "--help"], capture_output=True,
                           text=True, timeout=60)  # fmt: skip
        assert r.returncode == 0 and "usage:" in r.stdout, (cmd, r.stderr)
