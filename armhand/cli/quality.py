"""``armhand quality``: Q-distance of the grasps in a JSON file (:mod:`quality`'s methods).

Usage::

    armhand quality --grasp FILE --method exact|cbf|qhull [--edges M] [--metric linf|l1]
                    [--engine auto|epa|qhull] [--time-budget S] [--json]

``FILE`` holds ``{"mu": 0.5, "gamma": 0.2, "contact": "hard"|"soft", "metric": "linf"|"l1",
"center": [x, y, z], "grasps": [{"points": [[x, y, z], ...], "normals": [[nx, ny, nz], ...]},
...]}``
(a single grasp object without ``"grasps"`` is accepted too; a grasp may override the file-level
keys). Normals are inward unit normals (the direction the finger pushes), metres. ``--grasp`` also
accepts the name of a packaged example (``box_grasp``, in ``quality/examples``). Q in newtons per
unit normal force, torque about the centre (default: centroid of the contact points).

Output (``--json``): one object of one shape for every method (:data:`JSON_SHAPE`, printed by
``--help``): the call's ``method``, ``metric``, ``contact``, ``mu``, ``gamma``, ``q_units``,
``load_s`` and ``kernel_compiled``, and ``results``, one record per grasp in input order with the
same keys for every grasp: the core of :meth:`quality.result.QualityResult.to_json`, the grasp's
``contacts``, ``contact``, ``mu``, ``gamma``, and the method's own keys (:data:`METHOD_KEYS`).

Qhull-m's cost is fixed by its point count (:func:`quality.qhull.qhull_cost_s`): it is estimated
for every grasp before anything runs, a call estimated above ``--time-budget`` is refused, and a
long call shows a progress bar on stderr (a terminal only; stdout keeps the JSON alone).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import threading
from collections.abc import Iterator
from typing import Any

from armhand.core.errors import InputError
from armhand.core.output import dumps
from armhand.core.validation import as_choice
from quality.grasp_file import load_grasp_file

__all__ = ["register", "JSON_SHAPE", "METHOD_KEYS"]

#: Per-grasp keys of each method, beside the common core (present for every grasp).
METHOD_KEYS: dict[str, tuple[str, ...]] = {
    "exact": ("engine",),
    "cbf": ("d1f", "d1t", "d2f", "d2t"),
    "qhull": ("edges", "estimated_s"),
}

#: Default budget of ``--time-budget`` (estimated seconds of Qhull-m for the whole call).
DEFAULT_MAX_TIME_S = 30.0

#: Estimated seconds from which a Qhull-m call shows a progress bar (on a terminal).
_PROGRESS_MIN_S = 2.0

#: The ``--json`` output, as documented in ``--help``.
JSON_SHAPE = """\
--json prints {"method", "metric", "contact", "mu", "gamma", "q_units", "load_s",
"kernel_compiled", "results": [{"status", "q", "lower", "upper", "force_closure", "time_s",
"iterations", "weakest_wrench", "contacts", "contact", "mu", "gamma", ...}, ...]}: one
shape for every method and grasp (the ... in a result are the method's own keys, below).

  method "exact"|"cbf"|"qhull"; metric "linf"|"l1"; contact "hard"|"soft"
  mu, gamma: null at the top where the grasps differ; q_units: the units of Q
  load_s: seconds spent loading the exact method's compiled kernel (on first use: compiling
          it), counted in no time_s (0 for cbf and qhull, and once loaded)
  kernel_compiled: true when that kernel was compiled in this call
  results: one per grasp, in input order:
    status: converged|rank_deficient|not_force_closure|max_iterations|max_time|...
    q, lower, upper (floats), force_closure (bool), time_s, iterations,
    weakest_wrench (6 floats or null), contacts (count), contact, mu, gamma,
    and per method: exact "engine" (epa|qhull|null: decided before any engine ran);
                    cbf "d1f", "d1t", "d2f", "d2t" (the thesis' four terms, 3.39);
                    qhull "edges" (m), "estimated_s" (checked against --time-budget)

q is each method's value of Q:

  exact: the midpoint of the certified bracket lower <= Q <= upper (0 when not force closure)
  cbf:   the thesis' value, an upper bound (upper = q, lower = 0: no lower certificate)
  qhull: the inscribed Qhull-m value (lower = q <= Q; upper = the circumscribed value >= Q)

force_closure:

  exact: lower > 0 (certified); false when certified not (status rank_deficient or
         not_force_closure); with max_iterations or max_time a false is undecided
  cbf:   the rank test and SOCP (never its Q)
  qhull: q > 0
"""


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``quality`` sub-command."""
    p = sub.add_parser(
        "quality",
        synopsis="--grasp FILE [--method exact|cbf|qhull] [--metric linf|l1] [options]",
        example="armhand quality --grasp box_grasp --json",
        help="Ferrari-Canny Q-distance of grasps (exact, the thesis' method, or Qhull-m)",
        description="Ferrari-Canny Q-distance of each grasp in FILE, in input order. Q is in\n"
        "newtons per unit normal force (L-inf: every normal force <= 1; L1: their sum <= 1),\n"
        "torque in N m about the file's 'center' (default: centroid of the contact points).",
        epilog="FILE is a JSON object (or one grasp object without grasps; a grasp may "
        "override the file's keys); normals are inward unit normals (the direction the finger "
        "pushes), metres:\n\n"
        '  {"mu": 0.5, "gamma": 0.2, "contact": "hard"|"soft", "metric": "linf"|"l1",\n'
        '   "center": [x, y, z], "grasps": [{"points": [[x, y, z], ...],\n'
        '                                    "normals": [[nx, ny, nz], ...]}, ...]}\n\n'
        + JSON_SHAPE,
    )
    p.add_argument(
        "--grasp",
        required=True,
        metavar="FILE",
        help="grasp JSON file (or a packaged example name: box_grasp)",
    )
    p.add_argument(
        "--method",
        default="exact",
        metavar="exact|cbf|qhull",
        help="exact (certified bracket, default), cbf (the thesis' Alg. 3.1, an upper "
        "bound) or qhull (Qhull-m: lower = inscribed, upper = circumscribed)",
    )
    p.add_argument("--edges", default="8", metavar="M", help="pyramid sides for qhull (default 8)")
    p.add_argument(
        "--metric",
        default=None,
        metavar="linf|l1",
        help="overrides the file's 'metric' (default linf)",
    )
    p.add_argument(
        "--engine",
        default="auto",
        metavar="auto|epa|qhull",
        help="exact method's polytope engine: auto (compiled kernel, Qhull fallback; default), "
        "epa (kernel only) or qhull (scipy's Qhull, rebuilt each iteration)",
    )
    p.add_argument(
        "--time-budget",
        default=str(DEFAULT_MAX_TIME_S),
        metavar="S",
        help="qhull: refuse a call whose estimated time (all grasps, inner and outer hulls) "
        f"exceeds S seconds (default {DEFAULT_MAX_TIME_S}; inf: no limit)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object (shape below)")
    p.set_defaults(func=_handler)


def _shared(grasps: list[Any], key: str) -> Any:
    """The grasps' common value of ``key`` (``None`` where they differ)."""
    vals = {getattr(g, key) for g in grasps}
    return vals.pop() if len(vals) == 1 else None


def _record(r: Any, g: Any, method: str, extra: dict[str, Any]) -> dict[str, Any]:
    """One grasp's ``--json`` record: the result's core, the grasp, the method's own keys."""
    out = r.to_json()
    out.update(contacts=g.n_contacts, contact=g.contact, mu=float(g.mu), gamma=float(g.gamma))
    if method == "exact":
        engine = r.details.get("engine")
        out["engine"] = None if engine is None else str(engine)
    elif method == "cbf":
        out.update({k: float(r.details[k]) for k in METHOD_KEYS["cbf"]})
    out.update(extra)
    return out


@contextlib.contextmanager
def _progress(total_s: float, desc: str, enabled: bool) -> Iterator[Any]:
    """A bar on stderr over ``total_s`` estimated seconds, redrawn twice a second.

    Qhull-m spends most of a grasp in one Qhull call (which releases the GIL), so a thread keeps
    the elapsed time moving between updates. Yields ``update(seconds)`` (a no-op when disabled).
    """
    if not enabled:
        yield lambda _s: None
        return
    from tqdm import tqdm

    bar = tqdm(
        total=round(total_s, 1),
        desc=desc,
        file=sys.stderr,
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed} elapsed",
        leave=False,
    )
    stop = threading.Event()

    def tick() -> None:
        while not stop.wait(0.5):
            bar.refresh()

    th = threading.Thread(target=tick, daemon=True)
    th.start()
    try:
        yield lambda sec: bar.update(round(sec, 1))
    finally:
        stop.set()
        th.join()
        bar.close()


