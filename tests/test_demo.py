"""``armhand demo`` (the README's first command) end to end, and its numbers' consistency."""

from __future__ import annotations

import json

from armhand.cli import main


def test_demo_runs_and_is_consistent(capsys, tmp_path):
    html = tmp_path / "demo.html"
    assert main(["demo", "--json", "--html", str(html)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert html.stat().st_size > 100_000 and out["scene_html"] == str(html.resolve())
    assert set(out) == {"robots", "calib", "quality", "scene_html"}
    for name in ("kuka_barrett", "panda_allegro"):
        r = out["robots"][name]
        assert r["home_self_collisions"] == 0 and r["jacobian_vs_finite_difference"] < 1e-7
    assert out["calib"]["points_kabsch_rms_mm"] == out["calib"]["points_hi_rms_mm"]
    for key, row in out["quality"].items():
        if not key.startswith("grasp_"):
            continue
        lo, up = row["exact_lower_upper"]
        assert lo <= up
        if row["force_closure"]:
            inner, outer = row["qhull_inner_outer"]
            assert inner <= lo and up <= outer  # exact Q inside the Qhull-m bracket
            assert row["thesis_cbf_upper_bound"] >= lo  # the thesis' method is an upper bound
        else:
            assert up == 0.0
