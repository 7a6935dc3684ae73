"""Running batches of work on a process pool or a Dask distributed cluster: :func:`run_batches`,
the one runner of the benchmarks (``armhand bench ik``, ``armhand bench plan``)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from armhand.core.errors import InputError

__all__ = ["run_batches"]


def run_batches(
    work: Callable[[Any], Sequence[Any]],
    batches: Sequence[Any],
    workers: int | None = None,
    scheduler: Any = None,
    tick: Callable[[int], None] = lambda n: None,
) -> list[Any]:
    """``[work(b) for b in batches]``, computed in parallel, in the batches' order.

    Args:
        work: a picklable function of one batch returning its results (a sequence).
        batches: the batches.
        workers: process-pool size (``None``: one per core); ignored with ``scheduler``.
        scheduler: ``None`` for a local process pool; else a Dask scheduler address (a client
            is opened and closed here) or a ``distributed.Client`` (used as is).
        tick: called with each finished batch's length (a progress bar's ``update``).

    Raises:
        InputError: naming ``--scheduler`` when Dask distributed is missing or unreachable.
    """
    results: list[Any] = [None] * len(batches)
    if scheduler is None:
        import concurrent.futures as cf
        import os

        with cf.ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1) as pool:
            futures = {pool.submit(work, b): k for k, b in enumerate(batches)}
            for fut in cf.as_completed(futures):
                results[futures[fut]] = fut.result()
                tick(len(results[futures[fut]]))
        return results
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise InputError(
            "--scheduler", "needs Dask distributed: pip install 'armhand[scale]'"
        ) from None
    own = isinstance(scheduler, str)
    try:
        client = Client(scheduler, timeout="20s") if own else scheduler
    except OSError as exc:
        raise InputError(
            "--scheduler", f"cannot reach a Dask scheduler at {scheduler}: {exc}"
        ) from None
    try:
        dfutures = client.map(work, list(batches), pure=False)
        index = {f.key: k for k, f in enumerate(dfutures)}
        for fut in as_completed(dfutures):
            results[index[fut.key]] = fut.result()
            tick(len(results[index[fut.key]]))
    finally:
        if own:
            client.close()
    return results
