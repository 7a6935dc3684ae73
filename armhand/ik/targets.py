"""The IK's input: one desired contact point and contact normal per finger (:class:`GraspTarget`).

Points are in metres in the robot base frame; normals are the fingertip **push directions**, i.e.
the inward object normals at the contacts (the direction of :attr:`robots.configuration.
Configuration.normals`), unit length. Fingers are in the robot's order, thumb first.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.validation import as_array

if TYPE_CHECKING:
    from robots.arm_hand import ArmHand

__all__ = ["GraspTarget", "as_target"]


#: allowed deviation of a normal's length from 1
UNIT_TOL = 1e-6


@dataclass(frozen=True)
class GraspTarget:
    """Desired contacts, one per finger, thumb first (validated on construction).

    Args:
        points: ``(F, 3)`` contact points (m, base frame).
        normals: ``(F, 3)`` unit push directions (inward object normals).
        field: the name used in error messages (e.g. ``"targets[3]"`` for a file's 4th entry).

    Raises:
        InputError: naming ``<field>.points`` / ``<field>.normals[i]``: wrong shape, NaN or
            infinite values, a zero or non-unit normal, different finger counts.
    """

    points: FloatArray
    normals: FloatArray
    field: str = "targets"

    def __post_init__(self) -> None:
        f = self.field
        P = as_array(f"{f}.points", self.points, (None, 3))
        N = as_array(f"{f}.normals", self.normals, (None, 3))
        if P.shape[0] == 0:
            raise InputError(f"{f}.points", "expected one point per finger, got none")
        if N.shape[0] != P.shape[0]:
            raise InputError(
                f"{f}.normals", f"expected {P.shape[0]} normals (one per point), got {N.shape[0]}"
            )
        norms = np.linalg.norm(N, axis=1)
        for i, nrm in enumerate(norms):
            if nrm < 1e-12:
                raise InputError(f"{f}.normals[{i}]", "is a zero vector; expected a unit vector")
            if abs(nrm - 1.0) > UNIT_TOL:
                raise InputError(f"{f}.normals[{i}]", f"has norm {nrm:.6g}; expected a unit vector")
        object.__setattr__(self, "points", P.copy())
        object.__setattr__(self, "normals", N.copy())

    @property
    def n_fingers(self) -> int:
        """Number of fingers ``F``."""
        return int(self.points.shape[0])

    def check_robot(self, robot: ArmHand) -> GraspTarget:
        """``self`` if it has one contact per finger of ``robot``, else an :class:`InputError`."""
        F = len(robot.fingers)
        if self.n_fingers != F:
            names = ", ".join(fg.name for fg in robot.fingers)
            raise InputError(
                f"{self.field}.points",
                f"expected {F} contacts for {robot.name} ({names}), got {self.n_fingers}",
            )
        return self

    @classmethod
    def from_configuration(cls, robot: ArmHand, q: ArrayLike) -> GraspTarget:
        """The contacts of ``robot`` at ``q`` (forward kinematics): a reachable target."""
        fk = robot.forward_kinematics(q)
        n = fk.normals / np.linalg.norm(fk.normals, axis=1, keepdims=True)
        return cls(fk.positions, n)

    @classmethod
    def from_dict(cls, data: Any, field: str = "targets") -> GraspTarget:
        """From ``{"points": [[x, y, z], ...], "normals": [...]}`` (the target file's entry)."""
        if not isinstance(data, Mapping):
            raise InputError(field, f"expected an object with points and normals, got {data!r}")
        for key in ("points", "normals"):
            if key not in data:
                raise InputError(f"{field}.{key}", "is missing")
        return cls(data["points"], data["normals"], field)

    def errors(self, positions: ArrayLike, normals: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Per-finger ``||p_i - p_id||`` (m) and ``angle(n_i, n_id)`` (rad, (4.17)) of contacts."""
        from armhand.ik.tasks.normal import normal_angle

        P = np.asarray(positions, dtype=float)
        N = np.asarray(normals, dtype=float)
        pos = np.linalg.norm(P - self.points, axis=1)
        ang = np.array([normal_angle(a, b) for a, b in zip(N, self.normals)])
        return pos, ang

    def to_dict(self) -> dict[str, Any]:
        """The JSON form ``{"points", "normals"}``."""
        return {"points": self.points.tolist(), "normals": self.normals.tolist()}


def as_target(robot: ArmHand, targets: GraspTarget | Mapping[str, Any]) -> GraspTarget:
    """``targets`` (a :class:`GraspTarget` or its dict form) as a :class:`GraspTarget` with
    one contact per finger of ``robot`` (else an :class:`InputError`)."""
    target = targets if isinstance(targets, GraspTarget) else GraspTarget.from_dict(targets)
    return target.check_robot(robot)
