import json
from pathlib import Path

import pytest

from armhand.cli import main
from quality.grasp_file import EXAMPLES_DIR


def _run(capsys, *argv: str) -> tuple[int, str, str]:  # type: ignore[no-untyped-def]
    rc = main(["quality", *argv])
    out, err = capsys.readouterr()
    return rc, out, err


#: The documented --json shape (quality --help): top level, every grasp's core, per method.
TOP = {
    "method", "metric", "contact", "mu", "gamma", "q_units", "load_s", "kernel_compiled",
    "results",
}  # fmt: skip
CORE = {
    "status", "q", "lower", "upper", "force_closure", "time_s", "iterations", "weakest_wrench",
    "contacts", "contact", "mu", "gamma",
}  # fmt: skip
OWN = {"exact": {"engine"}, "cbf": {"d1f", "d1t", "d2f", "d2t"}, "qhull": {"edges", "estimated_s"}}


def test_example_file_exact_json(capsys) -> None:  # type: ignore[no-untyped-def]
    rc, out, err = _run(capsys, "--grasp", str(EXAMPLES_DIR / "box_grasp.json"), "--json")
    assert rc == 0 and "error" not in err
    doc = json.loads(out)
    res = doc["results"]
    assert len(res) == 3
    for r in res:
        assert set(r) == CORE | OWN["exact"]
        assert r["lower"] <= r["q"] <= r["upper"]
    assert res[0]["force_closure"] and res[1]["force_closure"]
    assert res[2] == {**res[2], "q": 0.0, "force_closure": False, "status": "rank_deficient"}
    assert res[2]["engine"] is None and res[0]["engine"] == "epa"  # the rank test decided
    assert (doc["method"], doc["metric"], doc["contact"]) == ("exact", "linf", "hard")
    assert (doc["mu"], doc["gamma"]) == (0.5, 0.2)  # the file's values


@pytest.mark.parametrize("method", ["exact", "cbf", "qhull"])
def test_one_json_shape_per_command(capsys, method: str) -> None:  # type: ignore[no-untyped-def]
    # Issue 10 item 8: no status/method/metric, keys varying with the method
    rc, out, _ = _run(capsys, "--grasp", "box_grasp", "--method", method, "--edges", "4", "--json")
    doc = json.loads(out)
    assert rc == 0 and set(doc) == TOP and doc["method"] == method
    assert [set(r) for r in doc["results"]] == [CORE | OWN[method]] * 3  # the same for each grasp
    assert [r["contacts"] for r in doc["results"]] == [3, 4, 2]
    for r in doc["results"]:
        # q as documented: exact the bracket's midpoint, cbf its upper bound, qhull the inner
        lo, q, up = r["lower"], r["q"], r["upper"]
        expect = {"exact": 0.5 * (lo + up), "cbf": up, "qhull": lo}[method]
        assert q == pytest.approx(expect, rel=1e-12, abs=0.0)
        if method == "cbf":
            assert lo == 0.0 and r["weakest_wrench"] is None
        if method == "qhull":
            assert r["edges"] == 4 and r["estimated_s"] > 0
    if method != "exact":
        assert doc["load_s"] == 0.0 and doc["kernel_compiled"] is False


def test_top_level_values_null_where_the_grasps_differ(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    g = {"points": [[0.05, 0, 0], [-0.05, 0.01, 0], [-0.05, -0.01, 0.02]]}
    g["normals"] = [[-1, 0, 0], [1, 0, 0], [1, 0, 0]]
    f = tmp_path / "two.json"
    f.write_text(json.dumps({"mu": 0.5, "grasps": [g, {**g, "mu": 0.3, "contact": "soft"}]}))
    rc, out, _ = _run(capsys, "--grasp", str(f), "--json")
    doc = json.loads(out)
    assert (doc["mu"], doc["contact"], doc["gamma"]) == (None, None, 0.2)
    assert [(r["mu"], r["contact"]) for r in doc["results"]] == [(0.5, "hard"), (0.3, "soft")]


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
    from armhand.core.errors import InputError
    from quality.grasp_file import load_grasp_file

    with pytest.raises(InputError, match="did you mean 'box_grasp'"):
        load_grasp_file("box")


def test_unknown_keys_in_a_grasp_file_are_named(tmp_path: Path) -> None:
    # Issue 10 item 9: a misspelt key ("normal", "friction") was silently ignored
    from armhand.core.errors import InputError
    from quality.grasp_file import load_grasp_file

    f = tmp_path / "g.json"
    g = {"points": [[0.05, 0, 0], [-0.05, 0, 0]], "normals": [[-1, 0, 0], [1, 0, 0]]}
    f.write_text(json.dumps({"friction": 0.3, "grasps": [g]}))
    with pytest.raises(InputError, match="friction"):
        load_grasp_file(str(f))
    f.write_text(json.dumps({"grasps": [{**g, "centre": [0, 0, 0]}]}))
    with pytest.raises(InputError, match=r"grasps\[0\].*centre"):
        load_grasp_file(str(f))


def test_qhull_over_the_budget_is_refused_naming_the_option(capsys, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    # Issue 10 item 3: box_grasp's 4-contact grasp at m = 8 ran for 22 s without a word
    import quality.qhull

    def never(*a, **k):  # type: ignore[no-untyped-def]
        raise AssertionError("a refused call must not start")

    monkeypatch.setattr(quality.qhull, "qhull_quality", never)
    rc, out, err = _run(
        capsys, "--grasp", "box_grasp", "--method", "qhull", "--time-budget", "1e-9"
    )
    assert rc == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("armhand: error: --time-budget:"), err
    assert "raise --time-budget" in lines[0] and "grasp 1: 4 hard contacts" in lines[0]
    for bad in ("0", "-1", "nan", "soon"):
        rc, out, err = _run(
            capsys, "--grasp", "box_grasp", "--method", "qhull", "--time-budget", bad
        )
        assert rc == 2 and err.startswith("armhand: error: --time-budget:"), err
    # the budget concerns Qhull-m only
    rc, out, err = _run(capsys, "--grasp", "box_grasp", "--time-budget", "1e-9", "--json")
    assert rc == 0 and len(json.loads(out)["results"]) == 3


def test_qhull_budget_sums_the_grasps_estimates(capsys, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    from quality.qhull import qhull_cost_s

    total = sum(qhull_cost_s(n, 4, "hard", "linf", "both") for n in (3, 4, 2))
    args = ("--grasp", "box_grasp", "--method", "qhull", "--edges", "4", "--json")
    rc, out, err = _run(capsys, *args, "--time-budget", f"{0.999 * total!r}")
    assert rc == 2 and "--time-budget" in err
    rc, out, err = _run(capsys, *args, "--time-budget", f"{1.001 * total!r}")
    assert rc == 0
    assert sum(r["estimated_s"] for r in json.loads(out)["results"]) == pytest.approx(total)


def test_long_qhull_call_shows_progress_on_stderr_only(capsys, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    import sys

    import armhand.cli.quality

    monkeypatch.setattr(armhand.cli.quality, "_PROGRESS_MIN_S", 0.0)  # every call counts as long
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    args = ("--grasp", "box_grasp", "--method", "qhull", "--edges", "3", "--json")
    rc, out, err = _run(capsys, *args)
    assert rc == 0 and len(json.loads(out)["results"]) == 3  # stdout: the JSON alone
    assert "Qhull-3, estimated" in err and "%|" in err
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False)  # a pipe or a file: no bar
    rc, out, err = _run(capsys, *args)
    assert rc == 0 and err == ""
