"""The problems of ``armhand bench anywhere`` for the side-by-side measurement scripts
(``contact_rows_runs.py``, ``pad_axis_runs.py``): their shared options and the problem list.
A helper of those scripts, imported from beside them (``python docs/experiments/NAME.py``)."""

from __future__ import annotations

import argparse
from typing import Any

from planning.bench_anywhere import problems
from planning.kernels import prepare_kernels


def add_problem_options(ap: argparse.ArgumentParser) -> None:
    """``--n``, ``--seed``, ``--objects`` and ``--shared``."""
    ap.add_argument("--n", type=int, default=3, help="placements per object")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--objects", default=None, help="comma-separated (default: every YCB scan)")
    ap.add_argument("--shared", default=None, help="the shared data (default: ARMHAND_SHARED)")


def track_problems(a: argparse.Namespace, track: str) -> list[Any]:
    """The compiled kernels readied, then the track's problems for the parsed options."""
    prepare_kernels()
    names = None if a.objects is None else a.objects.split(",")
    ps, _ = problems(n=a.n, tracks=(track,), shared=a.shared, objects=names, seed=a.seed)
    return list(ps)
