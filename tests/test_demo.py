"""``armhand demo`` (the README's first command) end to end, and its numbers' consistency."""

from __future__ import annotations

import json

import pytest

from armhand.cli import main


@pytest.mark.slow
def test_demo_runs_and_is_consistent(capsys, tmp_path):
    html = tmp_path / "demo.html"
    assert main(["demo", "--json", "--html", str(html)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert html.stat().st_size > 100_000 and out["scene_html"] == str(html.resolve())
    assert set(out) == {"robots", "calib", "quality", "ik", "plan", "scene_html"}
    plan = out["plan"]  # the planned grasp of the can, collision free, with its approach
    assert plan["success"] and plan["collision_free"] and plan["status"] == "converged"
    assert plan["q_unscaled"] >= 2.5e-4 and plan["min_distance_m"] > 0
    assert plan["approach"]["success"] and plan["approach"]["states"] > 2
    ik = out["ik"]
    assert ik["targets"] == len(ik["results"]) == 3 and ik["solved"] == 3
    for row in ik["results"]:  # solved within the thesis' tolerances (5 mm, 3 degrees)
        assert row["status"] == "converged"
        assert row["max_position_error_m"] <= 0.005 and row["max_normal_error_rad"] <= 0.0524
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

    _the_report_states_the_numbers(out, capsys)


def _the_report_states_the_numbers(out, capsys):
    """The text report (the demo without --json) of the same run: its numbers, no raw dicts."""
    import armhand.demo as demo

    text = "\n".join(demo.summary_lines(out))
    plan, ik = out["plan"], out["ik"]
    assert f"Q {plan['q_unscaled']:.4g}, collision free" in text
    assert f"{ik['solved']} of {ik['targets']} packaged fingertip targets solved" in text
    assert f"closed form {out['calib']['points_kabsch_rms_mm']:.2f} mm RMS" in text
    assert "grasp_2, 2 contacts: no force closure, Q = 0" in text
    assert f"scene: {out['scene_html']}" in text and "{" not in text
    assert max(len(line) for line in text.splitlines()) <= 100
    original = demo.run_demo
    try:
        demo.run_demo = lambda html: out
        assert main(["demo"]) == 0
    finally:
        demo.run_demo = original
    assert capsys.readouterr().out == text + "\n"
    _the_readme_shows_the_report(text)


def _the_readme_shows_the_report(text):
    """The README's copy of the report is the report, its times and the scene's path aside
    (every other number as the demo computes it)."""
    import re
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    start = readme.index("armhand demo: the toolkit end to end")
    shown = readme[start : readme.index("```", start)].rstrip("\n").splitlines()

    def shape(line: str) -> str:
        line = re.sub(r"scene: \S+", "scene: PATH", line)
        return re.sub(r"\d+(\.\d+)? (s|ms)\b", "# s", line)  # durations vary run to run

    assert [shape(x) for x in shown] == [shape(x) for x in text.splitlines()]
