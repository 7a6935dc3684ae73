"""Shared core: input validation, frame maths, CLI argument handling, bench runner (objects:
tests/test_core_objects.py)."""

from __future__ import annotations

import hashlib
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from armhand.cli.parser import join_negative_values
from armhand.core import frames, validation
from armhand.core.errors import InputError
from armhand.core.output import parse_floats

vec3 = st.lists(st.floats(-3, 3), min_size=3, max_size=3).map(np.array)


# ------------------------------------------------------------------------------- validation
def test_as_array_names_field_and_shape():
    with pytest.raises(InputError, match=r"normals: expected shape \(N, 3\), got \(2,\)"):
        validation.as_array("normals", [1, 2], (None, 3))
    with pytest.raises(InputError, match="p: contains NaN"):
        validation.as_points("p", [[0, 0, np.nan]])
    with pytest.raises(InputError, match="p: expected numbers"):
        validation.as_points("p", [["a", "b", "c"]])
    with pytest.raises(InputError, match="p: expected at least 3 points, got 2"):
        validation.as_points("p", np.zeros((2, 3)), min_count=3)


def test_unit_vectors_and_positive():
    with pytest.raises(InputError, match=r"n\[1\]: is a zero vector"):
        validation.as_unit_vectors("n", [[0, 0, 1], [0, 0, 0]])
    with pytest.raises(InputError, match=r"n\[0\]: has norm 2"):
        validation.as_unit_vectors("n", [[0, 0, 2]])
    np.testing.assert_allclose(validation.as_unit_vectors("n", [[0, 0, 2]], normalize=True),
                               [[0, 0, 1]])  # fmt: skip
    with pytest.raises(InputError, match="mu: must be > 0, got 0.0"):
        validation.as_positive("mu", 0)
    with pytest.raises(InputError, match="R: is not a rotation"):
        validation.as_rotation("R", np.diag([1, 1, -1]))


def test_one_unit_vector():
    np.testing.assert_array_equal(validation.as_unit_vector("n", [0, 0, 1]), [0, 0, 1])
    np.testing.assert_array_equal(validation.as_unit_vector("n", [[0, 0, 1]]), [0, 0, 1])
    np.testing.assert_allclose(validation.as_unit_vector("n", [0, 3, 4], normalize=True),
                               [0, 0.6, 0.8])  # fmt: skip
    with pytest.raises(InputError, match=r"n\[0\]: is a zero vector"):
        validation.as_unit_vector("n", [0, 0, 0])
    with pytest.raises(
        InputError, match=r"n: expected 3 numbers \(one vector\), got shape \(2, 3\)"
    ):
        validation.as_unit_vector("n", [[0, 0, 1], [0, 1, 0]])


# ----------------------------------------------------------------------------------- frames
@given(w=vec3)
def test_so3_exp_log_round_trip(w):
    R = frames.so3_exp(w)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    theta = np.linalg.norm(w)
    if theta < np.pi - 1e-3:
        np.testing.assert_allclose(frames.so3_log(R), w, atol=1e-9)
    np.testing.assert_allclose(frames.so3_exp(frames.so3_log(R)), R, atol=1e-9)


def test_so3_log_near_pi():
    for axis in np.eye(3):
        R = frames.rotation_about(axis, np.pi - 1e-7)
        np.testing.assert_allclose(frames.so3_exp(frames.so3_log(R)), R, atol=1e-9)


@given(w=vec3, t=vec3, p=vec3)
def test_transform_inverse_and_points(w, t, p):
    T = frames.make_transform(frames.so3_exp(w), t)
    np.testing.assert_allclose(frames.invert_transform(T) @ T, np.eye(4), atol=1e-12)
    q = frames.transform_points(T, p[None])[0]
    np.testing.assert_allclose(q, T[:3, :3] @ p + t, atol=1e-12)


@given(n=vec3.filter(lambda v: np.linalg.norm(v) > 1e-3))
def test_orthonormal_frame(n):
    R = frames.orthonormal_frame(n)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(R[:, 2], n / np.linalg.norm(n), atol=1e-12)


def test_skew_is_cross_product():
    a, b = np.array([1.0, 2, 3]), np.array([-2.0, 0.5, 4])
    np.testing.assert_allclose(frames.skew(a) @ b, np.cross(a, b))


def test_random_rotation_is_uniform_enough():
    rng = np.random.default_rng(0)
    Rs = np.array([frames.random_rotation(rng) for _ in range(4000)])
    # E[R] = 0 for the Haar measure on SO(3)
    assert np.abs(Rs.mean(axis=0)).max() < 0.05


