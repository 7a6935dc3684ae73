"""Running batches of work on a process pool or a Dask distributed cluster: :func:`run_batches`,
the one runner of the benchmarks (``armhand bench ik``, ``armhand bench plan``).

Interrupted (Ctrl-C: a :class:`KeyboardInterrupt` in this process or raised by a batch), the
runner cancels the batches not started and raises :class:`BatchesInterrupted`, a
``KeyboardInterrupt`` that carries the batches finished before it, so that a caller
(:func:`armhand.bench.run_benchmark`) can keep them."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from armhand.core.errors import InputError

__all__ = ["run_batches", "run_with_progress", "records_by_label", "BatchesInterrupted"]


class BatchesInterrupted(KeyboardInterrupt):
    """:func:`run_batches` interrupted: ``finished`` maps each finished batch's index to its
    results (in the batches' order), ``total`` the number of batches; ``saved_to`` is set by a
    caller that wrote them somewhere (the command line names it)."""

    def __init__(self, finished: dict[int, Any], total: int) -> None:
        self.finished = dict(sorted(finished.items()))
        self.total = int(total)
        self.saved_to: str | None = None
        super().__init__(f"{len(self.finished)} of {self.total} batches finished")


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
        BatchesInterrupted: on a KeyboardInterrupt (here or in a batch), with the finished
            batches' results.
    """
    if scheduler is None:
        import concurrent.futures as cf
        import os

        done: dict[int, Any] = {}
        pool = cf.ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1)
        try:
            futures = {pool.submit(work, b): k for k, b in enumerate(batches)}
            for fut in cf.as_completed(futures):
                done[futures[fut]] = fut.result()
                tick(len(done[futures[fut]]))
        except KeyboardInterrupt:
            # Ctrl-C: the batches not started are dropped and the running ones stopped (their
            # workers got the SIGINT too, or are killed here), without waiting for them
            processes = list((getattr(pool, "_processes", None) or {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for proc in processes:
                proc.terminate()
            raise BatchesInterrupted(done, len(batches)) from None
        except BaseException:
            pool.shutdown(cancel_futures=True)
            raise
        pool.shutdown()
        return [done[k] for k in range(len(batches))]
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
    done = {}
    try:
        dfutures = client.map(work, list(batches), pure=False)
        index = {f.key: k for k, f in enumerate(dfutures)}
        for fut in as_completed(dfutures):
            done[index[fut.key]] = fut.result()
            tick(len(done[index[fut.key]]))
    except KeyboardInterrupt:
        client.cancel(dfutures)
        raise BatchesInterrupted(done, len(batches)) from None
    finally:
        if own:
            client.close()
    return [done[k] for k in range(len(batches))]


def run_with_progress(
    work: Callable[[Any], Sequence[Any]],
    batches: Sequence[Any],
    total: int,
    desc: str,
    unit: str,
    workers: int | None = None,
    scheduler: Any = None,
) -> list[Any]:
    """:func:`run_batches` with a tqdm bar on stderr (on a terminal) over the ``total`` items of
    the batches, ``desc`` its label and ``unit`` what an item is; the bar is closed either way."""
    import sys

    from tqdm import tqdm

    bar = tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, disable=None)
    try:
        return run_batches(work, batches, workers, scheduler, bar.update)
    finally:
        bar.close()


def records_by_label(
    specs: Sequence[Any], batches: Sequence[Sequence[Any]], raw: Sequence[Sequence[dict[str, Any]]]
) -> dict[str, list[dict[str, Any]]]:
    """The records of :func:`run_batches` gathered per method label: ``raw[k]``, the records of
    ``batches[k]`` (whose second item is its spec, with a ``label``), joined per label in the
    order of ``specs`` and sorted by their ``"index"`` (the targets' order)."""
    per: dict[str, list[dict[str, Any]]] = {s.label: [] for s in specs}
    for batch, records in zip(batches, raw):
        per[batch[1].label] += records
    return {label: sorted(recs, key=lambda r: r["index"]) for label, recs in per.items()}
