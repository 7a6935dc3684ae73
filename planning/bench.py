r"""The Chapter-5 benchmark of the grasp planners (``armhand bench plan``, issue 12 item 8): ours,
the thesis' pipeline and its brute force on the same objects and table placements, beside
Tables 5.3-5.4.

Protocol:

1. **Problems** (:func:`problems`): KUKA-Barrett; the thesis' four objects (the built-ins
   ``apple``, ``speaker``, ``bottle``, ``cup``; group ``thesis4``) and the 16 YCB scans of the
   shared data (``<shared>/data/objects/ycb/*.ply``, group ``ycb``), or, when no shared data is
   found, the built-ins ``can``, ``box``, ``sphere``, ``mug`` in their place (group
   ``standin``; the result's ``objects_note`` says so); each resting upright on the table at the
   five placements :data:`POSITIONS` (yaw 0), every problem from ``robot.q_home`` with seed
   :data:`SEED`.
2. **Methods** (:data:`METHODS`, :func:`methods`), through :func:`planning.planner.plan_grasp`:
   ``ours`` (time budget 20 s, with the approach motion), ``thesis`` (Alg. 5.1-5.5, capped at
   60 s; the thesis has no cap) on every problem, ``ours (point contacts)`` (ours with the
   thesis' point contacts, no approach, 20 s: the ablation of the pad contacts) on every
   object at the first placement, and ``brute`` (Alg. 5.6, capped at 60 s; the thesis' runs
   took 5,757-86,201 s) on the thesis' four objects at the first placement only. ``quick``:
   two objects at one placement, every budget 10 s (a smoke run; its figures are not the
   benchmark's).
3. **Success** is each planner's own (:class:`planning.result.PlanResult`): ours needs the IK's
   5 mm / 5 deg (rolling pad contacts: each pad within 5 mm of its contact, its axis within
   the pad cone + 5 deg; the point-contact ablation: the tip points themselves), ``Q >= t_Q``
   and the coal re-check; the thesis' pipeline and the brute force
   are recorded twice, strictly (``success``: accepted by (5.3) **and** within 5 mm / 5 deg)
   and as the thesis counts (``accepted_53``: accepted by (5.3) alone, i.e. ``success`` or the
   status ``local_minimum`` these planners give an imprecise acceptance). Neither checks
   collisions; their returned configuration is checked by coal afterwards
   (``collision_free``).
4. **Figures** (:func:`figures`) per method, over all its problems and per object group:
   success rate (and the (5.3)-only rate), median / p95 time over **all** problems (a failure
   is charged its time) and over the successes, mean time of the successes (as Tables 5.3-5.4
   report it), median ``Q_unscaled`` of the successes, the rejections per test summed over the
   problems, the collision-free share of the successes (and of the (5.3) acceptances), the
   approach's success share of the successes that planned one; per object: successes and mean
   success time (the tables' shape). ``speed_ratio``: ``brute / ours`` time per problem both
   ran; where the brute force hit its cap the ratio is a **lower bound** (flagged).

The result (``plan.json``) holds :data:`JSON_KEYS`; ``methods`` maps each label to
:data:`METHOD_KEYS`, whose ``per_problem`` holds one record per problem (:data:`RECORD_KEYS`)
from which every figure can be recomputed. Work is shipped in batches of :data:`BATCH`
problems of one method to a process pool (``workers``, default: every core) or, with
``scheduler``, to a Dask distributed cluster at that address (``pip install armhand[scale]``);
each worker loads the exact Q's kernel (:func:`quality.kernel.warm_up`) and the robot before
its first timed plan. Times are each plan's own clock (``PlanResult.time_s``), measured in the
worker that ran it. Progress: a tqdm bar on stderr (on a terminal).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from armhand.core.batches import records_by_label, run_with_progress
from armhand.core.errors import InputError
from armhand.core.status import MAX_TIME

__all__ = [
    "ROBOT",
    "SEED",
    "POSITIONS",
    "THESIS_OBJECTS",
    "STANDIN_OBJECTS",
    "THESIS",
    "JSON_KEYS",
    "METHOD_KEYS",
    "FIGURE_KEYS",
    "RECORD_KEYS",
    "Problem",
    "PlanSpec",
    "METHODS",
    "methods",
    "problems",
    "plan_batch",
    "figures",
    "measure",
    "run",
    "render",
]

ROBOT = "kuka_barrett"
SEED = 0
#: table placements (x, y) in the KUKA's base frame (m), yaw 0
POSITIONS: tuple[tuple[float, float], ...] = (
    (0.55, -0.15), (0.6, 0.0), (0.55, 0.15), (0.65, -0.1), (0.65, 0.1),
)  # fmt: skip
#: the thesis' four objects (Fig. 5.7), as built-ins
THESIS_OBJECTS = ("apple", "speaker", "bottle", "cup")
#: built-ins standing in for the YCB scans when no shared data is found
STANDIN_OBJECTS = ("can", "box", "sphere", "mug")
#: time budgets (s): ours, the thesis' pipeline, the brute force; ``quick``: every one
OURS_BUDGET_S, THESIS_BUDGET_S, BRUTE_BUDGET_S, QUICK_BUDGET_S = 20.0, 60.0, 60.0, 10.0
#: problems per shipped batch
BATCH = 2

#: Tables 5.3-5.4 (MATLAB r2019b, i5-5200U): object -> method -> (successes of 5, mean time of
#: the successes in s).
THESIS: dict[str, dict[str, tuple[int, float]]] = {
    "apple": {"thesis": (5, 156.26), "brute": (5, 28652.12)},
    "speaker": {"thesis": (4, 148.46), "brute": (5, 5757.03)},
    "bottle": {"thesis": (5, 839.86), "brute": (5, 40409.41)},
    "cup": {"thesis": (5, 255.74), "brute": (3, 86201.61)},
}

#: top-level keys of the result
JSON_KEYS = ("robot", "seed", "positions", "objects", "object_groups", "objects_note",
             "n_problems", "executor", "workers", "methods", "speed_ratio")  # fmt: skip
#: keys of each method's entry
METHOD_KEYS = ("method", "time_budget_s", "approach", "note", "figures", "groups",
               "per_object", "per_problem")  # fmt: skip
#: keys of one set of figures (:func:`figures`)
FIGURE_KEYS = ("n", "success_rate", "accepted_53_rate", "time_median_s", "time_p95_s",
               "time_max_s", "solved_time_median_s", "solved_time_p95_s", "solved_time_mean_s",
               "q_unscaled_median", "rejections", "collision_free_rate",
               "accepted_53_collision_free_rate", "approach_success_rate", "statuses",
               "examined_total", "solved_grasp_time_median_s",
               "solved_grasp_under_1s_rate")  # fmt: skip
#: keys of one per-problem record
RECORD_KEYS = ("index", "object", "group", "x", "y", "yaw", "success", "accepted_53", "status",
               "reason", "time_s", "q_unscaled", "q_scaled", "rejections", "candidates",
               "phases", "iterations", "collision_free", "min_distances", "approach_success",
               "examined")  # fmt: skip


@dataclass(frozen=True)
class Problem:
    """One planning problem: ``object`` (a :func:`armhand.core.objects.resolve_object` name) of
    ``group`` upright on the table at ``(x, y)`` turned by ``yaw`` (rad)."""

    index: int
    object: str
    group: str
    x: float
    y: float
    yaw: float = 0.0


@dataclass(frozen=True)
class PlanSpec:
    """A benchmarked planner: its label, the :func:`planning.planner.plan_grasp` method, the
    time budget (s), whether the approach is planned, which problems it runs (``"all"``;
    ``"first"``: every object at the first placement; ``"thesis4_first"``: the thesis' objects
    at the first placement) and, for ours, whether it uses the thesis' point contacts instead
    of the pads' rolling contacts (``PlannerSettings.pad_cone = None``: the ablation)."""

    label: str
    method: str
    time_budget_s: float
    approach: bool = False
    problems: str = "all"
    note: str = ""
    point_contacts: bool = False


