"""Loading the compiled kernel of the exact Q (:func:`quality.epa.run_epa`) once per process.

numba compiles the kernel on first use and caches the machine code (``cache=True``) in
``quality/__pycache__`` (numba's per-user cache directory when that folder is read-only, or
``NUMBA_CACHE_DIR``); a later process only loads it. Compiling takes about 25 s on a 2-core machine,
loading (with numba's import) a fraction of a second. :func:`warm_up` does either explicitly, and
:func:`ensure_loaded` does it the first time :func:`quality.exact.exact_quality` needs the kernel,
so that this one-time cost is reported apart from any grasp's solve time
(``details["load_s"]`` of that grasp's result) instead of inside it.

Whether a cache entry exists is read from numba's cache index (the key numba itself looks up:
signature, CPU, bytecode hash; the index is void once ``quality/epa.py`` changes), not guessed
from timing. When none is found, one line on stderr says that the kernel is being compiled.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["KernelLoad", "warm_up", "ensure_loaded", "loaded", "is_cached", "kernel_arg_types",
           "Background", "compile_in_background"]  # fmt: skip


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
    """Whether numba's cache holds the kernel for this CPU and this source (``None``: unknown;
    :func:`armhand.core.compiled.is_cached`)."""
    from armhand.core.compiled import is_cached as cached

    return cached(_dispatcher(), _sample_args())


def warm_up(verbose: bool = True) -> KernelLoad:
    """Load the exact Q's compiled kernel now, compiling it (and caching it) on first use.

    Idempotent: the second call in a process returns the first call's record at no cost. With
    ``verbose``, a compile (no cache entry found) is announced by one line on stderr
    (:func:`armhand.core.compiled.announced`).

    Returns:
        The :class:`KernelLoad` record of this process.
    """
    global _LOADED
    if _LOADED is not None:
        return _LOADED
    from armhand.core.compiled import announced

    t0 = time.perf_counter()
    disp = _dispatcher()  # imports numba and quality.epa
    with announced("exact-Q kernel", [(disp, _sample_args())], verbose) as record:
        disp.compile(kernel_arg_types())  # loads a matching cache entry, else compiles, saves
    compiled = sum(disp.stats.cache_misses.values()) > 0
    _LOADED = KernelLoad(time.perf_counter() - t0, compiled, record["cache_dir"])
    return _LOADED


@dataclass
class Background:
    """A compile of the kernel in a second process (:func:`compile_in_background`)."""

    process: Any  # subprocess.Popen
    started: float

    def wait(self, timeout_s: float = 600.0) -> bool:
        """Wait for it (at most ``timeout_s``; then it is stopped), saying so on stderr;
        whether it wrote the cache entry (else :func:`warm_up` compiles in this process)."""
        import subprocess
        import sys

        print("armhand: waiting for the exact-Q kernel's compile ...", end="", file=sys.stderr,
              flush=True)  # fmt: skip
        try:
            self.process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        done = self.process.returncode == 0 and is_cached() is True
        took = time.perf_counter() - self.started
        print(f" {'done' if done else 'failed'} ({took:.1f} s since it started)",
              file=sys.stderr, flush=True)  # fmt: skip
        return done


def compile_in_background() -> Background | None:
    """Start compiling the kernel into numba's cache in a second process when it is not
    cached and this machine has a second core, so that other kernels compile meanwhile
    (:func:`planning.kernels.prepare_kernels`); ``None`` when there is nothing to do or no
    second process can start. Announced on stderr; :meth:`Background.wait` waits for it."""
    import os
    import subprocess
    import sys

    if _LOADED is not None or (os.cpu_count() or 1) < 2 or is_cached() is not False:
        return None
    from armhand.core.compiled import cache_dir

    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    code = "from quality.kernel import warm_up; warm_up(verbose=False)"
    try:
        proc = subprocess.Popen([sys.executable, "-c", code], env=env,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    except OSError:
        return None
    where = cache_dir(_dispatcher()) or "no cache"
    print(f"armhand: compiling the exact-Q kernel in a second process (once; cached in {where})",
          file=sys.stderr, flush=True)  # fmt: skip
    return Background(proc, time.perf_counter())


def loaded() -> KernelLoad | None:
    """The record of this process's load, or ``None`` while the kernel is not loaded."""
    return _LOADED


def ensure_loaded() -> float:
    """:func:`warm_up` if not done yet; the seconds spent in this call (0 once loaded)."""
    if _LOADED is not None:
        return 0.0
    return warm_up().seconds
