"""The one vocabulary of solver statuses and caps, shared by every package.

Every result type (``quality.QualityResult``, ``calib.Registration``, ``armhand.ik.IKResult``)
carries a ``status`` from :data:`STATUSES` and checks it on construction (:func:`check_status`),
so a status means the same thing wherever it is printed. The caps every iterative solver takes
are named the same way everywhere: ``max_iterations`` (an iteration cap) and ``time_budget_s`` (a
wall-time cap in seconds; a run stopped by it says ``max_time``; a converged result never depends
on it).
"""

from __future__ import annotations

from enum import Enum

__all__ = [
    "Status",
    "STATUSES",
    "check_status",
    "CONVERGED",
    "MAX_ITERATIONS",
    "MAX_TIME",
    "INFEASIBLE",
    "LOCAL_MINIMUM",
    "DIVERGED",
    "STALLED",
    "INCONSISTENT",
    "CAPACITY",
    "NOT_FORCE_CLOSURE",
    "RANK_DEFICIENT",
    "NUMERICAL_ERROR",
    "CLOSED_FORM",
]


class Status(str, Enum):
    """Every status a result may carry. A member is its own lower-case name as a ``str``
    (``Status.CONVERGED == "converged"``; JSON writes it as that string, ``str`` and f-strings
    print it), so results compare and print the same whether a caller uses the enum or the
    text."""

    CONVERGED = "converged"
    CLOSED_FORM = "closed_form"
    MAX_ITERATIONS = "max_iterations"
    MAX_TIME = "max_time"
    INFEASIBLE = "infeasible"
    LOCAL_MINIMUM = "local_minimum"
    DIVERGED = "diverged"
    STALLED = "stalled"
    INCONSISTENT = "inconsistent"
    CAPACITY = "capacity"
    NOT_FORCE_CLOSURE = "not_force_closure"
    RANK_DEFICIENT = "rank_deficient"
    NUMERICAL_ERROR = "numerical_error"

    def __str__(self) -> str:
        return str(self.value)

    def __format__(self, spec: str) -> str:
        return format(str(self.value), spec)


CONVERGED = Status.CONVERGED
MAX_ITERATIONS = Status.MAX_ITERATIONS
MAX_TIME = Status.MAX_TIME
INFEASIBLE = Status.INFEASIBLE
LOCAL_MINIMUM = Status.LOCAL_MINIMUM
DIVERGED = Status.DIVERGED
STALLED = Status.STALLED
INCONSISTENT = Status.INCONSISTENT
CAPACITY = Status.CAPACITY
NOT_FORCE_CLOSURE = Status.NOT_FORCE_CLOSURE
RANK_DEFICIENT = Status.RANK_DEFICIENT
NUMERICAL_ERROR = Status.NUMERICAL_ERROR
CLOSED_FORM = Status.CLOSED_FORM

#: Every status a result may carry, with its meaning.
STATUSES: dict[str, str] = {
    CONVERGED: "the solver's stopping test passed at its stated tolerance",
    CLOSED_FORM: "solved exactly in closed form (no iterations)",
    MAX_ITERATIONS: "stopped at the iteration cap (max_iterations) before converging",
    MAX_TIME: "stopped at the wall-time cap (time_budget_s) before converging",
    INFEASIBLE: "no solution exists (e.g. a target out of reach) or the constraints conflict",
    LOCAL_MINIMUM: "a local method ended far above the noise level or the tolerance",
    DIVERGED: "the iterate overflowed; the last finite one is returned",
    STALLED: "no further progress was possible before the tolerance was met",
    INCONSISTENT: "the expanding polytope lost local convexity (numerical breakdown)",
    CAPACITY: "a size cap (points, facets) was reached before converging",
    NOT_FORCE_CLOSURE: "Q = 0: the grasp's wrench set does not contain the origin in its interior",
    RANK_DEFICIENT: "Q = 0: the grasp matrix has rank below 6",
    NUMERICAL_ERROR: "a numerical library failed on the input (e.g. Qhull on every joggle)",
}


def check_status(status: str, where: str = "status") -> str:
    """``status`` if it is in :data:`STATUSES`; otherwise ``ValueError`` naming ``where``."""
    if status not in STATUSES:
        raise ValueError(f"{where}: unknown status {status!r}; expected one of {list(STATUSES)}")
    return status
