"""The result of every IK method: :class:`IKResult` (one type for ``qp`` and the thesis' solvers).

Statuses (one vocabulary with ``calib`` and ``quality``: ``converged``, ``max_iterations``,
``max_time``, ...; see :data:`STATUSES`):

* ``"converged"``: every finger within the position and normal tolerances (``success``), and,
  for the ``qp`` method, every joint (the virtual one included) within its limits and every
  distance constraint met;
* ``"max_iterations"``: the iteration cap ran out (of the last attempt, with restarts);
* ``"max_time"``: the time budget ran out;
* ``"infeasible"``: no configuration can meet the target (e.g. a point beyond the arm's reach,
  decided before iterating), or the constraints admit no step;
* ``"local_minimum"``: the iterates stopped moving away from the target (a stall), and no
  restart was left to try.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.status import CONVERGED, INFEASIBLE, LOCAL_MINIMUM, MAX_ITERATIONS, MAX_TIME

__all__ = ["IKResult", "PhaseTrace", "STATUSES"]


#: every status an IK method may report (module docstring), from the shared vocabulary
#: :data:`armhand.core.status.STATUSES`
STATUSES = (CONVERGED, MAX_ITERATIONS, MAX_TIME, INFEASIBLE, LOCAL_MINIMUM)


@dataclass(frozen=True)
class PhaseTrace:
    """The configurations one phase went through (for the viewer's animation).

    Attributes:
        name: ``"thumb_first"`` (Alg. 4.1), ``"closed_chain"`` (Section 4.6), ...
        configurations: ``(k, nq)`` physical joint vectors, the phase's start first.
        virtual_angles: ``(k,)`` the virtual joint's angle at each (0 on the physical model).
        attempt: the restart this phase belongs to (0: the start ``q0``).
    """

    name: str
    configurations: FloatArray
    virtual_angles: FloatArray
    attempt: int = 0

    def to_json(self) -> dict[str, Any]:
        """``{"name", "attempt", "configurations", "virtual_angles"}``."""
        return {
            "name": self.name,
            "attempt": int(self.attempt),
            "configurations": np.asarray(self.configurations).tolist(),
            "virtual_angles": np.asarray(self.virtual_angles).tolist(),
        }


@dataclass(frozen=True)
class IKResult:
    """One IK solve (see the module docstring for ``status``).

    Attributes:
        success: every finger within tolerance (and, for ``qp``, within every limit).
        status: one of :data:`STATUSES`.
        q: the physical joint vector found (``robot.nq`` values; KUKA-Barrett in the thesis' order
            a1..a7, f11, f12, ab, f22, f23, f32, f33); the best attempt's when none succeeded.
        virtual_angle: the virtual thumb joint's angle at the end (rad; 0 if never used).
        position_errors_m: ``(F,)`` ``||p_i(q) - p_id||`` per finger, thumb first (pad
            contacts: the pad centre's error, :class:`armhand.ik.contact.PadContact`).
        normal_errors_rad: ``(F,)`` angle between ``n_i(q)`` and ``n_id`` (4.17) per finger
            (pad contacts: the angle beyond the pad cone).
        iterations: iterations over all phases and attempts.
        restarts: attempts after the first (random restarts).
        time_s: wall time of the whole solve.
        method: the method's registry name.
        min_distances: obstacle name -> the smallest signed distance of any checked robot
            geometry to it at ``q``, and ``"self"`` -> the smallest over the robot's active
            self-collision pairs (m; empty without an environment).
        trace: the phases' configurations (empty unless the trace was requested).
        reason: a line on what happened (e.g. why a target is infeasible).
        within_limits: whether ``q`` lies within every physical joint limit (``qp`` requires it
            for ``success``; the thesis' solvers ignore joint limits, as the thesis does, and
            report it here).
        contact_angles_rad: ``(F,)`` the angle between ``n_i(q)`` and ``n_id`` itself (equal
            to ``normal_errors_rad`` for point contacts; ``None``: not recorded).
        pad_cone_rad: the pad cone of rolling pad contacts (``None``: point contacts).
    """

    success: bool
    status: str
    q: FloatArray
    virtual_angle: float
    position_errors_m: FloatArray
    normal_errors_rad: FloatArray
    iterations: int
    restarts: int
    time_s: float
    method: str
    min_distances: dict[str, float] = field(default_factory=dict)
    trace: tuple[PhaseTrace, ...] = ()
    reason: str = ""
    within_limits: bool = True
    contact_angles_rad: FloatArray | None = None
    pad_cone_rad: float | None = None

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"unknown IK status {self.status!r}; expected one of {STATUSES}")

    @property
    def max_position_error_m(self) -> float:
        """The largest finger position error (m)."""
        return float(np.max(self.position_errors_m))

    @property
    def max_normal_error_rad(self) -> float:
        """The largest finger normal error (rad)."""
        return float(np.max(self.normal_errors_rad))

    @property
    def min_distance(self) -> float:
        """The smallest entry of :attr:`min_distances` (``inf`` without an environment)."""
        return min(self.min_distances.values(), default=float("inf"))

    def to_json(self, trace: bool = False) -> dict[str, Any]:
        """The JSON record: ``success``, ``status``, ``q``, ``virtual_angle``,
        ``position_errors_m``, ``normal_errors_rad``, ``iterations``, ``restarts``, ``time_s``,
        ``method``, ``min_distances``, ``reason``, ``within_limits``, ``contact_angles_rad``,
        ``pad_cone_rad`` (and ``trace`` when asked)."""
        out: dict[str, Any] = {
            "success": bool(self.success),
            "status": self.status,
            "q": np.asarray(self.q, dtype=float).tolist(),
            "virtual_angle": float(self.virtual_angle),
            "position_errors_m": np.asarray(self.position_errors_m, dtype=float).tolist(),
            "normal_errors_rad": np.asarray(self.normal_errors_rad, dtype=float).tolist(),
            "iterations": int(self.iterations),
            "restarts": int(self.restarts),
            "time_s": float(self.time_s),
            "method": self.method,
            "min_distances": {k: float(v) for k, v in self.min_distances.items()},
            "reason": self.reason,
            "within_limits": bool(self.within_limits),
            "contact_angles_rad": (
                None
                if self.contact_angles_rad is None
                else np.asarray(self.contact_angles_rad, dtype=float).tolist()
            ),
            "pad_cone_rad": None if self.pad_cone_rad is None else float(self.pad_cone_rad),
        }
        if trace:
            out["trace"] = [t.to_json() for t in self.trace]
        return out