def methods(quick: bool = False) -> tuple[PlanSpec, ...]:
    """The compared planners, in table order (module docstring, step 2)."""
    b_ours, b_thesis, b_brute = (
        (QUICK_BUDGET_S,) * 3 if quick else (OURS_BUDGET_S, THESIS_BUDGET_S, BRUTE_BUDGET_S)
    )
    return (
        PlanSpec("ours", "ours", b_ours, True, "all",
                 "ours: qp IK with collision constraints, exact Q, coal re-check, approach"),
        PlanSpec("ours (point contacts)", "ours", b_ours, False, "first",
                 "ours with the thesis' point contacts (the ablation of the pad contacts), no "
                 "approach", point_contacts=True),
        PlanSpec("thesis", "thesis", b_thesis, False, "all",
                 "the thesis' pipeline, Alg. 5.1-5.5 (no collision checks inside)"),
        PlanSpec("brute", "brute", b_brute, False, "thesis4_first",
                 "brute force, Alg. 5.6 (no collision checks inside), capped"),
    )  # fmt: skip


#: The default run's planners.
METHODS: tuple[PlanSpec, ...] = methods()


def _objects(shared: str | None = None) -> tuple[list[tuple[str, str]], str]:
    """``[(name, group), ...]`` and the note on where the second group came from."""
    from armhand.core.objects.catalogue import YCB_PREFIX, ycb_dir

    folder = ycb_dir(shared)
    scans = sorted(p.stem for p in folder.glob("*.ply")) if folder.is_dir() else []
    objs = [(name, "thesis4") for name in THESIS_OBJECTS]
    if scans:
        objs += [(f"{YCB_PREFIX}{stem}", "ycb") for stem in scans]
        return objs, f"{len(scans)} YCB scans of the shared data (data/objects/ycb)"
    objs += [(name, "standin") for name in STANDIN_OBJECTS]
    note = (
        "no YCB scans in the shared data (set ARMHAND_SHARED); the built-ins "
        f"{', '.join(STANDIN_OBJECTS)} stand in for them"
    )
    return objs, note


