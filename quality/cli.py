"""``armhand quality``: Q-distance of the grasps in a JSON file (registered by :mod:`armhand.cli`).

Usage::

    armhand quality --grasp FILE --method exact|cbf|qhull [--edges M] [--metric linf|l1] [--json]

``FILE`` holds ``{"mu": 0.5, "gamma": 0.2, "contact": "hard"|"soft", "metric": "linf"|"l1",
"center": [x, y, z], "grasps": [{"points": [[x, y, z], ...], "normals": [[nx, ny, nz], ...]},
...]}``
(a single grasp object without ``"grasps"`` is accepted too; a grasp may override the file-level
keys). Normals are inward unit normals (the direction the finger pushes), metres. ``--grasp`` also
accepts the name of a packaged example (``box_grasp``, in ``quality/examples``). Output
(``--json``): ``{"results": [{"q", "lower", "upper", "force_closure", "time_s"}, ...]}`` in input
order; Q in newtons per unit normal force, torque about the centre (default: centroid of the
contact points).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from armhand.errors import InputError
from armhand.validation import as_choice

__all__ = ["register", "load_grasp_file", "EXAMPLES_DIR"]

#: Keys of a grasp file (a single-grasp file also has "points" and "normals").
_FILE_KEYS = ("mu", "gamma", "contact", "metric", "center", "grasps")

#: Packaged example grasp files.
EXAMPLES_DIR = Path(__file__).resolve().parent / "examples"


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``quality`` sub-command."""
    p = sub.add_parser(
        "quality",
        help="Ferrari-Canny Q-distance of grasps (exact, the thesis' method, or Qhull-m)",
        description="Ferrari-Canny Q-distance of each grasp in FILE, in input order. Q is in "
        "newtons per unit normal force (L-inf: every normal force <= 1; L1: their sum <= 1), "
        "torque in N m about the file's 'center' (default: centroid of the contact points).",
        epilog='FILE: {"mu": 0.5, "gamma": 0.2, "contact": "hard"|"soft", "metric": "linf"|"l1", '
        '"center": [x, y, z], "grasps": [{"points": [[x, y, z], ...], "normals": [[nx, ny, nz], '
        '...]}, ...]} (or one grasp object without "grasps"); normals are inward unit normals '
        "(the direction the finger pushes), metres. --json prints "
        '{"results": [{"q", "lower", "upper", "force_closure", "time_s"}, ...]}.',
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
        "epa (kernel only) or qhull (scipy's incremental Qhull)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_handler)


def _resolve(path_text: str) -> Path:
    p = Path(path_text)
    if p.is_file():
        return p
    for cand in (EXAMPLES_DIR / path_text, EXAMPLES_DIR / f"{path_text}.json"):
        if cand.is_file():
            return cand
    import difflib

    names = sorted(q.stem for q in EXAMPLES_DIR.glob("*.json"))
    near = difflib.get_close_matches(path_text, names, n=1, cutoff=0.3)
    hint = f"; did you mean {near[0]!r}?" if near else ""
    raise InputError(
        "--grasp",
        f"{path_text}: no such file, nor a packaged example (examples: {', '.join(names)}){hint}",
    )


def load_grasp_file(path_text: str) -> tuple[list[Any], str | None]:
    """Read a grasp file: the grasps (in order) and the file's ``metric`` (or ``None``).

    Raises:
        InputError: naming ``--grasp`` (unreadable file, malformed JSON) or the offending key.
    """
    from quality.grasp import Grasp

    path = _resolve(path_text)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise InputError(
            "--grasp", f"{path}: malformed JSON at line {exc.lineno} column {exc.colno}: {exc.msg}"
        ) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError("--grasp", f"{path}: cannot read ({exc})") from None
    if not isinstance(data, dict):
        raise InputError("--grasp", f"expected a JSON object, got {type(data).__name__}")
    unknown = sorted(
        set(data) - set(_FILE_KEYS) - ({"points", "normals"} if "grasps" not in data else set())
    )
    if unknown:
        raise InputError(
            "--grasp", f"{path}: unknown keys {unknown}; expected some of {list(_FILE_KEYS)}"
        )
    defaults = {k: data[k] for k in ("mu", "gamma", "contact", "center") if k in data}
    metric = data.get("metric")
    if "grasps" in data:
        items = data["grasps"]
        if not isinstance(items, list) or not items:
            raise InputError("grasps", "expected a non-empty list of grasp objects")
        grasps = [Grasp.from_dict(g, defaults, f"grasps[{i}]") for i, g in enumerate(items)]
    else:
        grasps = [Grasp.from_dict(data, None, "grasp")]
    return grasps, metric


def _handler(args: argparse.Namespace) -> int:
    from quality.exact import exact_quality
    from quality.result import Q_UNITS
    from quality.wrench_set import check_metric

    grasps, file_metric = load_grasp_file(args.grasp)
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
    from quality.exact import ENGINES

    engine = as_choice("--engine", args.engine, ENGINES)
    results = []
    for g in grasps:
        if method == "exact":
            r = exact_quality(g, metric, engine=engine)
        elif method == "cbf":
            from quality.cbf import cbf_quality

            if metric != "linf":
                raise InputError("--metric", "the thesis' method (cbf) is defined for linf only")
            r = cbf_quality(g, metric)
        else:
            from quality.qhull import qhull_quality

            r = qhull_quality(g, edges, metric, variant="both")
        results.append(r)
    if args.json:
        print(json.dumps({"results": [r.to_json() for r in results]}))
    else:
        print(f"# method {method}, metric {metric}; Q in {Q_UNITS}")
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
    return 0
