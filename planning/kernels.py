"""Loading the compiled kernels before a planner's clock starts (:func:`prepare_kernels`)."""

from __future__ import annotations

import functools

__all__ = ["prepare_kernels"]


def prepare_kernels() -> None:
    """Load (or, on first use, compile and cache: the exact Q's compile is announced on
    stderr) every compiled kernel a plan uses: each registered IK method's preparation
    (:data:`armhand.ik.problem.PREPARE`) and the exact Q's (:func:`quality.kernel.warm_up`).
    Every planner calls it before its budget starts, so a first plan after installing gives
    the answer of the second (idempotent: free once loaded).

    On a first run with a second core the exact Q's kernel compiles in a second process
    (:func:`quality.kernel.compile_in_background`) while the IK's compile here: 28 s instead
    of 44 s on a 2-core machine (``NUMBA_CACHE_DIR`` set to an empty folder, both measured).
    """
    from armhand.ik.problem import PREPARE
    from armhand.ik.solve import available_methods
    from quality.kernel import compile_in_background, ensure_loaded

    background = compile_in_background()
    available_methods()
    for prepare in PREPARE.values():
        prepare()
    _prepare_object_kernels()
    if background is not None:
        background.wait()
    ensure_loaded()


@functools.cache
def _prepare_object_kernels() -> None:
    """The object model's compiled kernels (:func:`armhand.core.objects.parts.union_depths`),
    announced like the others when they compile (once per process)."""
    from armhand.core.compiled import load
    from armhand.core.objects import parts

    load("object kernels", parts.kernel_calls())