def problems(quick: bool = False, shared: str | None = None) -> tuple[list[Problem], str]:
    """The problems (module docstring, step 1) and the objects' note; ``quick``: the first
    object of each group at the second placement (the one straight ahead)."""
    objs, note = _objects(shared)
    if quick:
        firsts: dict[str, str] = {}
        for name, group in objs:
            firsts.setdefault(group, name)
        objs = [(name, group) for group, name in firsts.items()]
        positions: Sequence[tuple[float, float]] = POSITIONS[1:2]
    else:
        positions = POSITIONS
    out = [
        Problem(0, name, group, float(x), float(y)) for name, group in objs for x, y in positions
    ]
    return [Problem(k, p.object, p.group, p.x, p.y, p.yaw) for k, p in enumerate(out)], note


def _runs(spec: PlanSpec, probs: Sequence[Problem]) -> list[Problem]:
    """The problems ``spec`` runs (:class:`PlanSpec`)."""
    if spec.problems == "all":
        return list(probs)
    if spec.problems == "first":
        first = (probs[0].x, probs[0].y) if probs else None
        return [p for p in probs if (p.x, p.y) == first]
    ours = [p for p in probs if p.group == "thesis4"]
    first = (ours[0].x, ours[0].y) if ours else None
    return [p for p in ours if (p.x, p.y) == first]


# ------------------------------------------------------------------------------------- workers
_ROBOT_CACHE: dict[str, Any] = {}


def _robot(name: str) -> Any:
    if name not in _ROBOT_CACHE:
        import robots

        _ROBOT_CACHE[name] = robots.load(name)
    return _ROBOT_CACHE[name]


Batch = tuple[str, PlanSpec, list[Problem], str | None]


def _record(p: Problem, spec: PlanSpec, res: Any) -> dict[str, Any]:
    """The per-problem record (:data:`RECORD_KEYS`) of one :class:`PlanResult`."""
    from armhand.core.status import LOCAL_MINIMUM

    approach = res.approach
    return {
        "index": p.index,
        "object": p.object,
        "group": p.group,
        "x": p.x,
        "y": p.y,
        "yaw": p.yaw,
        "success": bool(res.success),
        # the thesis' own count: accepted by (5.3), precise or not (planning.thesis)
        "accepted_53": bool(res.success) or (spec.method != "ours" and res.status == LOCAL_MINIMUM),
        "status": res.status,
        "reason": res.reason,
        "time_s": float(res.time_s),
        "q_unscaled": None if res.q_unscaled is None else float(res.q_unscaled),
        "q_scaled": None if res.q_scaled is None else float(res.q_scaled),
        "rejections": {k: int(v) for k, v in res.rejections.items()},
        "candidates": {k: int(v) for k, v in res.candidates.items()},
        "phases": {k: float(v) for k, v in res.phases.items()},
        "iterations": int(res.iterations),
        "collision_free": bool(res.collision_free),
        "min_distances": {k: float(v) for k, v in res.min_distances.items()},
        "approach_success": None if approach is None else bool(approach.success),
        "examined": int(res.candidates["examined"]) if "examined" in res.candidates else None,
    }


