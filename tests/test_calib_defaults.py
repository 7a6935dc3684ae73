"""Default arguments of the point-set solvers (issue 9 items 6-7, issue 10 item 6).

References: the transform the exact data were made from, and the closed-form optimum (Kabsch) of
(2.6), which HI-SO(3)R3's fixed point must equal.
"""

from __future__ import annotations

import inspect
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from armhand.core.frames import make_transform, rotation_about, transform_points
from calib import (
    POINT_METHODS,
    cpd,
    hi_so3r3,
    icp,
    kabsch,
    point_scene,
    register_points,
    rotation_error,
)

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "calib" / "examples"


def _scene(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """30 points in a 0.2 m box, exactly moved by a rotation of 0.22 rad (odd seeds) or of a
    random angle in [0, pi) (even seeds): the issue's case."""
    rng = np.random.default_rng(seed)
    C = rng.uniform(-0.1, 0.1, size=(30, 3)) + [0.0, 0.0, 0.5]
    angle = 0.22 if seed % 2 else float(rng.uniform(0.0, np.pi))
    T = make_transform(rotation_about(rng.normal(size=3), angle), rng.uniform(-0.2, 0.2, size=3))
    return C, transform_points(T, C), T


def _err(r, T: np.ndarray) -> float:  # type: ignore[no-untyped-def]
    return max(
        rotation_error(r.rotation, T[:3, :3]), float(np.linalg.norm(r.translation - T[:3, 3]))
    )


# ---------------------------------------------------------------- item 6: ICP and CPD defaults


@pytest.mark.parametrize("method", ["icp", "cpd"])
def test_default_icp_and_cpd_find_the_exact_transform(method: str) -> None:
    """Default arguments on exact data: the transform itself. Before, on scenes made the same way,
    ICP (unseeded random start) was wrong on 24 of 26 at 0.22 rad and CPD (identity start) on 19
    of 26 at random angles, every one of them marked converged."""
    for seed in range(12):
        C, B, T = _scene(seed)
        perm = np.random.default_rng(seed).permutation(len(B))
        r = register_points(method, C, B[perm])  # no correspondences used
        assert r.status == "converged" and _err(r, T) < 1e-9, (seed, r.status, _err(r, T))


@pytest.mark.parametrize("method", ["icp", "cpd"])
def test_a_wrong_end_point_is_not_called_converged(method: str) -> None:
    """From single poor starts the local method may stop in a wrong matching; it must then not say
    ``converged`` (status ``local_minimum``)."""
    solver = icp if method == "icp" else cpd
    wrong = 0
    for seed in range(8):
        C, B, T = _scene(seed)
        for k, angle in enumerate((1.5, 2.5, 3.0)):
            R0 = rotation_about(np.random.default_rng(k).normal(size=3), angle) @ T[:3, :3]
            r = solver(C, B, R0=R0, p0=T[:3, 3])
            if _err(r, T) > 1e-6:
                wrong += 1
                assert r.status == "local_minimum" and not r.converged, (seed, angle)
            else:
                assert r.status == "converged"
    assert wrong > 0  # the case is exercised: some of these starts do end in a wrong matching


# ---------------------------------------------------------------- item 7: what HI's tol bounds


@pytest.mark.parametrize("n_points", [pytest.param(3, marks=pytest.mark.slow), 54])
def test_hi_converged_means_within_tol_of_the_closed_form(n_points: int) -> None:
    """``converged`` at tol sigma means within sigma (rad, m) of the optimum of (2.6) (Kabsch).
    Before, tol bounded only the steps: on 3 points from random starts converged results were up
    to 0.2 rad off, and 4.5e-5 rad off on the 54-point board at tol 1e-5."""
    tol = 1e-5
    n_conv = 0
    for seed in range(60 if n_points == 3 else 6):
        C, B, _ = point_scene(seed, noise_m=1e-3 if seed % 2 else 0.0)
        idx = np.random.default_rng(seed).choice(len(C), n_points, replace=False)
        ref = kabsch(C[idx], B[idx])
        r = hi_so3r3(C[idx], B[idx], init="random", rng=seed, tol=tol)
        if r.converged:
            n_conv += 1
            assert rotation_error(r.rotation, ref.rotation) < tol
            assert np.linalg.norm(r.translation - ref.translation) < tol
    assert n_conv >= (55 if n_points == 3 else 6)


# ------------------------------------------------------- issue 10 item 6: one set of defaults


def test_cli_defaults_are_the_api_defaults() -> None:
    """``calib points`` passes no ``--init`` of its own (the method's default applies), and its
    ``--seed`` and ``--correspondence`` defaults equal the API's."""
    from armhand.cli import build_parser

    args = build_parser().parse_args(["calib", "points", "--camera", "c", "--base", "b"])
    assert args.init is None
    for name in ("hi", "gd", "icp", "cpd"):
        sig = inspect.signature(POINT_METHODS[name])
        assert sig.parameters["rng"].default == args.seed, name
    assert inspect.signature(icp).parameters["correspondence"].default == args.correspondence


def _cli_json(*argv: str) -> dict:  # type: ignore[type-arg]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run(
        [sys.executable, "-m", "armhand", "calib", "points", *argv, "--json"],
        capture_output=True,
        text=True,
        env=env,
        check=True,
        cwd=ROOT,
    ).stdout
    j = json.loads(out)
    j.pop("time_s")
    return j


@pytest.mark.parametrize("method", ["hi", "gd", "icp", "cpd"])
def test_default_runs_are_identical_in_the_api_and_the_cli(method: str) -> None:
    """Two default API runs and a default CLI run on the bundled example give the same result,
    to the bit."""
    files = ["--camera", str(EXAMPLES / "camera_points.txt")]
    files += ["--base", str(EXAMPLES / "base_points.txt")]
    from calib import load_points

    C = load_points(EXAMPLES / "camera_points.txt")
    B = load_points(EXAMPLES / "base_points.txt")
    a, b = register_points(method, C, B).to_json(), register_points(method, C, B).to_json()
    a.pop("time_s")
    b.pop("time_s")
    assert a == b
    assert _cli_json(*files, "--method", method) == a


def test_random_starts_are_seeded_by_default() -> None:
    """``--init random`` without ``--seed``: two processes give the same result (the demo's
    HI-SO(3)R3 iterations varied 41, 52, 45, ... between runs before)."""
    files = ["--camera", str(EXAMPLES / "camera_points.txt")]
    files += ["--base", str(EXAMPLES / "base_points.txt")]
    runs = [_cli_json(*files, "--method", "hi", "--init", "random") for _ in range(2)]
    assert runs[0] == runs[1]
    from calib import load_points

    api = register_points(
        "hi", load_points(files[1]), load_points(files[3]), init="random"
    ).to_json()
    api.pop("time_s")
    assert api == runs[0]
