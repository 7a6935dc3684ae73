"""Initial guesses ``(R_0, p_0)`` for the iterative solvers (Table 2.1, Table 2.4, Fig. 2.10)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from armhand.frames import random_rotation
from armhand.validation import as_choice, as_rotation, as_vector
from calib.kabsch import kabsch_rt
from calib.point_pairs import PointPairs

__all__ = ["INITS", "initial_guess"]

FloatArray = NDArray[np.float64]

#: Named initialisations: ``"random"`` (R_0 uniform on SO(3), p_0 = 0, Table 2.1), ``"svd"`` (the
#: closed form, Table 2.4) and ``"identity"`` (R_0 = I, p_0 = 0).
INITS = ("random", "svd", "identity")


def initial_guess(
    pairs: PointPairs,
    init: str = "random",
    R0: Any = None,
    p0: Any = None,
    rng: np.random.Generator | int | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Return ``(R_0, p_0)``: explicit ``R0``/``p0`` override the named ``init`` part by part.

    Args:
        pairs: the validated point pairs (used by ``"svd"``).
        init: one of :data:`INITS`.
        R0: explicit initial rotation (3x3), or ``None``.
        p0: explicit initial translation (3,), or ``None``.
        rng: generator or seed for ``"random"``.

    Raises:
        InputError: unknown ``init`` or a malformed ``R0``/``p0``.
    """
    init = as_choice("init", init, list(INITS))
    if init == "svd":
        R, p = kabsch_rt(pairs.camera, pairs.base, pairs.weights)
    elif init == "random":
        R, p = random_rotation(np.random.default_rng(rng)), np.zeros(3)
    else:
        R, p = np.eye(3), np.zeros(3)
    if R0 is not None:
        R = as_rotation("R0", R0)
    if p0 is not None:
        p = as_vector("p0", p0, 3)
    return np.array(R, dtype=float), np.array(p, dtype=float)
