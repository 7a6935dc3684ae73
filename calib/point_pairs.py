"""Validated input of the point-set problem (2.5)-(2.6): corresponding camera and base points."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.validation import as_points, as_vector

__all__ = ["PointPairs", "check_spread"]


#: Points whose centred scatter has a second singular value below this fraction of the first are
#: treated as collinear (the rotation about their line is then undetermined).
RANK_TOL = 1e-6


def check_spread(name: str, points: FloatArray, weights: FloatArray | None = None) -> None:
    """Raise :class:`InputError` naming ``name`` when the points are coincident or collinear.

    A rigid transform is determined by the points only when their centred scatter matrix has rank
    >= 2 (at least three non-collinear points, the condition of [22, Theorem 1] quoted after
    (2.31)).
    """
    w = np.ones(len(points)) if weights is None else weights
    c = points - (w @ points) / w.sum()
    S = (c * w[:, None]).T @ c
    lam = np.linalg.eigvalsh(S)  # ascending
    scale = max(float(np.max(np.abs(points))), 1.0)
    if lam[2] <= (1e-12 * scale) ** 2:
        raise InputError(name, "points are coincident (a rank-deficient problem)")
    if lam[1] <= RANK_TOL**2 * lam[2]:
        raise InputError(name, "points are collinear (a rank-deficient problem)")


@dataclass(frozen=True)
class PointPairs:
    r"""Corresponding points ``camera[i] <-> base[i]`` (2.5), checked once on construction.

    Attributes:
        camera: ``(n, 3)`` points in the camera frame, :math:`\{{}^C X_i\}`, metres.
        base: ``(n, 3)`` the same physical points in the base frame, :math:`\{{}^B X_i\}`.
        weights: ``(n,)`` non-negative per-point weights (``None``: all equal).
    """

    camera: FloatArray
    base: FloatArray
    weights: FloatArray | None = None

    @classmethod
    def make(
        cls,
        camera: Any,
        base: Any,
        weights: Any = None,
        *,
        check_rank: bool = True,
        names: tuple[str, str] = ("camera", "base"),
    ) -> PointPairs:
        """Validate and build: >= 3 points each, equal counts, finite, not collinear/coincident.

        Args:
            camera: camera-frame points, ``(n, 3)``.
            base: base-frame points, ``(n, 3)``.
            weights: optional ``(n,)`` weights >= 0 with a positive sum.
            check_rank: also reject collinear or coincident points.
            names: field names used in error messages.

        Raises:
            InputError: naming the offending field.
        """
        C = as_points(names[0], camera, min_count=3)
        B = as_points(names[1], base, min_count=3)
        if len(C) != len(B):
            raise InputError(
                names[1], f"has {len(B)} points but {names[0]} has {len(C)}; expected equal counts"
            )
        w = None
        if weights is not None:
            w = as_vector("weights", weights, len(C))
            if np.any(w < 0):
                raise InputError("weights", "must be >= 0")
            if np.count_nonzero(w) < 3:
                raise InputError("weights", "need at least 3 points with positive weight")
        if check_rank:
            check_spread(names[0], C, w)
            check_spread(names[1], B, w)
        return cls(C, B, w)

    @property
    def n(self) -> int:
        """Number of point pairs."""
        return len(self.camera)

    def cost(self, R: FloatArray, t: FloatArray) -> float:
        """The cost (2.6): the (weighted) mean of ``|R c_i + t - b_i|^2``."""
        r = self.camera @ R.T + t - self.base
        sq = np.einsum("ij,ij->i", r, r)
        if self.weights is None:
            return float(sq.mean())
        return float(self.weights @ sq / self.weights.sum())
