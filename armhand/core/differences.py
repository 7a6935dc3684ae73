"""Central finite differences (one home for the Jacobian checks of the demo and the tests)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray

__all__ = ["central_jacobian"]


def central_jacobian(f: Callable[[FloatArray], Any], x: ArrayLike, h: float = 1e-6) -> FloatArray:
    """``(f(x + h e_k) - f(x - h e_k)) / (2 h)`` for each coordinate ``k`` of the vector ``x``,
    stacked along a new last axis (``f`` may return an array of any shape)."""
    x = np.asarray(x, dtype=float)
    cols = []
    for k in range(x.shape[0]):
        e = np.zeros(x.shape[0])
        e[k] = h
        cols.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * h))
    return np.stack(cols, axis=-1)
