"""Where a plan's time goes (``armhand bench profile``; issue 23 item 1).

Our planner (``plan_grasp``, method ``ours``, the planning benchmark's 20 s budget and seed, with
the approach motion) runs under :mod:`cProfile` on one problem per object of the planning
benchmark (:func:`planning.bench.problems`, the placement straight ahead), in this process, one
plan at a time, after the one-off loads. For each plan: its phases (``PlanResult.phases``), and,
over all the plans, the time inside each inner call of :data:`INNER_CALLS` (inclusive: an IK
solve's time holds its coal distances and QPs), with the number of calls and the time per call,
as a share of the total planning time; then the :data:`TOP` functions of most *own* time
(exclusive, any module, compiled ones by the profiler's name for them). Nothing here asserts a
timing; the profiler slows pure-Python code more than compiled code, so shares are indicative.

**The QP backends.** The level QPs of the plans' IK that need a QP solver (a row binds) are
recorded (runs of :data:`QP_RUN` consecutive ones, one run in :data:`QP_STRIDE`), then solved
again, in this process and without the profiler, by each backend of
:class:`armhand.ik.hierarchy.Hierarchy` on its own persistent objects in the plans' order
(ProxSuite warm-starts from the previous QP of the same level, as in the IK): time per QP,
their ratio, and how far apart the answers are.
"""

from __future__ import annotations

import cProfile
import pstats
import time
from typing import Any

from tqdm import tqdm

__all__ = ["run", "render", "INNER_CALLS", "TOP"]

#: label -> (path suffix of the module, function name): the inner calls measured inclusively.
INNER_CALLS: dict[str, tuple[str, str]] = {
    "IK solves (`solve_ik`)": ("armhand/ik/solve.py", "solve_ik"),
    "exact Q (`exact_quality`)": ("quality/exact.py", "exact_quality"),
    "true-surface verdict (`judge_grasp`)": ("planning/verdict.py", "judge_grasp"),
    "fingers closed on the object (`close_fingers`)": ("planning/closing.py", "close_fingers"),
    "approach motion (`plan_approach`)": ("planning/approach.py", "plan_approach"),
    "  of which OMPL RRT-Connect (`_rrt_connect`)": ("planning/approach.py", "_rrt_connect"),
    "object normals and completion (`complete_by_symmetry`)": (
        "armhand/core/objects/completion.py",
        "complete_by_symmetry",
    ),
}
#: Our packages (their files are shown from the package down).
_PACKAGES = ("armhand", "robots", "quality", "calib", "planning")
#: How many functions of most own time are listed.
TOP = 15
#: The backends' comparison keeps runs of this many consecutive binding QPs ...
QP_RUN = 100
#: ... one run in this many.
QP_STRIDE = 3


def _inner(stats: pstats.Stats) -> dict[str, dict[str, float]]:
    raw = stats.stats  # type: ignore[attr-defined]
    out: dict[str, dict[str, float]] = {}
    for label, (suffix, name) in INNER_CALLS.items():
        calls, cum = 0, 0.0
        for (path, _line, func), (_cc, nc, _tt, ct, _callers) in raw.items():
            if func == name and path.replace("\\", "/").endswith(suffix):
                calls += nc
                cum += ct
        out[label] = {"calls": calls, "time_s": cum}
    return out


def _top(stats: pstats.Stats) -> list[dict[str, Any]]:
    """The :data:`TOP` functions of most own time: ``{"function", "calls", "own_s"}``."""
    raw = stats.stats  # type: ignore[attr-defined]
    rows = []
    for (path, line, func), (_cc, nc, tt, _ct, _callers) in raw.items():
        where = path.replace("\\", "/")
        for root in ("/site-packages/", *(f"/{p}/" for p in _PACKAGES), "/python3."):
            if root in where:  # shorten to the package's own path
                keep = root.strip("/") + "/" if root.strip("/") in _PACKAGES else ""
                where = keep + where.split(root, 1)[1]
                if root == "/python3.":  # the standard library: drop the version's digits
                    where = where.split("/", 1)[-1]
                break
        label = func if path == "~" else f"{where}:{line} {func}"
        rows.append({"function": label, "calls": int(nc), "own_s": float(tt)})
    rows.sort(key=lambda r: -float(r["own_s"]))
    return rows[:TOP]


