"""The Table 4.2 benchmark of the arm-hand IK (``armhand bench ik``): every method on the same
forward-kinematics targets of KUKA-Barrett.

Protocol (Section 4.7, steps 1-6, at a size that fits this machine):

1. the fixed start ``q_home`` (Fig. 4.4(a)) for every solve's first attempt;
2. ``HANDS`` = 12 hand configurations. The thesis used the hand shapes of 12 grasps
   (Fig. 4.8), which it shows only as pictures; here they are seeded Barrett closing grasps
   (:func:`armhand.ik.thesis.thesis_hand_configurations`: one spread, one proximal angle shared
   by the fingers, the distal following it, kept when force closure), the same 12 for every
   size. (Hands drawn uniformly within the limits break the thesis' palm estimate (4.13)-(4.14):
   its median error is 47 degrees there, and IK-TFCC and HIK-ArmHand then fail almost always);
3. per hand configuration, ``arms`` arm configurations uniform within the arm's limits, from the
   generator ``default_rng([SEED, h])`` of hand ``h`` (so a smaller run's targets are a prefix of
   a larger run's, per hand); the thesis: 10,000 per hand;
4. targets by forward kinematics (reachable and within the limits; no table, no object);
5. each method solves every target: 5 mm / 3 degrees;
6. per method: success rate, mean / median / p95 time over **all** solves (a failure is
   charged its time), and, as Table 4.2 reports them, mean time and iterations over the solved
   cases; statuses; whether the solved ``q`` lie within the joint limits (the thesis' solvers
   ignore them).

Methods (:data:`METHODS`): ``qp`` with random restarts (its defaults: 1 s, 50 restarts) and
from the fixed start alone (``qp_fixed``: ``max_restarts=0``); the thesis' ``tfcc``, ``hik``,
``dls``, ``edlm`` with Section 4.7's parameters and 10,000 iterations, capped at
``THESIS_BUDGET_S`` seconds each (the thesis has no time cap; its successes average 0.1-0.6 s;
the cap keeps the failures, which run all 10,000 iterations, affordable here); and the peer
pink (:mod:`armhand.ik.pink_peer`, when ``pin-pink`` is installed) with the same budget and
restarts as ``qp`` (``pink``) and from the fixed start (``pink_fixed``).

The result (``ik.json``) holds :data:`JSON_KEYS`; ``methods`` maps each label to
:data:`METHOD_KEYS`: the figures of :func:`armhand.ik.evaluate.statistics` plus
``solved_within_limits`` and ``hand_success_rates`` (one per hand configuration), and
``per_target``, the records in target order (:data:`TARGET_KEYS`, one list each), from which
every figure can be recomputed.

Work is shipped in batches of ``BATCH`` targets of one method to a process pool (``workers``,
default: every core) or, with ``scheduler``, to a Dask distributed cluster at that address
(``pip install armhand[scale]``); times are each solve's own clock
(:attr:`armhand.ik.result.IKResult.time_s`, started after one-off kernel loads), measured in
the worker that ran it, so they are comparable across the pool and the cluster only on the
same machines. Progress: a tqdm bar on stderr (on a terminal).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from armhand.core.batches import records_by_label, run_with_progress
from armhand.core.errors import InputError
from armhand.ik.evaluate import statistics

__all__ = [
    "METHODS",
    "JSON_KEYS",
    "METHOD_KEYS",
    "TARGET_KEYS",
    "MethodSpec",
    "methods",
    "measure",
    "THESIS",
    "HANDS",
    "SEED",
    "table42_configurations",
    "solve_batch",
    "throughput",
    "THROUGHPUT_KEYS",
    "run",
    "render",
]

ROBOT = "kuka_barrett"
HANDS = 12
SEED = 4207
#: arm configurations per hand configuration: the default run and ``--quick``
ARMS, QUICK_ARMS = 15, 1
#: time cap of one solve of the thesis' solvers (s): the default run and ``--quick``
THESIS_BUDGET_S, QUICK_THESIS_BUDGET_S = 2.0, 0.5
#: targets per shipped batch
BATCH = 4

#: top-level keys of the result
JSON_KEYS = ("robot", "hands", "arms_per_hand", "n_targets", "seed", "hand_configurations",
             "tol_position_m", "tol_normal_deg", "thesis_budget_s", "executor", "workers",
             "skipped", "methods", "throughput")  # fmt: skip
#: keys of each ``throughput`` row
THROUGHPUT_KEYS = ("solver", "processes", "n", "wall_s", "solves_per_s", "per_process",
                   "success_rate")  # fmt: skip
#: keys of each method's entry
METHOD_KEYS = ("method", "settings", "note", "n", "success_rate", "time_mean_s",
               "time_median_s", "time_p95_s", "time_max_s", "iterations_mean",
               "iterations_median", "restarts_mean", "solved_time_mean_s",
               "solved_iterations_mean", "statuses", "solved_within_limits",
               "hand_success_rates", "per_target")  # fmt: skip
#: per-target records (``per_target``'s lists)
TARGET_KEYS = ("success", "status", "time_s", "iterations", "restarts", "within_limits",
               "position_error_m", "normal_error_rad")  # fmt: skip


@dataclass(frozen=True)
class MethodSpec:
    """A benchmarked method: its label, the solver (an :func:`armhand.ik.solve_ik` method or
    ``"pink"``) and the keyword arguments of every solve."""

    label: str
    method: str
    kwargs: dict[str, Any] = field(default_factory=dict)
    note: str = ""


def methods(thesis_budget_s: float = THESIS_BUDGET_S) -> tuple[MethodSpec, ...]:
    """The compared methods, in table order (module docstring); the thesis' solvers capped at
    ``thesis_budget_s`` seconds each."""
    thesis = {"max_restarts": 0, "max_iterations": 10_000, "time_budget_s": thesis_budget_s}
    return (
        MethodSpec("qp", "qp", {}, "ours: strict hierarchy of QPs, restarts (1 s, 50 restarts)"),
        MethodSpec("qp_fixed", "qp", {"max_restarts": 0}, "ours from the fixed start only"),
        MethodSpec("tfcc", "tfcc", dict(thesis), "IK-TFCC (Alg. 4.1 + 4.4)"),
        MethodSpec("hik", "hik", dict(thesis), "HIK-ArmHand (Alg. 4.1 + 4.2 + 4.3)"),
        MethodSpec("dls", "dls", dict(thesis), "Original DLS"),
        MethodSpec("edlm", "edlm", dict(thesis), "EDLM"),
        MethodSpec("pink", "pink", {}, "peer: pink weighted QP, restarts (1 s, 50 restarts)"),
        MethodSpec("pink_fixed", "pink", {"max_restarts": 0}, "pink from the fixed start only"),
    )


#: The default run's methods.
METHODS: tuple[MethodSpec, ...] = methods()

#: Table 4.2 (MATLAB r2019b, i5-6400): object -> method -> (success %, mean time s, mean
#: iterations), time and iterations over the solved cases.
THESIS: dict[str, dict[str, tuple[float, float, float]]] = {
    "Cup": {"hik": (70.77, 0.206, 281.1), "tfcc": (96.96, 0.212, 170.9),
            "dls": (13.41, 0.139, 219.8), "edlm": (42.37, 0.121, 342.6)},
    "Apple": {"hik": (80.58, 0.241, 276.3), "tfcc": (95.33, 0.253, 169.7),
              "dls": (10.35, 0.126, 198.2), "edlm": (21.76, 0.155, 438.3)},
    "Banana": {"hik": (77.48, 0.243, 314.3), "tfcc": (96.77, 0.335, 165.8),
               "dls": (12.93, 0.127, 211.8), "edlm": (44.68, 0.126, 352.3)},
    "Cracker box": {"hik": (80.18, 0.239, 311.4), "tfcc": (94.49, 0.320, 184.5),
                    "dls": (9.98, 0.139, 219.2), "edlm": (21.91, 0.163, 464.1)},
    "Can": {"hik": (81.08, 0.270, 350.7), "tfcc": (94.72, 0.612, 215.3),
            "dls": (9.60, 0.153, 254.1), "edlm": (11.37, 0.199, 569.7)},
    "Cleanser bottle": {"hik": (79.24, 0.206, 268.6), "tfcc": (96.90, 0.329, 178.8),
                        "dls": (11.06, 0.146, 255.0), "edlm": (28.80, 0.149, 425.0)},
    "Bowl": {"hik": (72.70, 0.228, 295.7), "tfcc": (95.96, 0.383, 161.8),
             "dls": (12.08, 0.112, 207.6), "edlm": (50.67, 0.109, 308.0)},
    "Spoon": {"hik": (78.05, 0.364, 468.6), "tfcc": (96.54, 0.371, 179.6),
              "dls": (13.67, 0.110, 201.0), "edlm": (50.55, 0.109, 305.2)},
    "Power drill": {"hik": (77.95, 0.261, 337.7), "tfcc": (95.78, 0.350, 186.7),
                    "dls": (11.60, 0.107, 196.2), "edlm": (42.05, 0.142, 403.9)},
    "Toy plane": {"hik": (78.83, 0.252, 326.5), "tfcc": (96.30, 0.401, 186.6),
                  "dls": (11.60, 0.143, 273.5), "edlm": (24.00, 0.176, 501.6)},
    "Lego part": {"hik": (77.03, 0.232, 299.3), "tfcc": (97.06, 0.297, 168.1),
                  "dls": (13.06, 0.103, 182.5), "edlm": (42.99, 0.122, 347.6)},
    "Marker": {"hik": (78.05, 0.368, 468.6), "tfcc": (96.46, 0.351, 175.9),
               "dls": (13.67, 0.113, 201.0), "edlm": (50.55, 0.108, 305.2)},
}  # fmt: skip


def table42_configurations(robot: Any, arms: int, hands: int = HANDS, seed: int = SEED) -> Any:
    """``(hands * arms, nq)`` configurations, hand-major: row ``h * arms + k`` is arm ``k`` of
    hand configuration ``h`` (module docstring, steps 2-3)."""
    from armhand.ik.thesis import thesis_hand_configurations

    n_arm = robot.nq - len(_hand_columns(robot))
    hand_qs = list(thesis_hand_configurations(robot, hands, seed))
    rows = []
    for h, hand in enumerate(hand_qs):
        arm_rng = np.random.default_rng([seed, h])
        for _ in range(arms):
            q = robot.random_configuration(arm_rng)
            q[n_arm:] = hand
            rows.append(q)
    return np.array(rows)


def _hand_columns(robot: Any) -> list[int]:
    names = robot.joint_names
    return sorted({names.index(j) for f in robot.fingers for j in f.joints})


# ------------------------------------------------------------------------------------- workers
_ROBOT_CACHE: dict[str, Any] = {}


def _robot(name: str) -> Any:
    if name not in _ROBOT_CACHE:
        import robots

        _ROBOT_CACHE[name] = robots.load(name)
    return _ROBOT_CACHE[name]


Batch = tuple[str, MethodSpec, list[tuple[int, list[list[float]], list[list[float]]]]]


def solve_batch(batch: Batch) -> list[dict[str, Any]]:
    """Solve one batch ``(robot name, method spec, [(index, points, normals), ...])`` in this
    process; one record per target (``index``, ``success``, ``status``, ``time_s``,
    ``iterations``, ``restarts``, ``within_limits``, ``position_error_m`` and
    ``normal_error_rad``: the largest finger's)."""
    from armhand.ik.targets import GraspTarget

    robot_name, spec, items = batch
    robot = _robot(robot_name)
    out = []
    for index, points, normals in items:
        target = GraspTarget(np.array(points), np.array(normals))
        if spec.method == "pink":
            from armhand.ik.pink_peer import solve_pink

            res = solve_pink(robot, target, **spec.kwargs)
        else:
            from armhand.ik.solve import solve_ik

            res = solve_ik(robot, target, method=spec.method, **spec.kwargs)
        out.append(
            {
                "index": int(index),
                "success": bool(res.success),
                "status": res.status,
                "time_s": float(res.time_s),
                "iterations": int(res.iterations),
                "restarts": int(res.restarts),
                "within_limits": bool(res.within_limits),
                "position_error_m": res.max_position_error_m,
                "normal_error_rad": res.max_normal_error_rad,
            }
        )
    return out


def _batches(
    specs: Sequence[MethodSpec], targets: Sequence[Any], size: int
) -> list[tuple[str, MethodSpec, list[tuple[int, list[list[float]], list[list[float]]]]]]:
    """Batches interleaved across methods (slow and fast methods share the workers evenly)."""
    items = [(i, t.points.tolist(), t.normals.tolist()) for i, t in enumerate(targets)]
    chunks = [items[k : k + size] for k in range(0, len(items), size)]
    return [(ROBOT, spec, chunk) for chunk in chunks for spec in specs]


def measure(
    arms: int,
    specs: Sequence[MethodSpec] | None = None,
    scheduler: Any = None,
    workers: int | None = None,
    batch: int = BATCH,
    hands: int = HANDS,
    seed: int = SEED,
    thesis_budget_s: float = THESIS_BUDGET_S,
) -> dict[str, Any]:
    """Run the protocol (module docstring) and return per-method figures and per-target records.

    Args:
        arms: arm configurations per hand configuration.
        specs: the methods (default :func:`methods` of ``thesis_budget_s``; pink's left out
            when it is not installed).
        scheduler: a Dask scheduler address (or a ``distributed.Client``); ``None``: a local
            process pool of ``workers`` processes.
        workers: processes of the local pool (default: one per core).
        batch: targets per shipped task.
        hands: hand configurations (Table 4.2: 12).
        seed: seed of the configurations (module docstring).
        thesis_budget_s: time cap of one solve of the thesis' solvers (s).
    """
    import robots
    from armhand.ik.pink_peer import available
    from armhand.ik.targets import GraspTarget

    if int(arms) < 1:
        raise InputError("n", f"expected at least one arm configuration per hand, got {arms}")
    if workers is not None and int(workers) < 1:
        raise InputError("--workers", f"expected at least 1, got {workers}")
    specs = list(methods(thesis_budget_s) if specs is None else specs)
    skipped = [s.label for s in specs if s.method == "pink" and not available()]
    specs = [s for s in specs if s.label not in skipped]
    robot = robots.load(ROBOT)
    Q = table42_configurations(robot, int(arms), hands, seed)
    targets = [GraspTarget.from_configuration(robot, q) for q in Q]
    batches = _batches(specs, targets, int(batch))
    raw = _solve_batches(batches, len(targets) * len(specs), workers, scheduler)
    figures = _method_figures(specs, batches, raw, hands, int(arms))
    return {
        "robot": ROBOT,
        "hands": int(hands),
        "arms_per_hand": int(arms),
        "n_targets": len(targets),
        "seed": int(seed),
        "hand_configurations": Q[:: int(arms), -len(_hand_columns(robot)) :].tolist(),
        "tol_position_m": 0.005,
        "tol_normal_deg": 3.0,
        "thesis_budget_s": float(thesis_budget_s),
        "executor": "dask" if scheduler is not None else "process_pool",
        "workers": workers,
        "skipped": skipped,
        "methods": figures,
        "throughput": throughput(targets, workers),
    }


def _solve_batches(
    batches: list[Batch], n_solves: int, workers: int | None, scheduler: Any
) -> list[list[dict[str, Any]]]:
    """Every batch's records (:func:`solve_batch`), on the pool or the cluster, with a progress
    bar over the ``n_solves`` solves (on a terminal)."""
    raw: list[list[dict[str, Any]]] = run_with_progress(
        solve_batch, batches, n_solves, "bench ik", "solve", workers, scheduler
    )
    return raw


def _method_figures(
    specs: Sequence[MethodSpec], batches: list[Batch], raw: list[list[dict[str, Any]]],
    hands: int, arms: int,
) -> dict[str, Any]:  # fmt: skip
    """Per method label: its method, settings and note, the figures of its records
    (:data:`METHOD_KEYS`) and ``per_target``, the records in target order (:data:`TARGET_KEYS`,
    one list each)."""
    per = records_by_label(specs, batches, raw)
    figures: dict[str, Any] = {}
    for spec in specs:
        recs = per[spec.label]
        figures[spec.label] = {
            "method": spec.method,
            "settings": spec.kwargs,
            "note": spec.note,
            **_figures(recs, hands, arms),
            "per_target": {key: [r[key] for r in recs] for key in TARGET_KEYS},
        }
    return figures


def throughput(targets: Sequence[Any], workers: int | None = None) -> dict[str, Any]:
    """Wall-time throughput on the same targets, one after the other in this process: ``qp``
    (its defaults) through :func:`armhand.ik.batch.solve_ik_batch` on one process and on
    ``workers`` (default: every core; the pool's start-up included), and pink (the same caps,
    when installed) on one. ``rows``: :data:`THROUGHPUT_KEYS` each; ``same_answers``: the pool
    returned one process's ``q``, bit for bit."""
    import os

    from armhand.ik.batch import solve_ik_batch
    from armhand.ik.pink_peer import available, solve_pink

    robot = _robot(ROBOT)
    pool = max(1, int(workers or os.cpu_count() or 1))
    solved: dict[str, list[Any]] = {}
    rows = []

    def timed(label: str, processes: int, solve: Any) -> None:
        import time

        t0 = time.perf_counter()
        res = solve()
        wall = time.perf_counter() - t0
        solved[f"{label}/{processes}"] = res
        rows.append({"solver": label, "processes": processes, "n": len(res), "wall_s": wall,
                     "solves_per_s": len(res) / wall, "per_process": len(res) / wall / processes,
                     "success_rate": float(np.mean([r.success for r in res]))})  # fmt: skip

    timed("qp", 1, lambda: solve_ik_batch(robot, targets, workers=1))
    if pool > 1:
        timed("qp", pool, lambda: solve_ik_batch(robot, targets, workers=pool))
    if available():
        timed("pink", 1, lambda: [solve_pink(robot, t) for t in targets])
    same = all(
        np.array_equal(a.q, b.q) for a, b in zip(solved["qp/1"], solved.get(f"qp/{pool}", []))
    )
    return {"rows": rows, "same_answers": bool(same)}


def _figures(records: Sequence[dict[str, Any]], hands: int, arms: int) -> dict[str, Any]:
    """:func:`armhand.ik.evaluate.statistics` of the records, the share of solved ``q`` within
    the limits and each hand configuration's success rate."""
    ok = np.array([r["success"] for r in records], dtype=bool)
    figures = statistics(
        [r["time_s"] for r in records],
        ok,
        [r["iterations"] for r in records],
        [r["restarts"] for r in records],
        [r["status"] for r in records],
    )
    inside = np.array([r["within_limits"] for r in records], dtype=bool)
    figures["solved_within_limits"] = float(inside[ok].mean()) if ok.any() else float("nan")
    figures["hand_success_rates"] = ok.reshape(hands, arms).mean(axis=1).tolist()
    return figures


def run(
    quick: bool = False,
    scheduler: str | None = None,
    workers: int | None = None,
    n: int | None = None,
) -> dict[str, Any]:
    """``armhand bench ik``: :func:`measure` with ``n`` (default :data:`ARMS`) arm
    configurations per hand configuration. ``quick`` is a smoke run: :data:`QUICK_ARMS` arm
    configurations and the thesis' solvers capped at :data:`QUICK_THESIS_BUDGET_S` (its
    figures are not the benchmark's)."""
    arms = n if n is not None else (QUICK_ARMS if quick else ARMS)
    budget = QUICK_THESIS_BUDGET_S if quick else THESIS_BUDGET_S
    return measure(int(arms), scheduler=scheduler, workers=workers, thesis_budget_s=budget)


def _pct(x: float) -> str:
    return "-" if x != x else f"{100 * x:.1f}"


def _ms(x: float) -> str:
    return "-" if x != x else f"{1e3 * x:.1f}"


def _throughput_lines(tp: dict[str, Any] | None) -> list[str]:
    """The throughput table (:func:`throughput`), or nothing for a result without one."""
    if not tp:
        return []
    lines = [
        "",
        "Throughput on the same targets, one run after the other in one process (wall time, "
        "the pool's start-up included; `armhand.ik.solve_ik_batch`, `armhand ik --workers`); "
        "the pool's q equal one process's bit for bit: "
        f"{'yes' if tp['same_answers'] else 'NO'}.",
        "",
        "| solver | processes | targets | wall s | solves/s | solves/s per process | success % |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in tp["rows"]:
        lines.append(f"| {r['solver']} | {r['processes']} | {r['n']} | {r['wall_s']:.2f} | "
                     f"{r['solves_per_s']:.1f} | {r['per_process']:.1f} | "
                     f"{_pct(r['success_rate'])} |")  # fmt: skip
    return lines


def render(result: dict[str, Any]) -> str:
    """Markdown section: our figures per method, then Table 4.2's beside them."""
    n, hands, arms = result["n_targets"], result["hands"], result["arms_per_hand"]
    lines = [
        "## Arm-hand IK on forward-kinematics targets (Table 4.2's protocol)",
        "",
        f"KUKA-Barrett, {hands} hand configurations (seeded Barrett closing grasps, force "
        f"closure, seed {result['seed']}: armhand.ik.thesis.thesis_hand_configurations; the "
        f"thesis' are 12 object grasps shown only as pictures) x {arms} arm "
        f"configurations each (uniform within the arm's limits; the thesis: 10,000) = {n} "
        "targets by forward kinematics, every solve starting at q_home, 5 mm / 3 degrees. "
        "Time and iterations over **all** solves (a failure is charged its time) and, as "
        "Table 4.2 counts them, over the solved cases only. The thesis' solvers run 10,000 "
        f"iterations capped at {result['thesis_budget_s']:g} s (the thesis has no time cap) "
        'and ignore joint limits ("solved within limits": the share of solved q inside '
        f"them). Work ran on a {result['executor'].replace('_', ' ')}.",
        "",
        "| method | success % | median ms | mean ms | p95 ms | solved: mean s | "
        "solved: mean iterations | solved within limits % | statuses |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for label, m in result["methods"].items():
        st = ", ".join(f"{k} {v}" for k, v in m["statuses"].items())
        solved_t = m["solved_time_mean_s"]
        solved_i = m["solved_iterations_mean"]
        lines.append(
            f"| {label} | {_pct(m['success_rate'])} | {_ms(m['time_median_s'])} | "
            f"{_ms(m['time_mean_s'])} | {_ms(m['time_p95_s'])} | "
            f"{'-' if solved_t != solved_t else f'{solved_t:.3f}'} | "
            f"{'-' if solved_i != solved_i else f'{solved_i:.1f}'} | "
            f"{_pct(m['solved_within_limits'])} | {st} |"
        )
    if result.get("skipped"):
        lines += ["", f"Not run (pin-pink not installed): {', '.join(result['skipped'])}."]
    lines += _throughput_lines(result.get("throughput"))
    lines += [
        "",
        "Table 4.2 (MATLAB r2019b, i5-6400; 12 objects x 10,000 targets): the range over the "
        "12 objects, and their mean; time and iterations over solved cases. (Its Spoon and "
        "Marker columns repeat each other's HIK, DLS and EDLM figures.)",
        "",
        "| method | success % (min-max, mean) | mean s (min-max) | mean iterations (min-max) "
        "| ours: success % (min-max over our hand configurations) |",
        "|---|---|---|---|---|",
    ]
    for key in ("tfcc", "hik", "dls", "edlm"):
        rows = np.array([THESIS[o][key] for o in THESIS])
        ours = result["methods"].get(key)
        spread = (
            f"{_pct(ours['success_rate'])} ({_pct(min(ours['hand_success_rates']))}-"
            f"{_pct(max(ours['hand_success_rates']))})"
            if ours
            else "-"
        )
        lines.append(
            f"| {key} | {rows[:, 0].min():.2f}-{rows[:, 0].max():.2f}, {rows[:, 0].mean():.2f} | "
            f"{rows[:, 1].min():.3f}-{rows[:, 1].max():.3f} | "
            f"{rows[:, 2].min():.1f}-{rows[:, 2].max():.1f} | {spread} |"
        )
    return "\n".join(lines) + "\n"
