"""Batch evaluation of many grasps: in this process, or over a process pool.

The support function (:class:`quality.wrench_set.WrenchSet`) is already vectorised over
directions; this module spreads whole grasps over worker processes
(:class:`concurrent.futures.ProcessPoolExecutor`), which pays off from a few dozen grasps. Results
come back in input order.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from armhand.core.validation import as_choice
from quality.grasp import Grasp
from quality.result import QualityResult

__all__ = ["batch_quality", "METHODS"]

#: Method names accepted by :func:`batch_quality`.
METHODS: tuple[str, ...] = ("exact", "cbf", "qhull")


def _one(args: tuple[Grasp, str, str, dict[str, Any]]) -> QualityResult:
    grasp, method, metric, kw = args
    if method == "exact":
        from quality.exact import exact_quality

        return exact_quality(grasp, metric, **kw)
    if method == "cbf":
        from quality.cbf import cbf_quality

        return cbf_quality(grasp, metric, **kw)
    from quality.qhull import qhull_quality

    return qhull_quality(grasp, metric=metric, **kw)


def batch_quality(
    grasps: Sequence[Grasp],
    method: str = "exact",
    metric: str = "linf",
    workers: int | None = None,
    **kwargs: Any,
) -> list[QualityResult]:
    """Q of every grasp, in input order.

    Args:
        grasps: the grasps.
        method: ``"exact"``, ``"cbf"`` or ``"qhull"`` (``m=...``, ``variant=...`` in kwargs).
        metric: ``"linf"`` or ``"l1"``.
        workers: worker processes; ``None`` = one per usable core, ``0`` or ``1`` = this process.
        **kwargs: passed to the method's function.
    """
    method = as_choice("method", method, METHODS)
    jobs = [(g, method, metric, kwargs) for g in grasps]
    n = len(os.sched_getaffinity(0)) if workers is None else workers
    if n <= 1 or len(jobs) < 2 * n:
        return [_one(j) for j in jobs]
    if method == "exact":
        from quality.kernel import warm_up

        warm_up()  # compile once here, not in every worker at the same time
    with ProcessPoolExecutor(max_workers=n) as pool:
        return list(pool.map(_one, jobs, chunksize=max(1, len(jobs) // (4 * n))))