def plan_batch(batch: Batch) -> list[dict[str, Any]]:
    """Plan one batch ``(robot name, spec, problems, shared dir)`` in this process, after the
    one-off loads (the compiled kernels, the robot); one record per problem."""
    from armhand.core.objects.catalogue import resolve_object
    from planning.kernels import prepare_kernels
    from planning.planner import PlannerSettings, plan_grasp

    robot_name, spec, items, shared = batch
    prepare_kernels()
    robot = _robot(robot_name)
    out = []
    for p in items:
        obj = resolve_object(p.object, shared).placed(p.x, p.y, p.yaw)
        settings = PlannerSettings(pad_cone=None) if spec.point_contacts else None
        res = plan_grasp(robot, obj, method=spec.method, seed=SEED,
                         time_budget_s=spec.time_budget_s, approach=spec.approach,
                         settings=settings)  # fmt: skip
        out.append(_record(p, spec, res))
    return out


def _batches(
    specs: Sequence[PlanSpec], probs: Sequence[Problem], size: int, shared: str | None
) -> list[Batch]:
    """Batches of one method each, interleaved across methods (slow and fast ones share the
    workers evenly)."""
    chunks = {
        s.label: [_runs(s, probs)[k : k + size] for k in range(0, len(_runs(s, probs)), size)]
        for s in specs
    }
    out: list[Batch] = []
    for k in range(max((len(c) for c in chunks.values()), default=0)):
        for s in specs:
            if k < len(chunks[s.label]):
                out.append((ROBOT, s, chunks[s.label][k], shared))
    return out


# ------------------------------------------------------------------------------------- figures
def _nan_stat(fn: Callable[[Any], Any], x: Sequence[float]) -> float:
    return float(fn(np.asarray(x, dtype=float))) if len(x) else float("nan")


def _rate(flags: Sequence[bool]) -> float:
    return float(np.mean(np.asarray(flags, dtype=bool))) if len(flags) else float("nan")


def _to_grasp(record: dict[str, Any]) -> float:
    """A record's time to its grasp: its time less its approach motion's phase (FRoGGeR's
    < 1 s is a grasp's, and the brute force plans no approach)."""
    return float(record["time_s"] - (record["phases"] or {}).get("approach", 0.0))