# ------------------------------------------------------------------------------------- CLI
def test_negative_values_after_options_are_joined():
    assert join_negative_values(["fk", "--q", "-0.5,1"]) == ["fk", "--q=-0.5,1"]
    assert join_negative_values(["fk", "--q", "-.5"]) == ["fk", "--q=-.5"]
    assert join_negative_values(["fk", "--json", "--q", "1"]) == ["fk", "--json", "--q", "1"]
    assert join_negative_values(["--a", "-b"]) == ["--a", "-b"]


def test_parse_floats():
    assert parse_floats("x", "1, 2 -3") == [1.0, 2.0, -3.0]
    with pytest.raises(InputError, match=r"x: expected 3 values, got 2"):
        parse_floats("x", "1,2", 3)
    with pytest.raises(InputError, match=r"x\[1\]: 'inf' is not a finite number"):
        parse_floats("x", "1,inf")


# ------------------------------------------------------------------------------ bench runner
ROOT = Path(__file__).resolve().parents[1]


def _tree_state() -> tuple[str, dict[str, str]]:
    """``git status`` of the checkout (empty when it is not one) and a hash of every docs file."""
    status = ""
    if (ROOT / ".git").exists() and shutil.which("git"):
        cmd = ["git", "status", "--porcelain", "--untracked-files=all"]
        status = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True).stdout
    docs = {str(p): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted((ROOT / "docs").rglob("*")) if p.is_file()}  # fmt: skip
    return status, docs


def test_bench_writes_to_out_and_leaves_the_checkout_unchanged(tmp_path, capsys, monkeypatch):
    from armhand.cli import main

    before = _tree_state()
    monkeypatch.chdir(ROOT)  # the worst case: run from the checkout itself
    out = tmp_path / "run"
    assert main(["bench", "robots", "--quick", "--out", str(out), "--json"]) == 0
    assert _tree_state() == before
    data = json.loads(capsys.readouterr().out)
    assert data["out_dir"] == str(out) and data["markdown"] == str(out / "benchmarks.md")
    robots_json = json.loads((out / "robots.json").read_text())
    assert robots_json == data["results"]["robots"]
    assert robots_json["_meta"]["command"] == "armhand bench robots --quick"
    assert robots_json["systems"]["kuka_barrett"]["nq"] == 14
    text = (out / "benchmarks.md").read_text()
    assert "## Robot models" in text and "Machine:" in text


def test_bench_default_out_is_a_fresh_folder_in_the_working_directory(tmp_path, monkeypatch):
    from armhand.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["bench", "robots", "--quick"]) == 0
    assert main(["bench", "robots", "--quick"]) == 0
    runs = sorted(p.name for p in tmp_path.iterdir())
    assert len(runs) == 2 and all(
        re.fullmatch(r"armhand-bench-\d{8}-\d{6}(-\d+)?", r) for r in runs
    )
    for r in runs:
        assert sorted(p.name for p in (tmp_path / r).iterdir()) == ["benchmarks.md", "robots.json"]


def test_bench_update_docs_is_explicit_and_needs_a_checkout(tmp_path, capsys, monkeypatch):
    import armhand.bench
    from armhand.cli import main

    before = _tree_state()
    assert main(["bench", "robots", "--quick", "--update-docs"]) == 2
    assert "--update-docs: the docs hold full runs" in capsys.readouterr().err
    assert main(["bench", "robots", "--update-docs", "--out", str(tmp_path)]) == 2
    assert "--out: give either --out DIR or --update-docs" in capsys.readouterr().err
    fake = tmp_path / "site-packages" / "armhand" / "bench.py"
    monkeypatch.setattr(armhand.bench, "__file__", str(fake))
    assert main(["bench", "robots", "--update-docs"]) == 2
    err = capsys.readouterr().err
    assert "--update-docs: armhand is not running from a source checkout" in err
    assert _tree_state() == before


def test_as_choice():
    assert validation.as_choice("metric", "l1", ("linf", "l1")) == "l1"
    with pytest.raises(InputError, match=r"^metric: expected 'linf' or 'l1', got 'l2'$"):
        validation.as_choice("metric", "l2", ("linf", "l1"))
    with pytest.raises(InputError, match=r"^v: expected 'a', 'b' or 'c', got 3$"):
        validation.as_choice("v", 3, ("a", "b", "c"))
