"""Input checks with one-line errors that name the field (the single home for such checks).

Each function converts its input to a float ``numpy`` array and raises :class:`InputError` naming
``name`` when the shape is wrong, when a value is NaN or infinite, or when a stated property
(unit norm, rotation, positivity) does not hold.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError

__all__ = [
    "as_array",
    "as_vector",
    "as_points",
    "as_unit_vectors",
    "as_unit_vector",
    "as_rotation",
    "as_transform",
    "as_positive",
    "as_nonnegative",
    "as_opacity",
    "as_count",
    "as_int",
    "as_seed",
    "as_float",
    "as_choice",
]


def _shape_str(shape: Sequence[int | None]) -> str:
    return (
        "("
        + ", ".join("N" if s is None else str(s) for s in shape)
        + (",)" if len(shape) == 1 else ")")
    )


def as_array(name: str, value: Any, shape: Sequence[int | None] | None = None) -> FloatArray:
    """Return ``value`` as a finite float array, checking its shape (``None`` = any length)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(name, f"expected numbers, got {type(value).__name__} ({exc})") from None
    if shape is not None:
        if arr.ndim != len(shape) or any(
            s is not None and s != d for s, d in zip(shape, arr.shape)
        ):
            raise InputError(name, f"expected shape {_shape_str(shape)}, got {tuple(arr.shape)}")
    if not np.all(np.isfinite(arr)):
        raise InputError(name, "contains NaN or infinite values")
    return arr


def as_vector(name: str, value: Any, size: int | None = None) -> FloatArray:
    """Return a finite 1-D float array of length ``size`` (any length when ``None``)."""
    return as_array(name, value, (size,))


def as_points(name: str, value: Any, min_count: int = 1) -> FloatArray:
    """Return an ``(N, 3)`` finite array of points with ``N >= min_count``."""
    arr = as_array(name, value, (None, 3))
    if arr.shape[0] < min_count:
        raise InputError(name, f"expected at least {min_count} points, got {arr.shape[0]}")
    return arr


def as_unit_vectors(
    name: str, value: Any, tol: float = 1e-6, normalize: bool = False
) -> FloatArray:
    """Return an ``(N, 3)`` array of unit vectors.

    Args:
        name: field name for errors.
        value: the vectors.
        tol: allowed deviation of each norm from 1 when ``normalize`` is false.
        normalize: rescale non-zero vectors to unit length instead of rejecting them.
    """
    arr = as_array(name, value, (None, 3))
    norms = np.linalg.norm(arr, axis=1)
    bad = np.flatnonzero(norms < 1e-12)
    if bad.size:
        raise InputError(f"{name}[{bad[0]}]", "is a zero vector; expected a unit vector")
    if normalize:
        return arr / norms[:, None]
    off = np.flatnonzero(np.abs(norms - 1.0) > tol)
    if off.size:
        raise InputError(
            f"{name}[{off[0]}]", f"has norm {norms[off[0]]:.6g}; expected a unit vector"
        )
    return arr


def as_unit_vector(name: str, value: Any, tol: float = 1e-6, normalize: bool = False) -> FloatArray:
    """Return one unit 3-vector: ``value`` holds 3 numbers (shape ``(3,)`` or ``(1, 3)``),
    checked as the one row of :func:`as_unit_vectors` (whose errors name ``name[0]``)."""
    arr = as_array(name, value)
    if arr.size != 3:
        raise InputError(name, f"expected 3 numbers (one vector), got shape {tuple(arr.shape)}")
    return as_unit_vectors(name, arr.reshape(1, 3), tol, normalize)[0]


def as_rotation(name: str, value: Any, tol: float = 1e-6) -> FloatArray:
    """Return a 3x3 rotation matrix, checking orthonormality and ``det = +1``."""
    R = as_array(name, value, (3, 3))
    if np.linalg.norm(R.T @ R - np.eye(3)) > tol or np.linalg.det(R) < 0:
        raise InputError(name, "is not a rotation matrix (expected R^T R = I and det R = +1)")
    return R


def as_transform(name: str, value: Any, tol: float = 1e-6) -> FloatArray:
    """Return a 4x4 homogeneous rigid transform, checking its rotation block and last row."""
    T = as_array(name, value, (4, 4))
    as_rotation(f"{name} rotation block", T[:3, :3], tol)
    if np.linalg.norm(T[3] - np.array([0.0, 0.0, 0.0, 1.0])) > tol:
        raise InputError(name, "last row must be [0, 0, 0, 1]")
    return T


def as_positive(name: str, value: Any) -> float:
    """Return ``value`` as a finite float > 0."""
    x = as_array(name, value, ())
    if not x > 0:
        raise InputError(name, f"must be > 0, got {float(x)}")
    return float(x)


def as_opacity(name: str, value: Any) -> float:
    """Return ``value`` as an opacity in (0, 1]."""
    v = as_float(name, value)
    if not 0.0 < v <= 1.0:
        raise InputError(name, f"must be in (0, 1], got {v:g}")
    return v


def as_nonnegative(name: str, value: Any) -> float:
    """Return ``value`` as a finite float >= 0."""
    x = as_array(name, value, ())
    if not x >= 0:
        raise InputError(name, f"must be >= 0, got {float(x)}")
    return float(x)


def as_float(name: str, value: Any) -> float:
    """Return ``value`` (a number or its text) as a finite float."""
    return float(as_array(name, value, ()))


def as_int(name: str, value: Any, minimum: int | None = None, what: str | None = None) -> int:
    """Return ``value`` (an integer, or its decimal text) as an ``int >= minimum``.

    A float, even an integral one (``2.0``), a fraction (``"2.5"``) and a bool are refused:
    counts, seeds and indices are integers. ``what`` names the expectation in the error
    (default: ``an integer >= minimum``)."""
    expected = what or ("an integer" if minimum is None else f"an integer >= {minimum}")
    original = value
    if isinstance(value, str):
        try:
            value = int(value.strip())
        except ValueError:
            raise InputError(name, f"expected {expected}, got {original!r}") from None
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, np.integer))
        or (minimum is not None and value < minimum)
    ):
        raise InputError(name, f"expected {expected}, got {original!r}")
    return int(value)


def as_count(name: str, value: Any) -> int:
    """Return ``value`` (an integer, or its decimal text) as an ``int >= 1``."""
    return as_int(name, value, 1, "a positive integer")


def as_seed(name: str, value: Any) -> int:
    """Return a random seed (an integer, or its decimal text) as an ``int >= 0`` (what
    :func:`numpy.random.default_rng` takes as one integer)."""
    return as_int(name, value, 0, "an integer >= 0 (a seed)")


def as_choice(name: str, value: Any, choices: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``choices``, else an error listing them."""
    if isinstance(value, str) and value in choices:
        return value
    quoted = [f"'{c}'" for c in choices]
    listed = quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " or " + quoted[-1]
    raise InputError(name, f"expected {listed}, got {value!r}")
