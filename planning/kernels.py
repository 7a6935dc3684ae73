"""Loading the compiled kernels before a planner's clock starts (:func:`prepare_kernels`)."""

from __future__ import annotations

__all__ = ["prepare_kernels"]


def prepare_kernels() -> None:
    """Load (or, on first use, compile and cache: the exact Q's compile is announced on
    stderr) every compiled kernel a plan uses: each registered IK method's preparation
    (:data:`armhand.ik.problem.PREPARE`) and the exact Q's (:func:`quality.kernel.warm_up`).
    Every planner calls it before its budget starts, so a first plan after installing gives
    the answer of the second (idempotent: free once loaded)."""
    from armhand.ik.problem import PREPARE
    from armhand.ik.solve import available_methods
    from quality.kernel import ensure_loaded

    available_methods()
    for prepare in PREPARE.values():
        prepare()
    ensure_loaded()
