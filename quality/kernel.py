"""Loading the compiled kernel of the exact Q (:func:`quality.epa.run_epa`) once per process.

numba compiles the kernel on first use and caches the machine code (``cache=True``) in
``quality/__pycache__`` (numba's per-user cache directory when that folder is read-only, or
``NUMBA_CACHE_DIR``); a later process only loads it. Compiling takes about ten seconds, loading
(with numba's import) a fraction of a second. :func:`warm_up` does either explicitly, and
:func:`ensure_loaded` does it the first time :func:`quality.exact.exact_quality` needs the kernel,
so that this one-time cost is reported apart from any grasp's solve time
(``details["load_s"]`` of that grasp's result) instead of inside it.

Whether a cache entry exists is read from numba's cache index (the key numba itself looks up:
signature, CPU, bytecode hash; the index is void once ``quality/epa.py`` changes), not guessed
from timing. When none is found, one line on stderr says that the kernel is being compiled.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["KernelLoad", "warm_up", "ensure_loaded", "loaded", "is_cached", "kernel_arg_types"]


@dataclass(frozen=True)
class KernelLoad:
    """How the kernel came to be ready in this process.

    Attributes:
        seconds: wall time of numba's import and of loading (or compiling) the kernel (s).
        compiled: ``True`` when no cache entry was found and the kernel was compiled (the
            machine code is then written to the cache for later processes).
        cache_dir: where numba keeps the cache (``""`` when caching is unavailable).
    """

    seconds: float
    compiled: bool
    cache_dir: str


_LOADED: KernelLoad | None = None


def _sample_args() -> tuple[Any, ...]:
    """Arguments of the types :func:`quality.exact._run_compiled` passes to ``run_epa``."""
    a2 = np.zeros((6, 6))
    a1 = np.zeros(6)
    return (a2, 3, 3, 0.5, 0.2, True, a2, 1e-8, 1e-10, 0, 1.0, a1, 1e-6, 1e-12, 10, 16, 1.0)


def kernel_arg_types() -> tuple[Any, ...]:
    """The numba signature of the one ``run_epa`` specialisation the exact Q uses."""
    from numba import typeof

    return tuple(typeof(a) for a in _sample_args())


def _dispatcher() -> Any:
    from quality.epa import run_epa

    return run_epa


def is_cached() -> bool | None:
    """Whether numba's cache holds the kernel for this CPU and this source (``None``: unknown).

    Reads numba's cache index with the key numba looks up (``Cache._index_key``); internal API,
    so any failure (another numba version) answers ``None`` rather than raising.
    """
    disp = _dispatcher()
    try:
        cache = disp._cache
        key = cache._index_key(kernel_arg_types(), disp.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except Exception:  # noqa: BLE001 - numba internals; unknown is a valid answer
        return None


def _cache_dir(disp: Any) -> str:
    try:
        return str(disp._cache.cache_path)
    except Exception:  # noqa: BLE001 - NullCache (caching unavailable) has no path
        return ""


def warm_up(verbose: bool = True) -> KernelLoad:
    """Load the exact Q's compiled kernel now, compiling it (and caching it) on first use.

    Idempotent: the second call in a process returns the first call's record at no cost. With
    ``verbose``, a compile (no cache entry found) is announced by one line on stderr.

    Returns:
        The :class:`KernelLoad` record of this process.
    """
    global _LOADED
    if _LOADED is not None:
        return _LOADED
    t0 = time.perf_counter()
    disp = _dispatcher()  # imports numba and quality.epa
    sig = kernel_arg_types()
    cached = is_cached()
    where = _cache_dir(disp)
    announce = verbose and cached is not True
    if announce:
        what = "compiling" if cached is False else "loading (or, on first use, compiling)"
        print(
            f"armhand: {what} the exact-Q kernel (once; cached in {where or 'no cache'}) ...",
            end="",
            file=sys.stderr,
            flush=True,
        )
    disp.compile(sig)  # loads from the cache when an entry matches, else compiles and saves
    seconds = time.perf_counter() - t0
    compiled = sum(disp.stats.cache_misses.values()) > 0
    if announce:
        print(f" done in {seconds:.1f} s", file=sys.stderr, flush=True)
    _LOADED = KernelLoad(seconds, compiled, where)
    return _LOADED


def loaded() -> KernelLoad | None:
    """The record of this process's load, or ``None`` while the kernel is not loaded."""
    return _LOADED


def ensure_loaded() -> float:
    """:func:`warm_up` if not done yet; the seconds spent in this call (0 once loaded)."""
    if _LOADED is not None:
        return 0.0
    return warm_up().seconds
