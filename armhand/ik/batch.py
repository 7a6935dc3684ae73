"""Many IK solves at once: :func:`solve_ik_batch`, the same :func:`armhand.ik.solve.solve_ik`
for each target, in this process or on a process pool (``armhand ik --workers``, the IK
benchmark's throughput table).

Every solve is deterministic (its restarts are seeded, its QPs made reproducible,
:mod:`armhand.ik.hierarchy`), so a pool returns, target by target, the results of one process
bit for bit; only the wall time differs. Each worker loads the robot by its registry name and
the compiled kernels once, before its first solve; the targets go out in contiguous chunks
(:func:`armhand.core.batches.run_batches`, which also keeps the finished chunks on Ctrl-C).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from armhand.core.errors import InputError
from armhand.core.validation import as_count

if TYPE_CHECKING:
    from armhand.ik.result import IKResult
    from armhand.ik.targets import GraspTarget
    from robots.arm_hand import ArmHand

__all__ = ["solve_ik_batch", "chunks"]

#: a worker's robots, loaded once per name
_ROBOTS: dict[str, Any] = {}


def chunks(n: int, workers: int) -> list[range]:
    """``range(n)`` cut into contiguous chunks, about four per worker (so that a slow chunk
    does not leave the other workers idle), each at least one item."""
    size = max(1, -(-n // (4 * max(1, workers))))
    return [range(i, min(n, i + size)) for i in range(0, n, size)]


def _solve_chunk(job: tuple[str, list[Any], dict[str, Any]]) -> list[IKResult]:
    """In a worker: the robot (loaded once) and the kernels, then each target's solve."""
    import robots
    from armhand.ik.problem import PREPARE
    from armhand.ik.solve import available_methods, solve_ik

    name, targets, options = job
    if name not in _ROBOTS:
        _ROBOTS[name] = robots.load(name)
        available_methods()
        for prepare in PREPARE.values():
            prepare()
    return [solve_ik(_ROBOTS[name], t, **options) for t in targets]


def solve_ik_batch(
    robot: ArmHand,
    targets: Sequence[GraspTarget | dict[str, Any]],
    workers: int = 1,
    tick: Callable[[int], None] = lambda n: None,
    **options: Any,
) -> list[IKResult]:
    """:func:`armhand.ik.solve.solve_ik` of ``robot`` for each of ``targets``, in their order.

    Args:
        robot: the arm-hand system; with ``workers > 1`` one that loads by its name
            (:func:`robots.load`), as each worker loads its own.
        targets: the targets (each a :class:`armhand.ik.targets.GraspTarget` or its dict).
        workers: processes (1: this process; at most the machine's cores are used).
        tick: called with each finished chunk's size (a progress bar's ``update``).
        **options: :func:`armhand.ik.solve.solve_ik`'s keyword arguments, the same for every
            target (no ``callback``: it would run in another process).

    Returns:
        One :class:`armhand.ik.result.IKResult` per target: those of one process, bit for bit.
    """
    n_workers = as_count("workers", workers)
    if "callback" in options and options["callback"] is not None and n_workers > 1:
        raise InputError("callback", "runs in this process only: use workers=1")
    items = list(targets)
    n_workers = min(n_workers, os.cpu_count() or 1, max(1, len(items)))
    if n_workers == 1:
        from armhand.ik.solve import solve_ik

        out = []
        for t in items:
            out.append(solve_ik(robot, t, **options))
            tick(1)
        return out
    import robots
    from armhand.core.batches import run_batches

    if robot.name not in robots.available():
        raise InputError(
            "workers", f"a pool needs a robot that loads by its name; '{robot.name}' does not "
            "(use workers=1)",
        )  # fmt: skip
    jobs = [(robot.name, [items[i] for i in r], options) for r in chunks(len(items), n_workers)]
    return [r for part in run_batches(_solve_chunk, jobs, n_workers, tick=tick) for r in part]
