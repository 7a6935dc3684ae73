"""numba's compiled kernels: whether one is cached, and one announced line while it loads.

numba compiles a ``cache=True`` kernel on first use for the argument types it is given and
writes the machine code to its cache (the module's ``__pycache__``, numba's per-user directory
when that is read-only, or ``NUMBA_CACHE_DIR``); a later process only loads it. Whether an
entry exists is read from numba's own cache index, with the key numba looks up (signature, CPU,
bytecode hash; the index is void once the kernel's source changes), not guessed from timing.

Every package's kernels (the exact Q's, :mod:`quality.kernel`; the IK's,
:func:`armhand.ik.thumb_first.prepare`) load through :func:`announced`, so that a first run
says once, on stderr, what it compiles and how long it took.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

__all__ = ["is_cached", "all_cached", "cache_dir", "announced", "load", "Kernel"]

#: a kernel and the sample arguments of the one specialisation a package uses
Kernel = tuple[Any, Sequence[Any]]


def is_cached(dispatcher: Any, args: Sequence[Any]) -> bool | None:
    """Whether numba's cache holds ``dispatcher``'s specialisation for ``args``' types on this
    CPU and for this source (``None``: unknown).

    Reads numba's cache index with ``Cache._index_key``: numba's internal API, so any failure
    (another numba version, caching unavailable) answers ``None`` rather than raising.
    """
    from numba import typeof

    try:
        cache = dispatcher._cache
        key = cache._index_key(tuple(typeof(a) for a in args), dispatcher.targetctx.codegen())
        return bool(key in cache._cache_file._load_index())
    except Exception:  # noqa: BLE001 - numba internals; unknown is a valid answer
        return None


def cache_dir(dispatcher: Any) -> str:
    """Where numba keeps ``dispatcher``'s cache (``""`` when caching is unavailable)."""
    try:
        return str(dispatcher._cache.cache_path)
    except Exception:  # noqa: BLE001 - NullCache (caching unavailable) has no path
        return ""


def all_cached(kernels: Sequence[Kernel]) -> bool | None:
    """Whether every kernel of ``kernels`` is cached (``None``: unknown for one of them)."""
    states = [is_cached(d, a) for d, a in kernels]
    if any(s is False for s in states):
        return False
    return None if any(s is None for s in states) else True


@contextmanager
def announced(
    what: str, kernels: Sequence[Kernel], verbose: bool = True,
    clock: Callable[[], float] = time.perf_counter,
) -> Iterator[dict[str, Any]]:  # fmt: skip
    """Load ``kernels`` inside the ``with`` block, saying so on stderr unless they are all
    cached: ``armhand: compiling the <what> (once; cached in <dir>) ... done in 12.1 s``.

    Yields a record filled on exit: ``cached`` (before loading: ``True``, ``False`` or
    ``None`` for unknown), ``seconds`` (the block's wall time) and ``cache_dir``.
    """
    cached = all_cached(kernels)
    where = cache_dir(kernels[0][0]) if kernels else ""
    record: dict[str, Any] = {"cached": cached, "seconds": 0.0, "cache_dir": where}
    announce = verbose and cached is not True
    if announce:
        verb = "compiling" if cached is False else "loading (or, on first use, compiling)"
        print(f"armhand: {verb} the {what} (once; cached in {where or 'no cache'}) ...",
              end="", file=sys.stderr, flush=True)  # fmt: skip
    t0 = clock()
    yield record
    record["seconds"] = clock() - t0
    if announce:
        print(f" done in {record['seconds']:.1f} s", file=sys.stderr, flush=True)


def load(what: str, kernels: Sequence[Kernel]) -> None:
    """Compile or load each of ``kernels`` by calling it on its sample arguments, inside
    :func:`announced` (``what`` names them in its line)."""
    with announced(what, kernels):
        for kernel, args in kernels:
            kernel(*args)
