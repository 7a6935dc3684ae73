"""The result of every Q-distance method (:class:`QualityResult`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from armhand.core.arrays import FloatArray
from armhand.core.status import CONVERGED, check_status

__all__ = ["QualityResult", "Q_UNITS"]


#: How Q values are stated wherever they are printed (thesis erratum 7).
Q_UNITS = "N per unit normal force (torque about the centre in N m, metres, no torque scaling)"


@dataclass
class QualityResult:
    """A Ferrari-Canny Q-distance with its certificate.

    Attributes:
        q: the value (newtons per unit normal force; torque in N m about the grasp centre).
        lower: certified lower bound (``lower <= Q``; for the thesis' method and Qhull-m this is
            the method's own value, see ``method``).
        upper: certified upper bound (``Q <= upper``).
        force_closure: the verdict (``q > 0``).
        iterations: solver iterations (polytope expansions, optimiser runs, ...).
        time_s: wall time of the computation (s).
        status: one of :data:`armhand.core.status.STATUSES` (``"converged"``,
            ``"not_force_closure"``, ``"rank_deficient"``, ``"max_iterations"``, ``"max_time"``,
            ``"stalled"``, ``"capacity"``, ...), checked on construction.
        weakest_wrench: unit 6-D wrench direction ``u`` (force; torque) the grasp resists least,
            ``h(u) = Q``; the boundary wrench nearest to the origin is ``q * u``.
        method: ``"exact"``, ``"cbf"``, ``"qhull-<m>"`` or ``"qhull-<m>-outer"``.
        metric: ``"linf"`` or ``"l1"``.
        details: method-specific values (e.g. the thesis' d1f, d1t, d2f, d2t).
    """

    q: float
    lower: float
    upper: float
    force_closure: bool
    iterations: int = 0
    time_s: float = 0.0
    status: str = CONVERGED
    weakest_wrench: FloatArray | None = None
    method: str = "exact"
    metric: str = "linf"
    details: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_status(self.status, "QualityResult.status")

    def to_json(self, full: bool = False) -> dict[str, Any]:
        """The record every method shares (``armhand quality --json``), in this order.

        ``{"status", "q", "lower", "upper", "force_closure", "time_s", "iterations",
        "weakest_wrench"}`` (the last a list of 6 floats or ``None``); ``full`` adds ``method``,
        ``metric`` and ``details``.
        """
        out: dict[str, Any] = {
            "status": self.status,
            "q": float(self.q),
            "lower": float(self.lower),
            "upper": float(self.upper),
            "force_closure": bool(self.force_closure),
            "time_s": float(self.time_s),
            "iterations": int(self.iterations),
            "weakest_wrench": None
            if self.weakest_wrench is None
            else [float(x) for x in self.weakest_wrench],
        }
        if full:
            out.update(
                method=self.method,
                metric=self.metric,
                details={k: v if isinstance(v, str) else float(v) for k, v in self.details.items()},
            )
        return out
