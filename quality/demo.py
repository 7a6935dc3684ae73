"""The grasp-quality step of ``armhand demo``: the packaged ``box_grasp`` example."""

from __future__ import annotations

from typing import Any

__all__ = ["demo_step"]


def demo_step() -> dict[str, Any]:
    """Exact Q (certified bracket), the thesis' method and a Qhull-m bracket for each grasp.

    Qhull-m's L-inf Minkowski sum grows as m^contacts: m = 8 for 3 contacts, m = 4 above.
    """
    from quality import cbf_quality, exact_quality, qhull_quality
    from quality.cli import load_grasp_file

    grasps, _ = load_grasp_file("box_grasp")
    out: dict[str, Any] = {"units": "N per unit normal force, L-inf, torque about the centre"}
    for i, g in enumerate(grasps):
        ex = exact_quality(g)
        n = len(g.points)
        row: dict[str, Any] = {"contacts": n, "force_closure": bool(ex.force_closure)}
        row["exact_lower_upper"] = [round(float(ex.lower), 7), round(float(ex.upper), 7)]
        if ex.force_closure:
            m = 8 if n <= 3 else 4
            qh = qhull_quality(g, m, variant="both")
            row[f"qhull{m}_inner_outer"] = [round(float(qh.lower), 7), round(float(qh.upper), 7)]
            row["thesis_cbf_upper_bound"] = round(float(cbf_quality(g).q), 7)
        out[f"grasp_{i}"] = row
    return out