def _handler(args: argparse.Namespace) -> int:
    """Run ``armhand quality``: check the options, estimate Qhull-m's cost against the budget,
    evaluate every grasp and print the results (``--json``: :data:`JSON_SHAPE`)."""
    from quality import kernel

    loaded_before = kernel.loaded()
    grasps, file_metric = load_grasp_file(args.grasp)
    metric, method, edges, budget, engine = _options(args, file_metric)
    est, total = _estimates(grasps, method, edges, metric, budget)
    show = method == "qhull" and total >= _PROGRESS_MIN_S and sys.stderr.isatty()
    results = []
    records = []
    with _progress(total, f"Qhull-{edges}, estimated {total:.0f} s", show) as advance:
        for g, e in zip(grasps, est):
            r, extra = _evaluate(g, method, metric, engine, edges, e)
            advance(e)
            results.append(r)
            records.append(_record(r, g, method, extra))
    fresh = kernel.loaded() if loaded_before is None else None  # loaded during this call
    if args.json:
        print(dumps(_json(grasps, method, metric, fresh, records)))
    else:
        _print_text(results, method, metric, edges, total, fresh)
    return 0


def _options(args: argparse.Namespace, file_metric: str | None) -> tuple[str, str, int, float, str]:
    """The checked ``metric``, ``method``, ``edges``, ``budget`` (s) and ``engine`` of the
    call (the file's metric unless ``--metric``), each refused with its flag's message in this
    order."""
    from quality.exact import ENGINES
    from quality.wrench_set import check_metric

    metric = check_metric(
        "--metric" if args.metric is not None else "metric",
        args.metric if args.metric is not None else (file_metric or "linf"),
    )
    method = args.method
    if method not in ("exact", "cbf", "qhull"):
        raise InputError("--method", f"expected exact, cbf or qhull, got {method!r}")
    try:
        edges = int(args.edges)
    except ValueError:
        raise InputError("--edges", f"expected an integer >= 3, got {args.edges!r}") from None
    if edges < 3:
        raise InputError("--edges", f"expected an integer >= 3, got {edges}")
    try:
        budget = float(args.time_budget)
    except ValueError:
        budget = float("nan")
    if not budget > 0:  # (nan fails too; inf: no limit)
        raise InputError(
            "--time-budget", f"expected a number of seconds > 0, got {args.time_budget!r}"
        )
    engine = as_choice("--engine", args.engine, ENGINES)
    if method == "cbf" and metric != "linf":
        raise InputError("--metric", "the thesis' method (cbf) is defined for linf only")
    return metric, method, edges, budget, engine


