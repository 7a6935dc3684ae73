"""Benchmark reproducing the thesis' Tables 3.2-3.4 (``armhand bench quality``).

Six objects from the YCB meshes in ``../shared/data/objects/ycb`` (built-in stand-in shapes when
that folder is absent), ``mu = 0.3``, ``gamma = 0.2``, 100 random force-closure grasps each
(contacts sampled on the mesh surface; torque about the vertex centroid): banana, power drill and
bleach cleanser with 3, 4 and 5 hard-finger contacts; master chef can, claw hammer and cracker box
with 3, 4 and 5 soft-finger contacts. For every method: min/max Q, mean/sd time, and the error
against the exact Q. The exact Q and the thesis' method run on every grasp; Qhull-m, whose cost
grows like ``(m + 1)^N`` (soft: ``(2m + 1)^N``), runs on the first few grasps of each object and,
in increasing m, for as long as its estimated cost (:func:`quality.qhull.qhull_cost_s`) fits a
per-object time budget (the m values left out are listed in the output); Qhull-8, the speed
reference, runs on one grasp at least wherever that is estimated under ``_Q8_MIN_RUN_S``.
Timings are single-process wall times on the machine recorded by the runner.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

__all__ = ["run", "render", "OBJECTS", "THESIS"]

#: (object, YCB file, contact model, contacts, stand-in shape) as in Tables 3.2-3.4.
OBJECTS: list[tuple[str, str, str, int]] = [
    ("banana", "banana.ply", "hard", 3),
    ("power drill", "power_drill.ply", "hard", 4),
    ("cleanser bottle", "bleach_cleanser.ply", "hard", 5),
    ("can", "master_chef_can.ply", "soft", 3),
    ("hammer", "claw_hammer.ply", "soft", 4),
    ("cracker box", "cracker_box.ply", "soft", 5),
]

#: Thesis Tables 3.2-3.4 (MATLAB r2019b, i5-5200U): method -> (Q min, Q max, time mean s, sd s).
THESIS: dict[str, dict[str, tuple[float, float, float, float]]] = {
    "banana": {
        "Proposed": (1.18e-7, 1.16e-3, 1.1091, 0.6660),
        "Qhull-5": (4.21e-2, 8.93e-2, 6.5833, 0.6923),
        "Qhull-8": (5.00e-7, 1.01e-2, 8.4916, 1.4610),
        "Qhull-9": (4.85e-7, 7.40e-5, 10.9036, 1.1889),
        "Qhull-10": (9.54e-5, 2.75e-3, 15.9925, 3.0494),
        "Qhull-13": (2.50e-2, 3.90e-2, 20.4811, 4.0401),
        "Qhull-15": (5.35e-7, 2.72e-5, 25.1361, 5.1627),
        "Qhull-17": (1.95e-2, 3.26e-2, 22.3091, 4.8169),
    },
    "can": {
        "Proposed": (1.03e-5, 1.69e-3, 1.1946, 0.8121),
        "Qhull-5": (4.64e-3, 8.72e-2, 19.7646, 2.5444),
        "Qhull-8": (2.09e-7, 1.22e-2, 20.3274, 2.9333),
        "Qhull-9": (4.33e-7, 6.02e-7, 13.7367, 0.9708),
        "Qhull-10": (3.57e-3, 1.61e-2, 29.6489, 5.8831),
        "Qhull-13": (2.63e-2, 7.88e-2, 43.8785, 11.1880),
        "Qhull-15": (5.24e-7, 6.85e-7, 31.7682, 12.7370),
        "Qhull-17": (2.18e-2, 7.61e-2, 45.4346, 20.2032),
    },
    "power drill": {
        "Proposed": (1.41e-7, 1.26e-3, 1.2441, 0.8372),
        "Qhull-5": (2.19e-2, 1.40e-1, 10.8608, 3.0631),
        "Qhull-8": (5.01e-7, 2.30e-2, 16.8790, 2.3686),
        "Qhull-9": (5.33e-7, 2.82e-4, 17.8227, 3.3504),
        "Qhull-10": (7.38e-7, 1.58e-2, 28.6167, 4.5378),
        "Qhull-13": (1.31e-2, 7.58e-2, 19.6621, 5.2444),
        "Qhull-15": (1.31e-2, 7.58e-2, 43.3528, 13.3126),
        "Qhull-17": (1.04e-2, 5.62e-2, 24.7275, 5.7986),
    },
    "hammer": {
        "Proposed": (2.16e-7, 3.37e-4, 1.4569, 0.9688),
        "Qhull-5": (1.58e-2, 5.27e-2, 21.0927, 3.4943),
        "Qhull-8": (7.52e-3, 1.35e-2, 32.9613, 14.7716),
        "Qhull-9": (4.48e-7, 6.64e-7, 38.7754, 23.0801),
        "Qhull-10": (4.54e-3, 9.01e-3, 66.7382, 29.1699),
        "Qhull-13": (3.18e-2, 5.22e-2, 106.9676, 129.3091),
        "Qhull-15": (5.23e-7, 7.29e-7, 685.1036, 848.6893),
        "Qhull-17": (2.93e-2, 5.12e-2, 178.7923, 143.2959),
    },
    "cleanser bottle": {
        "Proposed": (1.27e-7, 1.30e-3, 1.5835, 1.1145),
        "Qhull-5": (1.16e-1, 2.09e-1, 8.5327, 2.3327),
        "Qhull-8": (5.00e-7, 1.19e-2, 20.7646, 5.0158),
        "Qhull-9": (4.83e-7, 6.62e-4, 37.7040, 10.8483),
        "Qhull-10": (7.22e-7, 3.50e-3, 55.4412, 20.7376),
        "Qhull-13": (4.45e-2, 8.72e-2, 26.3182, 9.1274),
        "Qhull-15": (5.23e-7, 1.91e-4, 464.3587, 484.6158),
        "Qhull-17": (3.66e-2, 8.12e-2, 53.8731, 24.1987),
    },
    "cracker box": {
        "Proposed": (2.80e-7, 1.96e-3, 1.7293, 0.3502),
        "Qhull-5": (3.33e-2, 5.37e-2, 82.8356, 46.0398),
        "Qhull-8": (1.74e-3, 8.23e-3, 258.4507, 317.9621),
        "Qhull-9": (4.13e-7, 5.89e-7, 629.7605, 570.6241),
        "Qhull-10": (4.20e-3, 9.19e-3, 1373.8469, 1404.2188),
    },
}

#: Qhull-8 is the speed reference of the exact Q: it runs on one grasp at least whenever its
#: estimated cost (inner and outer) is under this many seconds, beyond the per-object budget
#: (measured here: 55 s for one inner run on 5 hard contacts, 113 s on 4 soft ones).
_Q8_MIN_RUN_S = 450.0

_TABLE_OF = {
    "banana": "3.2",
    "can": "3.2",
    "power drill": "3.3",
    "hammer": "3.3",
    "cleanser bottle": "3.4",
    "cracker box": "3.4",
}


def _stand_in(name: str) -> Any:
    from armhand.core.objects import Box, Cylinder, Ellipsoid

    return {
        "banana": Ellipsoid(0.09, 0.02, 0.018),
        "power drill": Box(0.09, 0.03, 0.095),
        "cleanser bottle": Box(0.05, 0.035, 0.125),
        "can": Cylinder(0.051, 0.07),
        "hammer": Box(0.16, 0.02, 0.014),
        "cracker box": Box(0.08, 0.03, 0.105),
    }[name]


def _stats(q: list[float], t: list[float], q_ref: list[float] | None) -> dict[str, Any]:
    qa, ta = np.asarray(q), np.asarray(t)
    out: dict[str, Any] = {
        "n": len(qa),
        "q_min": float(qa.min()),
        "q_max": float(qa.max()),
        "t_mean_s": float(ta.mean()),
        "t_sd_s": float(ta.std(ddof=1)) if len(ta) > 1 else 0.0,
        "t_median_s": float(np.median(ta)),
    }
    if q_ref is not None:
        ref = np.asarray(q_ref[: len(qa)])
        ok = ref > 1e-12  # relative errors only where the exact Q is not zero
        rel = (qa[ok] - ref[ok]) / ref[ok]
        if len(rel):
            out.update(
                rel_err_mean=float(rel.mean()),
                rel_err_min=float(rel.min()),
                rel_err_max=float(rel.max()),
                rel_err_n=int(ok.sum()),
            )
    return out


def _exact_both_engines(
    grasps: list[Any], metric: str, name: str
) -> tuple[dict[str, Any], dict[str, Any], list[float], list[float]]:
    """The exact Q of every grasp on the compiled kernel and on the Qhull engine (the baseline).

    Returns the two engines' statistics (engine counts and statuses; the Qhull engine's error
    against the kernel and the number of grasps whose brackets are disjoint) and the kernel's Q
    and times.
    """
    from tqdm import tqdm

    from quality.exact import exact_quality

    q_ex, t_ex, st_ex, engines = [], [], [], []
    q_qh, t_qh, disagree = [], [], 0
    for g in tqdm(grasps, desc=f"{name}: exact ({metric})", leave=False):
        r = exact_quality(g, metric)
        q_ex.append(r.q)
        t_ex.append(r.time_s)
        st_ex.append(r.status)
        eng = str(r.details.get("engine", "?"))
        if "fallback_from" in r.details:
            eng += f" (after epa: {r.details['fallback_from']})"
        engines.append(eng)
        rq = exact_quality(g, metric, engine="qhull")  # the same algorithm on scipy's Qhull
        q_qh.append(rq.q)
        t_qh.append(rq.time_s)
        tol = 1e-12 * max(r.upper, rq.upper)
        if r.lower > rq.upper + tol or rq.lower > r.upper + tol:
            disagree += 1
    exact = {
        **_stats(q_ex, t_ex, None),
        "statuses": {s: st_ex.count(s) for s in sorted(set(st_ex))},
        "engines": {e: engines.count(e) for e in sorted(set(engines))},
    }
    qhull = {**_stats(q_qh, t_qh, q_ex), "disjoint_brackets": disagree}
    return exact, qhull, q_ex, t_ex


def run(quick: bool = False) -> dict[str, Any]:
    """Run the benchmark (``quick``: 4 grasps per object, 2 for Qhull-m, small budgets)."""
    from quality.kernel import warm_up
    from quality.shapes import random_force_closure_grasps

    n_grasps = 4 if quick else 100
    n_qhull = 2 if quick else 3
    budget = 2.0 if quick else 100.0  # estimated seconds of Qhull-m per object, all m together
    m_values = (3, 4, 5, 8) if quick else (3, 4, 5, 8, 9, 10, 13, 15, 17)
    rng = np.random.default_rng(2021)
    from armhand.core.objects.catalogue import ycb_dir

    ycb = ycb_dir()
    objects: list[dict[str, Any]] = []
    for name, fname, contact, nc in OBJECTS:
        shape, source = _shape(name, ycb / fname, fname)
        t0 = time.perf_counter()
        grasps = random_force_closure_grasps(shape, nc, n_grasps, rng, 0.3, 0.2, contact)
        t_sample = time.perf_counter() - t0
        if not objects:  # load the compiled kernel (a one-time cost per process) untimed
            warm_up()
        exact_s, qhull_s, q_ex, t_ex = _exact_both_engines(grasps, "linf", name)
        methods: dict[str, Any] = {
            "exact": exact_s,
            "exact-qhull": qhull_s,
            "cbf": _cbf_stats(grasps, name, q_ex),
        }
        l1_exact, l1_qhull, _, _ = _exact_both_engines(grasps, "l1", name)
        qhull_m = (m_values, n_qhull, budget)
        not_run = _qhull_runs(grasps, name, contact, nc, qhull_m, quick, q_ex, methods)
        objects.append(
            {
                "object": name,
                "source": source,
                "contact": contact,
                "n_contacts": nc,
                "n_grasps": len(grasps),
                "sampling_s": t_sample,
                "methods": methods,
                "qhull_grasps": n_qhull,
                "qhull_budget_s": budget,
                "qhull_m_not_run": not_run,
                "speed_vs_qhull8": _speed_vs_qhull8(methods, t_ex),
                "l1": {"exact": l1_exact, "exact-qhull": l1_qhull},
            }
        )
    return {
        "mu": 0.3,
        "gamma": 0.2,
        "metric": "linf",
        "objects": objects,
        "q_units": "N per unit normal force (torque about the vertex centroid, metres)",
    }


def _shape(name: str, path: Any, fname: str) -> tuple[Any, str]:
    """The object's YCB mesh at ``path`` (its built-in stand-in when the file is absent) and
    where it came from."""
    if path.is_file():
        from armhand.core.objects import load_object

        return load_object(path), f"YCB {fname}"
    shape = _stand_in(name)
    return shape, f"stand-in {type(shape).__name__}"


def _cbf_stats(grasps: list[Any], name: str, q_ex: list[float]) -> dict[str, Any]:
    """The thesis' method (Alg. 3.1) on every grasp: its statistics against the exact Q."""
    from tqdm import tqdm

    from quality.cbf import cbf_quality

    q_cb, t_cb = [], []
    for g in tqdm(grasps, desc=f"{name}: cbf", leave=False):
        c = cbf_quality(g)
        q_cb.append(c.q)
        t_cb.append(c.time_s)
    return _stats(q_cb, t_cb, q_ex)