def figures(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The figures (:data:`FIGURE_KEYS`) of per-problem records (module docstring, step 4).

    Percentiles are numpy's linear interpolation; rates over no cases are NaN.
    """
    times = [r["time_s"] for r in records]
    ok = [r for r in records if r["success"]]
    acc = [r for r in records if r["accepted_53"]]
    solved = [r["time_s"] for r in ok]
    to_grasp = [_to_grasp(r) for r in ok]
    rej: dict[str, int] = {}
    for r in records:
        for k, v in r["rejections"].items():
            rej[k] = rej.get(k, 0) + int(v)
    statuses: dict[str, int] = {}
    for r in records:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    approached = [r["approach_success"] for r in ok if r["approach_success"] is not None]
    examined = [r["examined"] for r in records if r["examined"] is not None]
    return {
        "n": len(records),
        "success_rate": _rate([r["success"] for r in records]),
        "accepted_53_rate": _rate([r["accepted_53"] for r in records]),
        "time_median_s": _nan_stat(np.median, times),
        "time_p95_s": _nan_stat(lambda a: np.percentile(a, 95), times),
        "time_max_s": _nan_stat(np.max, times),
        "solved_time_median_s": _nan_stat(np.median, solved),
        "solved_time_p95_s": _nan_stat(lambda a: np.percentile(a, 95), solved),
        "solved_time_mean_s": _nan_stat(np.mean, solved),
        "q_unscaled_median": _nan_stat(
            np.median, [r["q_unscaled"] for r in ok if r["q_unscaled"] is not None]
        ),
        "rejections": dict(sorted(rej.items())),
        "collision_free_rate": _rate([r["collision_free"] for r in ok]),
        "accepted_53_collision_free_rate": _rate([r["collision_free"] for r in acc]),
        "approach_success_rate": _rate(approached),
        "statuses": statuses,
        "examined_total": int(sum(examined)) if examined else None,
        "solved_grasp_time_median_s": _nan_stat(np.median, to_grasp),
        "solved_grasp_under_1s_rate": _rate([t < 1.0 for t in to_grasp]),
    }


def _per_object(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Per object: problems, successes, (5.3) acceptances, mean time of the successes."""
    out: dict[str, Any] = {}
    for name in dict.fromkeys(r["object"] for r in records):
        rs = [r for r in records if r["object"] == name]
        solved = [r["time_s"] for r in rs if r["success"]]
        out[name] = {
            "n": len(rs),
            "successes": sum(r["success"] for r in rs),
            "accepted_53": sum(r["accepted_53"] for r in rs),
            "solved_time_mean_s": _nan_stat(np.mean, solved),
            "examined": [r["examined"] for r in rs] if rs[0]["examined"] is not None else None,
        }
    return out


def _speed_ratio(per: dict[str, list[dict[str, Any]]], fast: str, slow: str) -> dict[str, Any]:
    """``slow / fast`` time per problem both ran; a capped (unsuccessful) slow run gives a
    lower bound. ``grasp_*``: the same with ``fast``'s time to its grasp (its approach
    motion's time taken out: the brute force plans none), the like-for-like comparison."""
    empty: dict[str, Any] = {"of": f"{slow}/{fast}", "problems": [], "ratios": [],
                             "lower_bound": [], "median": float("nan"), "min": float("nan"),
                             "grasp_ratios": [], "grasp_median": float("nan"),
                             "grasp_min": float("nan")}  # fmt: skip
    if fast not in per or slow not in per:
        return empty
    by_index = {r["index"]: r for r in per[fast]}
    idx, ratios, grasp, bound = [], [], [], []
    for r in per[slow]:
        f = by_index.get(r["index"])
        if f is None:
            continue
        idx.append(r["index"])
        ratios.append(r["time_s"] / max(f["time_s"], 1e-9))
        grasp.append(r["time_s"] / max(_to_grasp(f), 1e-9))
        bound.append(not r["success"] and r["status"] == MAX_TIME)
    return {
        **empty,
        "problems": idx,
        "ratios": ratios,
        "lower_bound": bound,
        "median": _nan_stat(np.median, ratios),
        "min": _nan_stat(np.min, ratios),
        "grasp_ratios": grasp,
        "grasp_median": _nan_stat(np.median, grasp),
        "grasp_min": _nan_stat(np.min, grasp),
    }


def measure(
    quick: bool = False,
    specs: Sequence[PlanSpec] | None = None,
    probs: Sequence[Problem] | None = None,
    scheduler: Any = None,
    workers: int | None = None,
    batch: int = BATCH,
    shared: str | None = None,
) -> dict[str, Any]:
    """Run the protocol (module docstring) and return the figures and per-problem records.

    Args:
        quick: the smoke run's problems and budgets (:func:`problems`, :func:`methods`).
        specs: the planners (default :func:`methods` of ``quick``).
        probs: the problems (default :func:`problems` of ``quick``).
        scheduler: a Dask scheduler address (or a ``distributed.Client``); ``None``: a local
            process pool of ``workers`` processes.
        workers: processes of the local pool (default: one per core).
        batch: problems per shipped task.
        shared: the shared data folder (default :func:`armhand.core.objects.shared_dir`).
    """
    if workers is not None and int(workers) < 1:
        raise InputError("--workers", f"expected at least 1, got {workers}")
    if int(batch) < 1:
        raise InputError("batch", f"expected at least 1, got {batch}")
    specs = list(methods(quick) if specs is None else specs)
    default_probs, note = problems(quick, shared)
    probs = list(default_probs if probs is None else probs)
    batches = _batches(specs, probs, int(batch), shared)
    total = sum(len(b[2]) for b in batches)
    raw = run_with_progress(plan_batch, batches, total, "bench plan", "plan", workers, scheduler)
    per = records_by_label(specs, batches, raw)
    groups = list(dict.fromkeys(p.group for p in probs))
    out_methods: dict[str, Any] = {}
    for spec in specs:
        recs = per[spec.label]
        out_methods[spec.label] = {
            "method": spec.method,
            "time_budget_s": spec.time_budget_s,
            "approach": spec.approach,
            "note": spec.note,
            "figures": figures(recs),
            "groups": {
                g: figures([r for r in recs if r["group"] == g])
                for g in groups
                if any(r["group"] == g for r in recs)
            },
            "per_object": _per_object(recs),
            "per_problem": recs,
        }
    return {
        "robot": ROBOT,
        "seed": SEED,
        "positions": [list(p) for p in dict.fromkeys((p.x, p.y) for p in probs)],
        "objects": list(dict.fromkeys(p.object for p in probs)),
        "object_groups": {
            g: list(dict.fromkeys(p.object for p in probs if p.group == g)) for g in groups
        },  # fmt: skip
        "objects_note": note,
        "n_problems": len(probs),
        "executor": "dask" if scheduler is not None else "process_pool",
        "workers": workers,
        "methods": out_methods,
        "speed_ratio": _speed_ratio(per, "ours", "brute"),
    }


def run(
    quick: bool = False, scheduler: str | None = None, workers: int | None = None
) -> dict[str, Any]:
    """``armhand bench plan``: :func:`measure` (``quick``: the smoke run, module docstring)."""
    return measure(quick, scheduler=scheduler, workers=workers)


# ------------------------------------------------------------------------------------ markdown
def _pct(x: float) -> str:
    return "-" if x != x else f"{100 * x:.0f}"


def _s(x: float) -> str:
    return "-" if x != x else (f"{x:.2f}" if x < 10 else f"{x:.0f}")


def _row(label: str, f: dict[str, Any]) -> str:
    q = f["q_unscaled_median"]
    rej = ", ".join(f"{k} {v}" for k, v in f["rejections"].items()) or "-"
    return (
        f"| {label} | {f['n']} | {_pct(f['success_rate'])} | {_pct(f['accepted_53_rate'])} | "
        f"{_s(f['time_median_s'])} | {_s(f['time_p95_s'])} | {_s(f['solved_time_median_s'])} | "
        f"{_s(f['solved_time_p95_s'])} | {_s(f['solved_grasp_time_median_s'])} | "
        f"{_pct(f['solved_grasp_under_1s_rate'])} | {'-' if q != q else f'{q:.3g}'} | "
        f"{_pct(f['collision_free_rate'])} | {_pct(f['accepted_53_collision_free_rate'])} | "
        f"{_pct(f['approach_success_rate'])} | {rej} |"
    )


def render(result: dict[str, Any]) -> str:
    """Markdown section: our figures per planner and object group, per object beside Tables
    5.3-5.4, and the speed ratio."""
    lines = _figures_lines(result)
    lines += _per_object_lines(result)
    lines += _speed_ratio_lines(result)
    return "\n".join(lines) + "\n"


def _figures_lines(result: dict[str, Any]) -> list[str]:
    """The setup, and the figures of each planner (over all its problems and per object
    group)."""
    ms = result["methods"]
    lines = [
        "## Grasp planning on a table (Chapter 5; Tables 5.3-5.4)",
        "",
        f"KUKA-Barrett from q_home, {len(result['objects'])} objects "
        f"({'; '.join(f'{g}: {len(v)}' for g, v in result['object_groups'].items())}; "
        f"{result['objects_note']}) at {len(result['positions'])} table placement(s) "
        f"{', '.join(f'({x:g}, {y:g})' for x, y in result['positions'])} m, yaw 0 = "
        f"{result['n_problems']} problems, seed {result['seed']}. "
        + "; ".join(
            f"{k}: {m['time_budget_s']:g} s budget, {m['figures']['n']} problems"
            + (", with the approach" if m["approach"] else "")
            for k, m in ms.items()
        )
        + ". Success is each planner's own (ours: rolling pad contacts, each fingertip pad "
        "within 5 mm of its contact and its axis within the 30 deg pad cone + 5 deg, Q >= t_Q "
        "and the coal re-check; ours (point contacts): the same with the tip points within "
        "5 mm / 5 deg, as the thesis; the thesis' and the brute force: accepted by (5.3) within"
        " 5 mm / 5 deg); "
        '"(5.3) %" counts as the thesis does, Q_scaled >= t_Q alone. Times over **all** '
        "problems (a failure is charged its time, at most its budget) and over the successes; "
        '"to the grasp": a success\'s time less its approach motion (the grasp and its '
        "configuration alone, what FRoGGeR's published < 1 s measures). "
        "Collision-free: the share of the successes (of the (5.3) acceptances) whose "
        "configuration passes the coal check (no penetration beyond 1 mm, nothing below the "
        "table, no self-collision); the thesis' two planners check no collisions. Work ran on "
        f"a {result['executor'].replace('_', ' ')}.",
        "",
        "| planner | problems | success % | (5.3) % | median s | p95 s | solved: median s | "
        "solved: p95 s | solved: to the grasp, median s | solved: grasp < 1 s % | "
        "solved: median Q | collision-free % | (5.3): collision-free % | "
        "approach % | rejections (summed) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, m in ms.items():
        lines.append(_row(label, m["figures"]))
        for g, f in m["groups"].items():
            lines.append(_row(f"{label}: {g}", f))
    return lines


def _cell(ms: dict[str, Any], label: str, name: str) -> str:
    """Planner ``label``'s successes / problems (the thesis' planners: its (5.3) acceptances too)
    on object ``name``, and the successes' mean time (s)."""
    o = ms.get(label, {}).get("per_object", {}).get(name)
    if o is None:
        return "-"
    acc = f" ({o['accepted_53']})" if not label.startswith("ours") else ""
    return f"{o['successes']}/{o['n']}{acc}, {_s(o['solved_time_mean_s'])}"


def _per_object_lines(result: dict[str, Any]) -> list[str]:
    """Per object: each planner beside the thesis' Tables 5.3-5.4."""
    ms = result["methods"]
    lines = [
        "",
        "Per object, beside Tables 5.3-5.4 (MATLAB r2019b, i5-5200U; 5 runs per object; "
        "thesis 148-840 s per object, brute force 5,757-86,201 s; success 4/5-5/5; no "
        "collision checks): successes / problems (in brackets: (5.3) acceptances) and the mean "
        "time of the successes (s).",
        "",
        "| object | ours | ours (point contacts) | thesis (ours) | Table 5.3 | brute (ours) | "
        "brute: grasps examined | Table 5.4 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name in result["objects"]:
        th = THESIS.get(name, {})
        b = ms.get("brute", {}).get("per_object", {}).get(name)
        examined = ", ".join(str(e) for e in b["examined"]) if b and b["examined"] else "-"
        t53 = f"{th['thesis'][0]}/5, {th['thesis'][1]:.2f}" if th else "-"
        t54 = f"{th['brute'][0]}/5, {th['brute'][1]:.2f}" if th else "-"
        lines.append(
            f"| {name} | {_cell(ms, 'ours', name)} | "
            f"{_cell(ms, 'ours (point contacts)', name)} | {_cell(ms, 'thesis', name)} | {t53} | "
            f"{_cell(ms, 'brute', name)} | {examined} | {t54} |"
        )
    return lines


def _speed_ratio_lines(result: dict[str, Any]) -> list[str]:
    """The speed ratio brute / ours on the problems both ran (none where none)."""
    ms = result["methods"]
    sr = result["speed_ratio"]
    if not sr["ratios"]:
        return []
    n_b = sum(sr["lower_bound"])
    return [
        "",
        f"Speed ratio brute / ours on the {len(sr['ratios'])} problems both ran: median "
        f"{sr['median']:.1f}x, smallest {sr['min']:.1f}x with our approach motion in our "
        "time; to the grasp alone, like for like (the brute force plans no approach): "
        f"median {sr.get('grasp_median', float('nan')):.1f}x, smallest "
        f"{sr.get('grasp_min', float('nan')):.1f}x"
        + (
            f" ({n_b} of them lower bounds: the brute force hit its "
            f"{ms['brute']['time_budget_s']:g} s cap without a grasp)"
            if n_b
            else ""
        )
        + ".",
    ]
