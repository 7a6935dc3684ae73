"""Shared core: input validation, frame maths, CLI argument handling, objects, bench runner."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from armhand import frames, validation
from armhand.cli import _join_negative_values, parse_floats
from armhand.errors import InputError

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
    assert _join_negative_values(["fk", "--q", "-0.5,1"]) == ["fk", "--q=-0.5,1"]
    assert _join_negative_values(["fk", "--q", "-.5"]) == ["fk", "--q=-.5"]
    assert _join_negative_values(["fk", "--json", "--q", "1"]) == ["fk", "--json", "--q", "1"]
    assert _join_negative_values(["--a", "-b"]) == ["--a", "-b"]


def test_parse_floats():
    assert parse_floats("x", "1, 2 -3") == [1.0, 2.0, -3.0]
    with pytest.raises(InputError, match=r"x: expected 3 values, got 2"):
        parse_floats("x", "1,2", 3)
    with pytest.raises(InputError, match=r"x\[1\]: 'inf' is not a finite number"):
        parse_floats("x", "1,inf")


# ---------------------------------------------------------------------------------- objects
def test_load_object_mesh_and_cloud(tmp_path):
    import trimesh

    from armhand.objects import load_object

    box = trimesh.creation.box(extents=[0.1, 0.2, 0.3])
    box.export(tmp_path / "box.ply")
    obj = load_object(tmp_path / "box.ply")
    lo, hi = obj.bounds
    np.testing.assert_allclose(hi - lo, [0.1, 0.2, 0.3], atol=1e-9)
    moved = obj.resting_at(np.array([0.5, 0.0]), 0.0)
    assert moved.bounds[0][2] == pytest.approx(0.0)
    np.testing.assert_allclose((moved.bounds[0] + moved.bounds[1])[:2] / 2, [0.5, 0.0])
    np.savetxt(tmp_path / "c.xyz", np.random.default_rng(0).normal(size=(20, 3)))
    assert load_object(tmp_path / "c.xyz").faces is None
    (tmp_path / "bad.xyz").write_text("1 2\n3 4\n")
    with pytest.raises(InputError, match="object: .*expected N x 3"):
        load_object(tmp_path / "bad.xyz")
    (tmp_path / "x.foo").write_text("")
    with pytest.raises(InputError, match="unsupported file type '.foo'"):
        load_object(tmp_path / "x.foo")


# ------------------------------------------------------------------------------ bench runner
def test_bench_runner_writes_json_and_markdown(tmp_path, capsys):
    from armhand.cli import main

    md = tmp_path / "benchmarks.md"
    code = main(["bench", "robots", "--quick", "--out-dir", str(tmp_path), "--markdown", str(md),
                 "--json"])  # fmt: skip
    assert code == 0
    data = json.loads(capsys.readouterr().out)["robots"]
    assert data["_meta"]["command"] == "armhand bench robots --quick"
    assert data["systems"]["kuka_barrett"]["nq"] == 14
    text = md.read_text()
    assert "## Robot models" in text and "Machine:" in text


def test_as_choice():
    assert validation.as_choice("metric", "l1", ("linf", "l1")) == "l1"
    with pytest.raises(InputError, match=r"^metric: expected 'linf' or 'l1', got 'l2'$"):
        validation.as_choice("metric", "l2", ("linf", "l1"))
    with pytest.raises(InputError, match=r"^v: expected 'a', 'b' or 'c', got 3$"):
        validation.as_choice("v", 3, ("a", "b", "c"))