def run(quick: bool = False) -> dict[str, Any]:
    """Profile one plan per object (``quick``: the first two objects); JSON-serialisable."""
    import robots
    from armhand.core.objects.catalogue import resolve_object
    from planning.bench import OURS_BUDGET_S, POSITIONS, SEED, problems
    from planning.kernels import prepare_kernels
    from planning.planner import plan_grasp
    from quality.kernel import warm_up

    warm_up(verbose=False)
    prepare_kernels()  # the IK's compiled kernels too: a compile is no plan's time
    kb = robots.load("kuka_barrett")
    probs, note = problems(quick=False)
    straight = (float(POSITIONS[1][0]), float(POSITIONS[1][1]))  # the one straight ahead
    chosen = [p for p in probs if (p.x, p.y) == straight]
    if quick:
        chosen = chosen[:2]
    prof = cProfile.Profile()
    plans, total = [], 0.0
    with _QPRecorder() as recorder:
        for p in tqdm(chosen, desc="profiled plans", leave=False):
            obj = resolve_object(p.object).placed(p.x, p.y, p.yaw)
            t0 = time.perf_counter()
            prof.enable()
            res = plan_grasp(kb, obj, method="ours", seed=SEED, time_budget_s=OURS_BUDGET_S,
                             approach=True)  # fmt: skip
            prof.disable()
            wall = time.perf_counter() - t0
            total += wall
            plans.append({"object": p.object, "success": bool(res.success), "wall_s": wall,
                          "time_s": float(res.time_s),
                          "phases": {k: float(v) for k, v in res.phases.items()}})  # fmt: skip
    stats = pstats.Stats(prof)
    return {
        "objects_note": note,
        "placement": list(straight),
        "plans": plans,
        "total_s": total,
        "inner": _inner(stats),
        "top_own": _top(stats),
        "qp_backends": _compare_backends(recorder.calls),
    }