def _qhull_runs(
    grasps: list[Any], name: str, contact: str, nc: int,
    qhull_m: tuple[tuple[int, ...], int, float], quick: bool, q_ex: list[float],
    methods: dict[str, Any],
) -> list[int]:  # fmt: skip
    """Qhull-m (inner and outer) on the first grasps, in increasing m, while the estimated cost
    fits the object's budget; ``qhull_m`` is ``(m values, grasps, budget s)``. Adds the
    ``qhull-m`` and ``qhull-m-outer`` statistics to ``methods``; returns the m not run."""
    from tqdm import tqdm

    from quality.qhull import qhull_cost_s, qhull_quality

    m_values, n_qhull, budget = qhull_m
    not_run: list[int] = []
    left = budget
    for m in m_values:
        est = qhull_cost_s(nc, m, contact, "linf", "both")  # one inner and one outer run
        n_q = min(n_qhull, int(left // est))
        if m == m_values[0] or (m == 8 and est <= _Q8_MIN_RUN_S and not quick):
            n_q = max(n_q, 1)  # on one grasp at least
        if n_q < 1:
            not_run.append(m)
            left = 0.0
            continue
        left -= n_q * est
        qs, ts, qo = [], [], []
        for g in tqdm(grasps[:n_q], desc=f"{name}: Qhull-{m}", leave=False):
            r = qhull_quality(g, m)
            qs.append(r.q)
            ts.append(r.time_s)
            qo.append(qhull_quality(g, m, variant="outer").q)
        methods[f"qhull-{m}"] = _stats(qs, ts, q_ex)
        outer = _stats(qo, ts, q_ex)
        for key in ("t_mean_s", "t_sd_s", "t_median_s"):
            del outer[key]
        methods[f"qhull-{m}-outer"] = outer
    return not_run


def _speed_vs_qhull8(methods: dict[str, Any], t_ex: list[float]) -> dict[str, Any]:
    """Qhull-8's median time against the exact Q's on the grasps both ran (``{}``: no
    Qhull-8)."""
    if "qhull-8" not in methods:
        return {}
    k = methods["qhull-8"]["n"]
    return {
        "grasps": k,
        "exact_median_s": float(np.median(t_ex[:k])),
        "qhull8_median_s": methods["qhull-8"]["t_median_s"],
        "ratio_qhull8_over_exact": methods["qhull-8"]["t_median_s"] / float(np.median(t_ex[:k])),
    }


def _fmt(x: float) -> str:
    return f"{x:.3g}"


def render(result: dict[str, Any]) -> str:
    """The Markdown section ``## Grasp quality (Chapter 3)`` with the thesis' Tables 3.2-3.4."""
    lines = [
        "## Grasp quality (Chapter 3)",
        "",
        f"Ferrari-Canny Q, L-inf metric, mu = {result['mu']}, gamma = {result['gamma']}; Q in "
        f"{result['q_units']}. *exact*: certified bracket (rel. gap 1e-6), its midpoint; *cbf*: "
        "the thesis' continuous boundary formulation (Alg. 3.1), an upper bound on Q (erratum 1); "
        "*Qhull-m*: inscribed m-sided pyramids (the thesis' baseline), run on the first grasps "
        "only (its cost grows like (m+1)^N); *outer*: circumscribed pyramids. Relative error = "
        "(Q_method - Q_exact) / Q_exact per grasp (mean, and min..max). Thesis columns: "
        "Tables 3.2-3.4 (MATLAB, i5-5200U), whose Q values come from a different sample of "
        "grasps and a point-cloud centroid of their own. Exact times exclude the one-time load "
        "of the compiled kernel (quality.warm_up() before the first object).",
        "",
    ]
    for ob in result["objects"]:
        lines += _object_lines(ob)
    return "\n".join(lines)


def _object_lines(ob: dict[str, Any]) -> list[str]:
    """One object's table (every method beside the thesis' Tables 3.2-3.4) and its notes."""
    name = ob["object"]
    th = THESIS.get(name, {})
    lines = [
        f"### {name} ({ob['contact']} finger, {ob['n_contacts']} contacts; "
        f"{ob['source']}; thesis Table {_TABLE_OF.get(name, '?')})",
        "",
        "| method | n | Q min | Q max | time mean (s) | time sd (s) | rel. error vs exact "
        "| thesis Q min | thesis Q max | thesis time mean (s) | thesis sd (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for key, s in ob["methods"].items():
        lines.append(_method_row(key, s, th))
    return [*lines, "", "; ".join(_notes(ob)) + ".", ""]


def _method_row(key: str, s: dict[str, Any], th: dict[str, Any]) -> str:
    """A method's row: n, Q range, times, the error against the exact Q, and the thesis' row of
    the same method (``th``: the object's thesis table)."""
    label = {
        "exact": "exact (ours; compiled kernel, Qhull fallback)",
        "exact-qhull": "exact, Qhull engine (ours)",
        "cbf": "cbf (thesis' method, ours)",
    }.get(key, key)
    tkey = (
        "Proposed"
        if key == "cbf"
        else (
            f"Qhull-{key.split('-')[1]}"
            if key.startswith("qhull") and not key.endswith("outer")
            else ""
        )
    )
    t = th.get(tkey)
    err = (
        f"{s['rel_err_mean']:+.3g} ({s['rel_err_min']:+.3g}..{s['rel_err_max']:+.3g})"
        if "rel_err_mean" in s
        else "-"
    )
    tm = f"{s['t_mean_s']:.4g}" if "t_mean_s" in s else "-"
    tsd = f"{s['t_sd_s']:.3g}" if "t_sd_s" in s else "-"
    tcols = f"{_fmt(t[0])} | {_fmt(t[1])} | {t[2]:.4g} | {t[3]:.4g}" if t else "- | - | - | -"
    return (
        f"| {label} | {s['n']} | {_fmt(s['q_min'])} | {_fmt(s['q_max'])} | {tm} "
        f"| {tsd} | {err} | {tcols} |"
    )


def _notes(ob: dict[str, Any]) -> list[str]:
    """The notes under an object's table: exact statuses and times, the Qhull engine, the L1
    metric, Qhull-8's speed and the m not run."""
    ex = ob["methods"]["exact"]
    notes = [
        f"exact statuses: {ex.get('statuses')}; median exact time "
        f"{1e3 * ex['t_median_s']:.1f} ms; grasp sampling {ob['sampling_s']:.1f} s"
    ]
    qh = ob["methods"].get("exact-qhull")
    if qh:
        notes.append(
            f"engines {ex.get('engines')}; the Qhull engine on the same grasps: median "
            f"{1e3 * qh['t_median_s']:.1f} ms (x{qh['t_median_s'] / ex['t_median_s']:.1f} "
            f"the compiled kernel), brackets disjoint on {qh['disjoint_brackets']} grasps"
        )
    l1 = ob.get("l1")
    if l1:
        e1, q1 = l1["exact"], l1["exact-qhull"]
        notes.append(
            f"L1 metric (3.9, not in the thesis' tables), same grasps: exact median "
            f"{1e3 * e1['t_median_s']:.1f} ms (statuses {e1['statuses']}, engines "
            f"{e1['engines']}), the Qhull engine {1e3 * q1['t_median_s']:.1f} ms "
            f"(x{q1['t_median_s'] / e1['t_median_s']:.1f}), brackets disjoint on "
            f"{q1['disjoint_brackets']} grasps"
        )
    sp = ob.get("speed_vs_qhull8") or {}
    if sp:
        notes.append(
            f"on the {sp['grasps']} grasps run by both, Qhull-8 median "
            f"{sp['qhull8_median_s']:.3g} s vs exact "
            f"{1e3 * sp['exact_median_s']:.1f} ms "
            f"(x{sp['ratio_qhull8_over_exact']:.1f})"
        )
    if ob.get("qhull_m_not_run"):
        notes.append(
            f"Qhull-m not run for m = {ob['qhull_m_not_run']} (estimated cost over "
            f"the {ob['qhull_budget_s']:.0f} s budget per object); Qhull-m on at most "
            f"{ob['qhull_grasps']} grasps"
        )
    return notes
