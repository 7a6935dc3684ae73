"""The grasp-quality step of ``armhand demo``: the packaged ``box_grasp`` example."""

from __future__ import annotations

from typing import Any

__all__ = ["demo_step", "DEMO_QHULL_S"]

#: Estimated seconds of Qhull-m (inner and outer) allowed per grasp: the demo takes the largest
#: m of ``_EDGES`` that fits (:func:`quality.qhull.qhull_cost_s`; its cost grows like m^N).
DEMO_QHULL_S = 2.0

_EDGES = (8, 6, 5, 4, 3)


def _sig(x: float) -> float:
    """``x`` to 7 significant digits (a small Q keeps its digits; 0 stays 0)."""
    return float(f"{float(x):.7g}")


def demo_step() -> dict[str, Any]:
    """Exact Q (certified bracket), a Qhull-m bracket and the thesis' method for each grasp.

    Returns ``{"units": str, "grasp_0": row, "grasp_1": row, ...}``; every row has the same keys:
    ``contacts``, ``force_closure`` (the exact method's verdict), ``exact_status``,
    ``exact_lower_upper`` (the certified bracket), ``qhull_inner_outer`` (inscribed and
    circumscribed Qhull-m: they bracket Q), ``qhull_edges`` (that m), and
    ``thesis_cbf_upper_bound`` (Alg. 3.1, never below Q). Values to 7 significant digits.
    Loads the exact method's compiled kernel first (:func:`quality.warm_up`), so that a first
    run compiles and caches it, saying so on stderr, and later commands only load it.
    """
    from quality import cbf_quality, exact_quality, qhull_quality, warm_up
    from quality.grasp_file import load_grasp_file
    from quality.qhull import qhull_cost_s

    warm_up()
    grasps, _ = load_grasp_file("box_grasp")
    out: dict[str, Any] = {"units": "N per unit normal force, L-inf, torque about the centre"}
    for i, g in enumerate(grasps):
        ex = exact_quality(g)
        n = g.n_contacts
        m = next(
            (e for e in _EDGES if qhull_cost_s(n, e, g.contact, "linf", "both") <= DEMO_QHULL_S),
            _EDGES[-1],
        )
        qh = qhull_quality(g, m, variant="both")
        out[f"grasp_{i}"] = {
            "contacts": n,
            "force_closure": bool(ex.force_closure),
            "exact_status": ex.status,
            "exact_lower_upper": [_sig(ex.lower), _sig(ex.upper)],
            "qhull_inner_outer": [_sig(qh.lower), _sig(qh.upper)],
            "qhull_edges": m,
            "thesis_cbf_upper_bound": _sig(cbf_quality(g).upper),
        }
    return out
