"""Batches of candidates on a process pool (issue 12 item 4): the worker processes that judge
thumb contacts of one plan side by side (:func:`planning.planner.plan_ours` with ``workers``).

One pool per (robot, worker count) lives as long as the calling process (shut down at exit,
or by :func:`shutdown_pools`). Each worker loads the robot once (by its registry name) and
every compiled kernel a judgement needs, outside any plan's clock. A plan ships its scene once
as a pickled payload with each job; a worker unpickles a payload the first time it sees its
token and keeps the last few, so a batch of jobs of one plan costs one unpickling per worker.

Workers start by the platform's default method, as the benchmark's pool does (``fork`` on
Linux: a script needs no ``if __name__ == "__main__"`` guard there; ``spawn`` on macOS and
Windows, where it does).
"""

from __future__ import annotations

import atexit
import itertools
import pickle
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Any

__all__ = ["pool", "new_batch", "submit", "cancel", "dumps", "shutdown_pools", "KEEP_SCENES"]

#: scenes a worker keeps (the plans in flight: a pool serves one plan at a time per caller)
KEEP_SCENES = 2

_POOLS: dict[tuple[str, int], ProcessPoolExecutor] = {}
#: each pool's cancel mark, shared with its workers: jobs of batches up to it stop early
_CANCELLED: dict[int, Any] = {}
_BATCHES = itertools.count(1)
#: a worker's own state: its robot, the scenes it has unpickled (token -> scene), the mark
_WORKER: dict[str, Any] = {}


def _start_worker(robot_name: str, cancelled: Any) -> None:
    """A worker's initializer: load the robot and the compiled kernels."""
    import robots
    from armhand.ik.problem import PREPARE
    from armhand.ik.solve import available_methods
    from quality.kernel import warm_up

    _WORKER["robot"] = robots.load(robot_name)
    _WORKER["scenes"] = {}
    _WORKER["cancelled"] = cancelled
    available_methods()
    PREPARE["qp"]()
    warm_up(verbose=False)


def _run(
    build: Callable[[Any, bytes], Any],
    judge: Callable[..., Any],
    token: str,
    payload: bytes,
    batch: int,
    args: tuple[Any, ...],
) -> Any:
    """In a worker: the scene of ``token`` (built by ``build(robot, payload)`` on first
    sight), then ``judge(scene, *args, stop=...)``, ``stop()`` true once the batch is
    cancelled (:func:`cancel`)."""
    scenes: dict[str, Any] = _WORKER["scenes"]
    scene = scenes.get(token)
    if scene is None:
        scene = build(_WORKER["robot"], payload)
        scenes[token] = scene
        while len(scenes) > KEEP_SCENES:
            scenes.pop(next(iter(scenes)))
    mark = _WORKER["cancelled"]
    return judge(scene, *args, stop=lambda: mark.value >= batch)


def pool(robot_name: str, workers: int) -> ProcessPoolExecutor:
    """The process pool of ``workers`` processes for ``robot_name`` (started on first use)."""
    key = (robot_name, int(workers))
    ex = _POOLS.get(key)
    if ex is None:
        import multiprocessing

        cancelled = multiprocessing.Value("q", 0, lock=False)
        ex = ProcessPoolExecutor(
            int(workers),
            initializer=_start_worker,
            initargs=(robot_name, cancelled),
        )
        _POOLS[key] = ex
        _CANCELLED[id(ex)] = cancelled
    return ex


def new_batch() -> int:
    """A new batch number (increasing in this process), for :func:`submit` and :func:`cancel`."""
    return next(_BATCHES)


def submit(
    executor: ProcessPoolExecutor,
    build: Callable[[Any, bytes], Any],
    judge: Callable[..., Any],
    token: str,
    payload: bytes,
    batch: int,
    *args: Any,
) -> Future[Any]:
    """Run ``judge(scene, *args, stop=...)`` in a worker of ``executor`` on the scene of
    ``token`` as part of ``batch`` (``build`` and ``judge`` must be module-level functions:
    they travel by name; ``judge`` should return soon after ``stop()`` turns true)."""
    return executor.submit(_run, build, judge, token, payload, batch, args)


def cancel(executor: ProcessPoolExecutor, batch: int) -> None:
    """Ask the jobs of ``batch`` (and of every earlier batch) still running to stop: their
    results are no longer wanted."""
    mark = _CANCELLED[id(executor)]
    mark.value = max(int(mark.value), int(batch))


def dumps(obj: Any) -> bytes:
    """The payload form of a scene's inputs (pickled once per plan)."""
    return pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)


def shutdown_pools() -> None:
    """Stop every pool's workers (also run at exit)."""
    while _POOLS:
        _, ex = _POOLS.popitem()
        ex.shutdown(wait=True, cancel_futures=True)
        _CANCELLED.pop(id(ex), None)


atexit.register(shutdown_pools)
