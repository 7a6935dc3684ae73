"""The array types every module annotates with (one home): ``FloatArray`` (``float64``) and
``IntArray`` (``int64``) and ``BoolArray`` numpy arrays of any shape."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["FloatArray", "IntArray", "BoolArray"]

#: A numpy array of ``float64`` (its shape is stated where it is used).
FloatArray = NDArray[np.float64]
#: A numpy array of ``int64``.
IntArray = NDArray[np.int64]
#: A numpy array of booleans (a mask).
BoolArray = NDArray[np.bool_]
