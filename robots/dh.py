"""Standard Denavit-Hartenberg parameters (Appendix B of the thesis).

The DH matrix is the standard one (thesis (B.1) with its typos corrected, erratum 3)::

    T(alpha, a, theta, d) = Rz(theta) Tz(d) Tx(a) Rx(alpha)
      = [[ct, -st ca,  st sa, a ct],
         [st,  ct ca, -ct sa, a st],
         [ 0,     sa,     ca,    d],
         [ 0,      0,      0,    1]]
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from armhand.core.arrays import FloatArray

__all__ = ["DHRow", "dh_matrix", "rot_z", "chain_transform"]


@dataclass(frozen=True)
class DHRow:
    """One row of a standard DH table.

    Attributes:
        alpha: link twist (rad).
        a: link length (m).
        d: link offset (m).
        theta_offset: constant part of theta (rad); theta = q + theta_offset for a joint row.
        joint: name of the revolute joint whose value is the variable part of theta, or ``None``
            for a fixed row.
        mimic: for a joint row, the joint whose value this joint copies (e.g. the Barrett spread),
            so that it adds no degree of freedom.
        segments: collision capsules carried by this row's link, each ``((x0, y0, z0), (x1, y1,
            z1), radius)`` in the frame ``Rz(theta)`` of the row (before ``Tz(d) Tx(a) Rx(alpha)``).
    """

    alpha: float
    a: float
    d: float
    theta_offset: float = 0.0
    joint: str | None = None
    mimic: str | None = None
    segments: tuple[tuple[tuple[float, float, float], tuple[float, float, float], float], ...] = (
        field(default=())
    )


def rot_z(theta: float) -> FloatArray:
    """Homogeneous rotation about z."""
    c, s = np.cos(theta), np.sin(theta)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def dh_matrix(alpha: float, a: float, theta: float, d: float) -> FloatArray:
    """The standard DH matrix ``Rz(theta) Tz(d) Tx(a) Rx(alpha)`` (thesis (B.1), corrected)."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def chain_transform(rows: tuple[DHRow, ...], values: dict[str, float]) -> FloatArray:
    """Product of the DH matrices of ``rows`` with joint values looked up by name."""
    T = np.eye(4)
    for r in rows:
        q = 0.0
        if r.joint is not None:
            q = values[r.mimic or r.joint]
        T = T @ dh_matrix(r.alpha, r.a, q + r.theta_offset, r.d)
    return T
