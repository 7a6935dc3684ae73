"""The grasp-quality step of ``armhand demo``: one row shape for every grasp (issue 10 item 8)."""

from __future__ import annotations

import json

import pytest

from quality.demo import DEMO_QHULL_S, demo_step
from quality.qhull import qhull_cost_s

#: The documented row (quality.demo.demo_step).
ROW = {
    "contacts",
    "force_closure",
    "exact_status",
    "exact_lower_upper",
    "qhull_inner_outer",
    "qhull_edges",
    "thesis_cbf_upper_bound",
}


@pytest.mark.slow
def test_demo_rows_have_one_shape_and_consistent_values() -> None:
    out = json.loads(json.dumps(demo_step()))  # JSON-serialisable as armhand demo --json prints it
    rows = {k: v for k, v in out.items() if k.startswith("grasp_")}
    assert set(out) == {"units", *rows} and len(rows) == 3
    # the keys used to change with the grasp (qhull8_inner_outer vs qhull4_inner_outer, and no
    # Qhull-m or cbf keys at all for the grasp that is not force closure)
    assert all(set(r) == ROW for r in rows.values())
    for r in rows.values():
        lo, up = r["exact_lower_upper"]
        inner, outer = r["qhull_inner_outer"]
        assert inner <= lo <= up <= outer  # the exact Q inside the Qhull-m bracket
        assert r["thesis_cbf_upper_bound"] >= lo  # the thesis' method is an upper bound
        m = r["qhull_edges"]
        # the largest m whose estimate fits the demo's budget
        assert qhull_cost_s(r["contacts"], m, "hard", "linf", "both") <= DEMO_QHULL_S
        assert m == 8 or qhull_cost_s(r["contacts"], m + 1, "hard", "linf", "both") > DEMO_QHULL_S
    assert [r["contacts"] for r in rows.values()] == [3, 4, 2]
    assert rows["grasp_2"]["force_closure"] is False
    assert rows["grasp_2"]["exact_status"] == "rank_deficient"
    assert rows["grasp_2"]["qhull_inner_outer"] == [0.0, 0.0]
