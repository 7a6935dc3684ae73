"""The exact Q's compiled kernel: loaded once, compile announced, its cost kept out of time_s.

Issue 10 item 2: the first exact Q compiled the numba kernel silently (about 10 s) and reported
the compile as the first grasp's solve time.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

_FIRST_USE = """
import json, sys
from quality import exact_quality, warm_up
from quality.grasp_file import load_grasp_file
grasps, _ = load_grasp_file("box_grasp")
a = exact_quality(grasps[0])
b = exact_quality(grasps[1])
rec = warm_up()  # already loaded: the record of the load that happened inside exact_quality
out = {"a": [a.time_s, a.details.get("load_s")], "b": [b.time_s, b.details.get("load_s")]}
print(json.dumps({**out, "compiled": rec.compiled, "seconds": rec.seconds}))
"""


def _env(cache: Path) -> dict[str, str]:
    return {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(ROOT)}


@pytest.mark.slow
def test_first_use_compiles_once_says_so_and_keeps_it_out_of_time_s(tmp_path: Path) -> None:
    # an empty numba cache (NUMBA_CACHE_DIR) is a fresh install: the first exact Q compiles
    cache = tmp_path / "numba"
    cli = [sys.executable, "-m", "armhand", "quality", "--grasp", "box_grasp", "--json"]
    p = subprocess.run(cli, env=_env(cache), capture_output=True, text=True, check=True)
    out = json.loads(p.stdout)  # stdout holds the JSON alone
    lines = [ln for ln in p.stderr.splitlines() if "exact-Q kernel" in ln]
    assert len(lines) == 1 and "compiling" in lines[0], p.stderr  # once, for three grasps
    assert out["kernel_compiled"] is True
    # the compile (seconds) is reported apart, not as the first grasp's solve (milliseconds)
    assert out["results"][0]["time_s"] < out["load_s"]
    # a later process finds the cache: it loads, says nothing, and reports no compile; the
    # library puts the load on the first call's details only
    p2 = subprocess.run(
        [sys.executable, "-c", _FIRST_USE], env=_env(cache), capture_output=True, text=True
    )
    assert p2.returncode == 0, p2.stderr
    assert "exact-Q kernel" not in p2.stderr, p2.stderr
    warm = json.loads(p2.stdout)
    assert warm["compiled"] is False
    assert warm["a"][1] == warm["seconds"] and warm["b"][1] is None


def test_warm_up_compiles_the_specialisation_exact_quality_calls() -> None:
    # were the warm-up's argument types not those of the real call, numba would compile a second
    # specialisation at the first exact Q (the stall warm_up is there to avoid)
    from quality import exact_quality, kernel, warm_up
    from quality.epa import run_epa
    from quality.grasp_file import load_grasp_file

    rec = warm_up(verbose=False)
    assert warm_up() is rec  # once per process
    assert kernel.ensure_loaded() == 0.0
    for g in load_grasp_file("box_grasp")[0]:
        for metric in ("linf", "l1"):
            exact_quality(g, metric)
    assert run_epa.signatures == [kernel.kernel_arg_types()]
    assert kernel.is_cached() is True  # the compile (here or earlier) was written to the cache


def test_is_cached_reads_numba_s_own_index(tmp_path: Path) -> None:
    code = "from quality import kernel; print(kernel.is_cached())"
    p = subprocess.run(
        [sys.executable, "-c", code],
        env=_env(tmp_path / "empty"),
        capture_output=True,
        text=True,
        check=True,
    )
    assert p.stdout.strip() == "False"
