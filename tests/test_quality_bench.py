from quality.bench import THESIS, _stats, render


def test_render_places_thesis_numbers_beside_ours() -> None:
    q_ex = [0.002, 0.004, 0.0]
    methods = {
        "exact": {**_stats(q_ex, [0.01, 0.02, 0.03], None), "statuses": {"converged": 3}},
        "cbf": _stats([0.004, 0.008, 0.001], [0.05, 0.05, 0.05], q_ex),
        "qhull-8": _stats([0.0019], [0.5], q_ex),
    }
    result = {
        "mu": 0.3,
        "gamma": 0.2,
        "q_units": "N",
        "objects": [
            {
                "object": "banana",
                "source": "stand-in",
                "contact": "hard",
                "n_contacts": 3,
                "n_grasps": 3,
                "sampling_s": 0.1,
                "methods": methods,
                "qhull_grasps": 1,
                "qhull_budget_s": 1.0,
                "qhull_m_not_run": [9],
                "speed_vs_qhull8": {
                    "grasps": 1,
                    "exact_median_s": 0.01,
                    "qhull8_median_s": 0.5,
                    "ratio_qhull8_over_exact": 50.0,
                },
            }
        ],
    }
    md = render(result)
    assert md.startswith("## Grasp quality (Chapter 3)")
    assert "Table 3.2" in md and "x50.0" in md and "m = [9]" in md
    assert f"{THESIS['banana']['Proposed'][2]:.4g}" in md  # 1.109 s beside cbf
    assert methods["cbf"]["rel_err_n"] == 2  # the zero exact Q is left out of relative errors
    assert methods["cbf"]["rel_err_mean"] == 1.0


def test_both_engines_agree_on_the_benchmark_path() -> None:
    import numpy as np

    from quality.bench import _exact_both_engines
    from quality.shapes import Box, random_force_closure_grasps

    grasps = random_force_closure_grasps(
        Box(0.05, 0.03, 0.08), 4, 3, np.random.default_rng(3), 0.3, 0.2, "soft"
    )
    for metric in ("linf", "l1"):
        exact, qhull, q, t = _exact_both_engines(grasps, metric, "box")
        assert exact["n"] == qhull["n"] == len(q) == len(t) == 3
        assert sum(exact["engines"].values()) == 3
        assert qhull["disjoint_brackets"] == 0
        assert abs(qhull["rel_err_max"]) < 2e-6 and abs(qhull["rel_err_min"]) < 2e-6
