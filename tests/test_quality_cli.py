import json
from pathlib import Path

import pytest

from armhand.cli import main
from quality.cli import EXAMPLES_DIR


def _run(capsys, *argv: str) -> tuple[int, str, str]:  # type: ignore[no-untyped-def]
    rc = main(["quality", *argv])
    out, err = capsys.readouterr()
    return rc, out, err


def test_example_file_exact_json(capsys) -> None:  # type: ignore[no-untyped-def]
    rc, out, err = _run(capsys, "--grasp", str(EXAMPLES_DIR / "box_grasp.json"), "--json")
    assert rc == 0 and err == ""
    res = json.loads(out)["results"]
    assert len(res) == 3
    for r in res:
        assert set(r) == {"q", "lower", "upper", "force_closure", "time_s"}
        assert r["lower"] <= r["q"] <= r["upper"]
    assert res[0]["force_closure"] and res[1]["force_closure"]
    assert res[2] == {**res[2], "q": 0.0, "force_closure": False}


def test_packaged_name_methods_and_metric_override(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    single = {
        "mu": 0.5,
        "contact": "soft",
        "points": [[0.05, 0, 0], [-0.05, 0.01, 0], [-0.05, -0.01, 0.02]],
        "normals": [[-1, 0, 0], [1, 0, 0], [1, 0, 0]],
    }
    f = tmp_path / "one.json"
    f.write_text(json.dumps(single))
    rc, out, _ = _run(capsys, "--grasp", str(f), "--metric", "l1", "--json")
    ex = json.loads(out)["results"]
    rc2, out2, _ = _run(
        capsys, "--grasp", str(f), "--method", "qhull", "--edges", "12", "--metric", "l1", "--json"
    )
    qh = json.loads(out2)["results"][0]
    assert rc == rc2 == 0 and len(ex) == 1
    assert qh["lower"] <= ex[0]["upper"] * (1 + 1e-9)
    assert ex[0]["lower"] <= qh["upper"] * (1 + 1e-9)
    rc3, out3, _ = _run(capsys, "--grasp", str(f), "--method", "cbf", "--json")
    rc4, out4, _ = _run(capsys, "--grasp", str(f), "--json")
    assert json.loads(out3)["results"][0]["q"] >= json.loads(out4)["results"][0]["lower"]
    rc5, out5, _ = _run(capsys, "--grasp", "box_grasp")
    assert rc5 == 0 and "N per unit normal force" in out5 and "grasp 2: Q = 0" in out5


@pytest.mark.parametrize(
    ("content", "extra", "field"),
    [
        ("{not json", [], "--grasp"),
        ("[1, 2]", [], "--grasp"),
        ('{"grasps": []}', [], "grasps"),
        ('{"points": [[0,0,0],[1,0,0]], "normals": [[0,0,1],[0,0,"x"]]}', [], "grasp.normals"),
        ('{"points": [[0,0,0],[1,0,0]], "normals": [[0,0,1],[0,0,NaN]]}', [], "grasp.normals"),
        ('{"points": [[0,0,0],[1,0,0]], "normals": [[0,0,1],[0,0,0]]}', [], "grasp.normals[1]"),
        ('{"points": [[0,0,0],[1,0,0]], "normals": [[0,0,1]]}', [], "grasp.normals"),
        ('{"points": [[0,0,0]], "normals": [[0,0,1]]}', [], "grasp.points"),
        (
            '{"mu": 0, "grasps": [{"points": [[0,0,0],[1,0,0]], "normals": [[0,0,1],[0,0,1]]}]}',
            [],
            "grasps[0].mu",
        ),
        (
            '{"mu": -1, "grasps": [{"points": [[0,0,0],[1,0,0]], "normals": [[0,0,1],[0,0,1]]}]}',
            [],
            "grasps[0].mu",
        ),
        (
            '{"points": [[0,0,0],[1,0,0]], "normals": [[0,0,1],[0,0,1]]}',
            ["--metric", "l2"],
            "--metric",
        ),
        (
            '{"points": [[0,0,0],[1,0,0]], "normals": [[0,0,1],[0,0,1]]}',
            ["--method", "fast"],
            "--method",
        ),
        (
            '{"points": [[0,0,0],[1,0,0]], "normals": [[0,0,1],[0,0,1]]}',
            ["--edges", "two"],
            "--edges",
        ),
        (
            '{"points": [[0,0,0],[1,0,0]], "normals": [[0,0,1],[0,0,1]]}',
            ["--edges", "2"],
            "--edges",
        ),
    ],
)
def test_bad_input_one_line_naming_the_field(
    capsys,
    tmp_path: Path,
    content: str,  # type: ignore[no-untyped-def]
    extra: list[str],
    field: str,
) -> None:
    f = tmp_path / "bad.json"
    f.write_text(content)
    rc, out, err = _run(capsys, "--grasp", str(f), "--json", *extra)
    assert rc == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"armhand: error: {field}:"), err


def test_missing_file(capsys) -> None:  # type: ignore[no-untyped-def]
    rc, out, err = _run(capsys, "--grasp", "/nonexistent/g.json")
    assert rc == 2 and err.startswith("armhand: error: --grasp:") and len(err.splitlines()) == 1


def test_unknown_example_name_lists_the_examples_and_suggests_one() -> None:
    # Issue 10 item 9: "--grasp box" said only "file not found"
    from armhand.errors import InputError
    from quality.cli import load_grasp_file

    with pytest.raises(InputError, match="did you mean 'box_grasp'"):
        load_grasp_file("box")


def test_unknown_keys_in_a_grasp_file_are_named(tmp_path: Path) -> None:
    # Issue 10 item 9: a misspelt key ("normal", "friction") was silently ignored
    from armhand.errors import InputError
    from quality.cli import load_grasp_file

    f = tmp_path / "g.json"
    g = {"points": [[0.05, 0, 0], [-0.05, 0, 0]], "normals": [[-1, 0, 0], [1, 0, 0]]}
    f.write_text(json.dumps({"friction": 0.3, "grasps": [g]}))
    with pytest.raises(InputError, match="friction"):
        load_grasp_file(str(f))
    f.write_text(json.dumps({"grasps": [{**g, "centre": [0, 0, 0]}]}))
    with pytest.raises(InputError, match=r"grasps\[0\].*centre"):
        load_grasp_file(str(f))