def _estimates(
    grasps: list[Any], method: str, edges: int, metric: str, budget: float
) -> tuple[list[float], float]:
    """Qhull-m's estimated seconds per grasp (0 for the other methods) and their total; a total
    over ``budget`` is refused, naming the costliest grasp."""
    from quality.qhull import qhull_cost_s, qhull_points

    est = [
        qhull_cost_s(g.n_contacts, edges, g.contact, metric, "both") if method == "qhull" else 0.0
        for g in grasps
    ]
    total = sum(est)
    if total > budget:
        j = max(range(len(grasps)), key=lambda i: est[i])
        g = grasps[j]
        pts = qhull_points(g.n_contacts, edges, g.contact, metric)
        raise InputError(
            "--time-budget",
            f"Qhull-{edges} on {len(grasps)} grasp(s) is estimated at {total:.3g} s (grasp {j}: "
            f"{g.n_contacts} {g.contact} contacts, {pts} points per hull, {est[j]:.3g} s), over "
            f"the budget of {budget:g} s; raise --time-budget, lower --edges or use --method exact",
        )
    return est, total


def _evaluate(
    g: Any, method: str, metric: str, engine: str, edges: int, estimated_s: float
) -> tuple[Any, dict[str, Any]]:
    """One grasp's result by ``method`` and the method's own record keys beside
    :func:`_record`'s (Qhull-m: its ``edges`` and ``estimated_s``)."""
    if method == "exact":
        from quality.exact import exact_quality

        return exact_quality(g, metric, engine=engine), {}
    if method == "cbf":
        from quality.cbf import cbf_quality

        return cbf_quality(g, metric), {}
    from quality.qhull import qhull_quality

    r = qhull_quality(g, edges, metric, variant="both")
    return r, {"edges": edges, "estimated_s": estimated_s}


def _json(
    grasps: list[Any], method: str, metric: str, fresh: Any, records: list[dict[str, Any]]
) -> dict[str, Any]:
    """The ``--json`` object (:data:`JSON_SHAPE`); ``fresh``: the kernel's load in this call
    (``None``: none)."""
    from quality.result import Q_UNITS

    return {
        "method": method,
        "metric": metric,
        "contact": _shared(grasps, "contact"),
        "mu": _shared(grasps, "mu"),
        "gamma": _shared(grasps, "gamma"),
        "q_units": Q_UNITS,
        "load_s": 0.0 if fresh is None else fresh.seconds,
        "kernel_compiled": False if fresh is None else fresh.compiled,
        "results": records,
    }


def _print_text(
    results: list[Any], method: str, metric: str, edges: int, total: float, fresh: Any
) -> None:
    """Print the human-readable lines: a header, one line per grasp, the kernel's load."""
    from quality.result import Q_UNITS

    extra_head = f" (m = {edges}, estimated {total:.2g} s)" if method == "qhull" else ""
    print(f"# method {method}{extra_head}, metric {metric}; Q in {Q_UNITS}")
    for i, r in enumerate(results):
        # the thesis' method gives an upper bound only: no bracket, and its verdict comes
        # from the rank test and SOCP (QT.1, 5.5), not from its Q
        value = (
            f"Q <= {r.upper:.6g} (upper bound)"
            if method == "cbf"
            else f"Q = {r.q:.6g}  [{r.lower:.6g}, {r.upper:.6g}]"
        )
        print(
            f"grasp {i}: {value}  force closure: {'yes' if r.force_closure else 'no'}  "
            f"({r.status}, {1e3 * r.time_s:.1f} ms)"
        )
    if fresh is not None:
        print(f"# exact-Q kernel loaded in {fresh.seconds:.2f} s (not in the times above)")