class _QPRecorder:
    """Records the level QPs :meth:`Hierarchy._solve_qp` gets while active whose limits bind
    (runs of :data:`QP_RUN`, one in :data:`QP_STRIDE`; a measurement hook of this benchmark:
    the method is wrapped, then restored; the test costs one solve of ``H`` per QP)."""

    def __enter__(self) -> _QPRecorder:
        import numpy as np

        from armhand.ik.hierarchy import Hierarchy, _violation

        self.calls: list[tuple[Any, ...]] = []
        self._orig = Hierarchy._solve_qp
        orig, calls = self._orig, self.calls

        def recording(h: Any, k: int, *args: Any) -> Any:
            H, g, C, l, u, lb, ub = args  # noqa: E741
            if _violation(C, l, u, lb, ub, np.linalg.solve(H, -g)) > 0:  # a row binds
                if (self.seen // QP_RUN) % QP_STRIDE == 0:
                    calls.append((k, *(None if a is None else a.copy() for a in args)))
                self.seen += 1
            return orig(h, k, *args)

        self.seen = 0
        Hierarchy._solve_qp = recording  # type: ignore[method-assign,assignment]
        return self

    def __exit__(self, *exc: object) -> None:
        from armhand.ik.hierarchy import Hierarchy

        Hierarchy._solve_qp = self._orig  # type: ignore[method-assign]


def _compare_backends(qps: list[tuple[Any, ...]]) -> dict[str, Any]:
    """Each backend on the recorded QPs, one persistent :class:`Hierarchy` each (its level
    objects warm-start in the plans' order): seconds per QP, statuses, and the largest
    difference of the two answers where both used their point."""
    import numpy as np

    from armhand.ik.hierarchy import Hierarchy

    out: dict[str, Any] = {"qps": len(qps)}
    answers: dict[str, list[Any]] = {}
    for backend in ("proxsuite", "active_set"):
        h = Hierarchy(
            int(qps[0][1].shape[0]) if qps else 1,
            damping=1e-4,
            eps_abs=1e-7,
            max_qp_iterations=200,
            max_qp_inner_iterations=100,
            backend=backend,
        )
        times, res = [], []
        for k, *args in tqdm(qps, desc=f"QPs by {backend}", leave=False):
            t0 = time.perf_counter()
            y, status, _ = h._solve_qp(k, *args)
            times.append(time.perf_counter() - t0)
            res.append((y, status))
        answers[backend] = res
        statuses: dict[str, int] = {}
        for _, st in res:
            statuses[st] = statuses.get(st, 0) + 1
        out[backend] = {"total_s": float(sum(times)), "median_ms": 1e3 * float(np.median(times))
                        if times else 0.0, "statuses": statuses}  # fmt: skip
    out.update(_agreement(qps, answers["active_set"], answers["proxsuite"]))
    return out


#: Two answers of one QP differ when they are farther apart than this (max norm).
DIFFER = 1e-6


def _agreement(
    qps: list[tuple[Any, ...]], act: list[Any], prox: list[Any]
) -> dict[str, Any]:  # fmt: skip
    """How far apart the two backends' answers are where both used their point; where they
    differ (:data:`DIFFER`), which one is the better feasible point (the QPs are strictly
    convex: the optimum is unique, so a feasible point of lower objective proves the other
    one is not optimal)."""
    import numpy as np

    from armhand.ik.hierarchy import FEASIBILITY_TOL, USED, _violation

    diffs, better = [], {"active_set": 0, "proxsuite": 0, "same": 0}
    for (_, H, g, C, l, u, lb, ub), (ya, sa), (yp, sp) in zip(qps, act, prox):  # noqa: E741
        if sa not in USED or sp not in USED:
            continue
        d = float(np.max(np.abs(ya - yp)))
        diffs.append(d)
        if d <= DIFFER:
            continue
        fa, fp = (float(0.5 * y @ H @ y + g @ y) for y in (ya, yp))
        ok_a = _violation(C, l, u, lb, ub, ya) <= FEASIBILITY_TOL
        ok_p = _violation(C, l, u, lb, ub, yp) <= FEASIBILITY_TOL
        tie = 1e-9 * max(1.0, abs(fa), abs(fp))  # (a row met to 1e-9 moves f by ~1e-10)
        key = ("active_set" if ok_a and (fa < fp - tie or not ok_p) else
               "proxsuite" if ok_p and (fp < fa - tie or not ok_a) else "same")  # fmt: skip
        better[key] += 1
    diffs.sort()
    return {
        "both_used": len(diffs),
        "max_diff": diffs[-1] if diffs else 0.0,
        "median_diff": diffs[len(diffs) // 2] if diffs else 0.0,
        "differ": sum(d > DIFFER for d in diffs),
        "better": better,
    }


def render(result: dict[str, Any]) -> str:
    """The Markdown section ``## Where a plan's time goes``."""
    total = result["total_s"]
    n = len(result["plans"])
    ok = sum(p["success"] for p in result["plans"])
    L = [
        "## Where a plan's time goes (issue 23 item 1)",
        "",
        f"Our planner under cProfile on {n} problems (one per object of the planning benchmark, "
        f"at x, y = {result['placement'][0]}, {result['placement'][1]} m; {ok} planned; "
        f"{total:.1f} s in all, profiler included). Inclusive time of each inner call (an IK "
        "solve's holds its coal distances and QPs); below, the functions of most own time. The "
        "profiler inflates pure-Python time more than compiled time.",
        "",
        "| inner call | calls | time s | share | ms per call |",
        "|---|---|---|---|---|",
    ]
    for label, v in result["inner"].items():
        per = f"{1e3 * v['time_s'] / v['calls']:.2f}" if v["calls"] else "-"
        share = v["time_s"] / total if total else float("nan")
        L.append(f"| {label} | {v['calls']} | {v['time_s']:.2f} | {share:.0%} | {per} |")
    L += ["", "| function (own time) | calls | own s | share |", "|---|---|---|---|"]
    for r in result.get("top_own", []):
        name = r["function"].replace("|", "/")
        L.append(f"| `{name}` | {r['calls']} | {r['own_s']:.2f} | {r['own_s'] / total:.0%} |")
    phases: dict[str, float] = {}
    for p in result["plans"]:
        for k, t in p["phases"].items():
            phases[k] = phases.get(k, 0.0) + t
    L += [
        "",
        "Phases summed over the plans (`PlanResult.phases`, s): "
        + ", ".join(f"{k} {t:.2f}" for k, t in sorted(phases.items(), key=lambda kv: -kv[1])),
        "",
        "| object | planned | wall s |",
        "|---|---|---|",
    ]
    L += [f"| {p['object']} | {p['success']} | {p['wall_s']:.2f} |" for p in result["plans"]]
    L += _backend_lines(result.get("qp_backends"))
    return "\n".join(L) + "\n"


def _backend_lines(b: dict[str, Any] | None) -> list[str]:
    """The QP backends' comparison (module docstring), as Markdown lines."""
    if not b or not b.get("qps"):
        return []
    a, p = b["active_set"], b["proxsuite"]
    ratio = p["total_s"] / a["total_s"] if a["total_s"] > 0 else float("nan")
    return [
        "",
        f"The level QPs whose limits bind, recorded in these plans ({b['qps']}), solved again "
        "by each backend of `armhand.ik.hierarchy.Hierarchy`, in this process, no profiler "
        f"(`QPSettings.qp_backend`): the compiled dual active set is x{ratio:.1f} faster than "
        "ProxSuite's path. Answers where both used their point "
        f"({b['both_used']}): largest difference {b['max_diff']:.1e}, median "
        f"{b['median_diff']:.1e} (ProxSuite at the IK's `qp_eps` 1e-7); "
        f"{b.get('differ', 0)} differ by more than {DIFFER:g}; there the feasible point (rows "
        "met to 1e-7) of lower objective, which proves the other is not the optimum of the "
        f"strictly convex QP, is the active set's {b.get('better', {}).get('active_set', 0)} "
        f"times, ProxSuite's path's {b.get('better', {}).get('proxsuite', 0)} times; the "
        f"objectives are equal to 1e-9 (relative) {b.get('better', {}).get('same', 0)} times.",
        "",
        "| backend | total s | median ms per QP | statuses |",
        "|---|---|---|---|",
        *(
            f"| {name} | {v['total_s']:.3f} | {v['median_ms']:.3f} | "
            + ", ".join(f"{k} {n}" for k, n in sorted(v["statuses"].items()))
            + " |"
            for name, v in (("active_set (default)", a), ("proxsuite", p))
        ),
    ]
