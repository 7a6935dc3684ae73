"""The ``armhand calib`` command line and the file readers (JSON out, one-line errors, exit 2)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from armhand.cli import main
from armhand.core.errors import InputError
from calib import kabsch, load_points, load_poses, point_scene, save_points

EXAMPLES = Path(__file__).resolve().parents[1] / "calib" / "examples"


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def _points(
    capsys: pytest.CaptureFixture[str], camera: Path, base: Path, *options: str
) -> tuple[int, str, str]:
    """``armhand calib points --camera CAMERA --base BASE OPTIONS``: exit code, stdout, stderr."""
    return _run(capsys, "calib", "points", "--camera", str(camera), "--base", str(base), *options)


@pytest.fixture()
def scene_files(tmp_path: Path) -> tuple[Path, Path, np.ndarray]:
    C, B, T = point_scene(0, noise_m=5e-4)
    cam, base = tmp_path / "cam.csv", tmp_path / "base.npy"
    cam.write_text("x,y,z\n" + "\n".join(",".join(f"{v:.12f}" for v in row) for row in C) + "\n")
    np.save(base, B)
    return cam, base, T


@pytest.mark.parametrize("method", ["kabsch", "hi", "gd", "icp", "cpd"])
def test_points_json(capsys: pytest.CaptureFixture[str], scene_files, method: str) -> None:
    cam, base, T = scene_files
    rc, out, _ = _points(capsys, cam, base, "--method", method, "--json")
    assert rc == 0
    j = json.loads(out)
    ref = kabsch(load_points(cam), load_points(base))
    # the fields of Registration.to_json (pinned in test_calib_registration.test_dispatch_and_json)
    assert set(j) == set(ref.to_json())
    tol = 1e-3 if method == "cpd" else 1e-6  # CPD's optimum (a GMM fit) is near, not equal
    assert np.allclose(j["rotation"], ref.rotation, atol=tol)
    assert np.allclose(j["translation"], ref.translation, atol=tol)
    assert np.allclose(j["rotation"], T[:3, :3], atol=1e-2)
    assert j["rms_m"] < 2e-3 and j["converged"] is True


def test_points_random_start_and_text(capsys: pytest.CaptureFixture[str], scene_files) -> None:
    cam, base, T = scene_files
    rc, out, _ = _points(
        capsys, cam, base, "--method", "hi", "--init", "random", "--seed", "3", "--tol", "1e-10"
    )
    assert rc == 0 and "rms" in out and "rotation" in out


def test_points_bundled_example(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = _points(
        capsys, EXAMPLES / "camera_points.txt", EXAMPLES / "base_points.txt", "--json"
    )
    assert rc == 0 and json.loads(out)["rms_m"] < 0.01


@pytest.mark.parametrize(
    "method", ["tsai", "park", "horaud", "andreff", "daniilidis", "shah", "li"]
)
def test_axxb_json_on_bundled_example(capsys: pytest.CaptureFixture[str], method: str) -> None:
    truth = np.array(json.loads((EXAMPLES / "poses.json").read_text())["camera_in_gripper_true"])
    rc, out, _ = _run(
        capsys,
        "calib",
        "axxb",
        "--poses",
        str(EXAMPLES / "poses.json"),
        "--method",
        method,
        "--json",
    )
    assert rc == 0
    j = json.loads(out)
    assert set(j) == {"camera_in_gripper", "target_in_base"}  # one shape for every method
    assert (j["target_in_base"] is None) == (method not in ("shah", "li"))
    X = np.array(j["camera_in_gripper"])
    assert X.shape == (4, 4)
    # the simultaneous linear solvers' translations are biased (as OpenCV's, see test_calib_real)
    tol = {"andreff": 0.05, "li": 0.1}.get(method, 0.01)
    assert np.linalg.norm(X[:3, 3] - truth[:3, 3]) < tol
    assert np.allclose(X[:3, :3], truth[:3, :3], atol=0.02)


def _err_line(capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    rc, out, err = _run(capsys, *argv)
    assert rc == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("armhand: error: ")
    return lines[0]


def test_cli_errors(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    two = tmp_path / "two.txt"
    two.write_text("0 0 0\n1 0 0\n")
    line3 = tmp_path / "line.txt"
    line3.write_text("0 0 0\n1 1 1\n2 2 2\n3 3 3\n")
    nan = tmp_path / "nan.txt"
    nan.write_text("0 0 0\n1 0 0\nnan 1 0\n")
    good = EXAMPLES / "camera_points.txt"
    assert "--camera (two.txt): expected at least 3 points" in _err_line(
        capsys, "calib", "points", "--camera", str(two), "--base", str(two)
    )
    assert "--camera (line.txt): points are collinear" in _err_line(
        capsys, "calib", "points", "--camera", str(line3), "--base", str(line3)
    )
    assert "contains NaN" in _err_line(
        capsys, "calib", "points", "--camera", str(nan), "--base", str(nan)
    )
    assert "--base (camera_points.txt): has 54 points but --camera (line.txt) has 4" in _err_line(
        capsys, "calib", "points", "--camera", str(line3), "--base", str(good), "--method", "hi"
    )
    assert "missing.txt: file not found" in _err_line(
        capsys, "calib", "points", "--camera", str(tmp_path / "missing.txt"), "--base", str(good)
    )
    bad_json = tmp_path / "bad.json"
    bad_json.write_text("{not json")
    assert "not valid JSON" in _err_line(capsys, "calib", "axxb", "--poses", str(bad_json))
    data = json.loads((EXAMPLES / "poses.json").read_text())
    few = tmp_path / "few.json"
    few.write_text(json.dumps({"poses": data["poses"][:2]}))
    assert "gripper_in_base: expected at least 3 poses, got 2" in _err_line(
        capsys, "calib", "axxb", "--poses", str(few)
    )
    broken = tmp_path / "broken.json"
    p = data["poses"][:4]
    p[2] = {**p[2], "target_in_camera": {"R": [[1, 0], [0, 1]], "t": [0, 0, 0]}}
    broken.write_text(json.dumps({"poses": p}))
    assert "poses[2].target_in_camera.R: expected shape (3, 3)" in _err_line(
        capsys, "calib", "axxb", "--poses", str(broken)
    )


def test_readers_roundtrip(tmp_path: Path) -> None:
    C, _, _ = point_scene(1)
    for name in ("p.txt", "p.npy"):
        save_points(tmp_path / name, C)
        assert np.allclose(load_points(tmp_path / name), C, atol=1e-9)
    (tmp_path / "semi.csv").write_text("# comment\n1;2;3\n4;5;6\n")
    assert load_points(tmp_path / "semi.csv").shape == (2, 3)
    (tmp_path / "ragged.txt").write_text("1 2 3\n4 5\n")
    with pytest.raises(InputError, match="different numbers of columns"):
        load_points(tmp_path / "ragged.txt")
    (tmp_path / "words.txt").write_text("1 2 3\na b c\n")
    with pytest.raises(InputError, match="line 2"):
        load_points(tmp_path / "words.txt")
    poses = load_poses(EXAMPLES / "poses.json")
    assert poses.m == 10 and len(poses.corners_in_camera) == 10
    assert poses.corners_in_target is not None and poses.corners_in_target.shape == (54, 3)


@pytest.mark.slow
def test_bench_quick_runs_and_renders() -> None:
    import calib.bench as bench

    result = bench.run(quick=True)
    text = bench.render(json.loads(json.dumps(result)))  # survives the JSON round trip
    assert text.startswith("## Hand-eye calibration (Chapter 2)")
    assert "Table 2.2" in text and "Fig. 2.9" in text and "Fig. 2.10" in text
    rows = result["table_2_2"]
    # the point-set methods with correspondences all reach the same per-view optimum
    assert rows["hi"]["train_rae_mm"] == pytest.approx(rows["kabsch"]["train_rae_mm"], rel=1e-3)
    assert rows["icp"]["train_rae_mm"] == pytest.approx(rows["kabsch"]["train_rae_mm"], rel=1e-6)


def test_cli_method_lists_are_the_solver_registries() -> None:
    from armhand.cli.calib import _AXXB_METHODS, _POINT_METHODS
    from calib import AXXB_METHODS, AXYB_METHODS, POINT_METHODS

    assert _POINT_METHODS == list(POINT_METHODS)
    assert _AXXB_METHODS == [*AXXB_METHODS, *AXYB_METHODS]
