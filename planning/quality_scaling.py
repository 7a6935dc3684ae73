r"""The thesis' scaled grasp quality (5.3): Q-distance scaled by the accuracy of the IK solution.

For a grasp of ``n_c`` contacts whose IK left position errors ``e_ip`` and normal errors
``e_io`` (``i = 1..n_c``):

    Q_scaled = sum_i (w_ip + w_io) / (2 n_c) * Q_unscaled                         (5.3a)
    w_ip = 1 - e_ip / eps_p^Q,     w_io = 1 - e_io / eps_o^Q                        (5.3b)

with Table 5.1's thresholds ``eps_p^Q = 20 mm`` and ``eps_o^Q = 26.5 deg``. A contact whose
error exceeds its threshold gets a **negative** weight and lowers the quality (erratum 5:
kept, it is how the thesis penalises infeasible contacts), so ``Q_scaled`` can be negative;
``Q_scaled <= Q_unscaled`` whenever ``Q_unscaled >= 0`` (every weight is at most 1), which is
why QT.4 (``Q_unscaled >= t_Q``) may screen a grasp before its IK.

Units: as ``Q_unscaled`` (erratum 7: newtons per unit normal force, torques about the
object's centroid in metres); errors in metres and radians.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armhand.core.errors import InputError
from armhand.core.validation import as_array

__all__ = ["EPS_P_Q", "EPS_O_Q", "T_Q", "scaling_weights", "scaled_quality"]

FloatArray = NDArray[np.float64]

#: Table 5.1: the position error threshold of (5.3b) (m)
EPS_P_Q = 0.020
#: Table 5.1: the orientation error threshold of (5.3b) (rad; 26.5 degrees)
EPS_O_Q = float(np.deg2rad(26.5))
#: Tables 5.1-5.2: the quality threshold t_Q
T_Q = 2.5e-4


def scaling_weights(
    position_errors: ArrayLike,
    normal_errors: ArrayLike,
    eps_p: float = EPS_P_Q,
    eps_o: float = EPS_O_Q,
) -> tuple[FloatArray, FloatArray]:
    """``(w_p, w_o)`` of (5.3b), one per contact (negative beyond a threshold).

    Raises:
        InputError: errors that are not finite non-negative vectors of the same length, or a
            threshold that is not positive.
    """
    e_p = as_array("position_errors", position_errors, (None,))
    e_o = as_array("normal_errors", normal_errors, (None,))
    if e_p.shape[0] == 0:
        raise InputError("position_errors", "expected one error per contact, got none")
    if e_o.shape != e_p.shape:
        raise InputError(
            "normal_errors", f"expected {e_p.shape[0]} errors (one per contact), got {e_o.shape[0]}"
        )
    for name, e in (("position_errors", e_p), ("normal_errors", e_o)):
        if np.any(e < 0):
            raise InputError(name, "errors are distances and angles: expected values >= 0")
    for name, eps in (("eps_p", eps_p), ("eps_o", eps_o)):
        if not (np.isfinite(eps) and eps > 0):
            raise InputError(name, f"expected a positive threshold, got {eps}")
    return 1.0 - e_p / float(eps_p), 1.0 - e_o / float(eps_o)


def scaled_quality(
    q_unscaled: float,
    position_errors: ArrayLike,
    normal_errors: ArrayLike,
    eps_p: float = EPS_P_Q,
    eps_o: float = EPS_O_Q,
) -> float:
    """``Q_scaled`` of (5.3) (module docstring; negative weights kept, erratum 5)."""
    if not np.isfinite(q_unscaled):
        raise InputError("q_unscaled", f"expected a finite quality, got {q_unscaled}")
    w_p, w_o = scaling_weights(position_errors, normal_errors, eps_p, eps_o)
    return float((np.sum(w_p) + np.sum(w_o)) / (2 * w_p.shape[0]) * float(q_unscaled))
