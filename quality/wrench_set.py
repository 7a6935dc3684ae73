"""Support function of the exact (coupled) grasp wrench set, per contact and for the grasp.

Contact ``i`` can apply the wrenches (thesis 3.7 with normal force at most 1)::

    W_i = {G_i f | f in FC_i, fn <= 1}

a 3-D (hard) or 4-D (soft) set inside 6-D wrench space: the torque is ``(p_i - c) x f`` for the
SAME force ``f`` (erratum 1: not the product ``F_i x T_i`` of Chapter 3). Its support function has a
closed form. With ``a = G_i^T u = [a1, a2, an(, at)]`` (the direction ``u`` seen in contact
coordinates)::

    h_i(u) = max_{f in W_i} u . w = max(0, an + mu sqrt(a1^2 + a2^2) (+ gamma |at|))

attained at ``f = 0`` when the bracket is negative, else at ``fn = 1``,
``[f1, f2] = mu [a1, a2] / |[a1, a2]|`` (and ``ft = gamma sign(at)``).

The grasp wrench sets of Ferrari and Canny are then

* L-inf (3.8), every normal force <= 1: ``W = W_1 (+) ... (+) W_N`` (Minkowski sum), so
  ``h(u) = sum_i h_i(u)`` and the support point is the sum of the contacts' support points;
* L1 (3.9), sum of normal forces <= 1: ``W = conv(W_1 u ... u W_N)``, so ``h(u) = max_i h_i(u)``
  and the support point is the maximising contact's.

Since ``0`` lies in every ``W_i``, ``Q = min_{|u|=1} h(u) >= 0`` is the distance from the origin to
the boundary of ``W`` (3.10), zero exactly when the grasp is not force closure.
"""

from __future__ import annotations

from typing import Literal, cast

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.validation import as_choice
from quality.grasp import Grasp
from quality.grasp_matrix import grasp_matrices

__all__ = ["Metric", "METRICS", "check_metric", "WrenchSet"]


#: ``"linf"``: every normal force <= 1 (Minkowski sum, 3.8); ``"l1"``: their sum <= 1 (3.9).
Metric = Literal["linf", "l1"]
METRICS: tuple[str, ...] = ("linf", "l1")


def check_metric(name: str, value: object) -> Metric:
    """Return ``value`` if it is ``"linf"`` or ``"l1"``, else raise :class:`InputError`."""
    return cast(Metric, as_choice(name, value, METRICS))


class WrenchSet:
    """The exact grasp wrench set of a grasp, queried through its support function.

    Args:
        grasp: the grasp.
        metric: ``"linf"`` (Minkowski sum) or ``"l1"`` (convex hull of the union).
    """

    def __init__(self, grasp: Grasp, metric: Metric = "linf") -> None:
        self.grasp = grasp
        self.metric: Metric = check_metric("metric", metric)
        self.G = grasp_matrices(grasp)  # (N, 6, k)
        self.N, _, self.k = self.G.shape
        # (6, N*k) so that one matrix product gives every contact's coordinates of u.
        self._Gflat = np.ascontiguousarray(self.G.transpose(1, 0, 2).reshape(6, self.N * self.k))
        self.mu = grasp.mu
        self.gamma = grasp.gamma if grasp.contact == "soft" else 0.0

    def contact_support(self, U: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Per-contact support values and forces for directions ``U`` (``(M, 6)``).

        Returns:
            ``h`` of shape ``(M, N)`` (``h[j, i] = h_i(U[j])``) and the maximising contact-frame
            forces ``F`` of shape ``(M, N, k)``.
        """
        Um = np.asarray(U, dtype=float).reshape(-1, 6)
        A = (Um @ self._Gflat).reshape(len(Um), self.N, self.k)
        at = np.hypot(A[..., 0], A[..., 1])
        val = A[..., 2] + self.mu * at
        if self.k == 4:
            val = val + self.gamma * np.abs(A[..., 3])
        active = val > 0.0
        F = np.zeros_like(A)
        scale = np.where(at > 0.0, self.mu / np.where(at > 0.0, at, 1.0), 0.0) * active
        F[..., 0] = A[..., 0] * scale
        F[..., 1] = A[..., 1] * scale
        F[..., 2] = active
        if self.k == 4:
            F[..., 3] = self.gamma * np.sign(A[..., 3]) * active
        return np.maximum(val, 0.0), F

    def support(self, U: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Support values ``h(u)`` and support points ``s(u)`` (``u . s(u) = h(u)``).

        Args:
            U: ``(M, 6)`` directions (need not be unit; ``h`` is positively homogeneous).

        Returns:
            ``h`` of shape ``(M,)`` and ``s`` of shape ``(M, 6)``.
        """
        h, F = self.contact_support(U)
        W = np.einsum("idk,mik->mid", self.G, F)  # (M, N, 6) per-contact support wrenches
        if self.metric == "linf":
            return h.sum(axis=1), W.sum(axis=1)
        j = np.argmax(h, axis=1)
        rows = np.arange(len(h))
        return h[rows, j], W[rows, j]

    def value(self, U: ArrayLike) -> FloatArray:
        """Support values ``h(u)`` only for ``(M, 6)`` directions (cheaper than :meth:`support`)."""
        Um = np.asarray(U, dtype=float).reshape(-1, 6)
        A = (Um @ self._Gflat).reshape(len(Um), self.N, self.k)
        val = A[..., 2] + self.mu * np.hypot(A[..., 0], A[..., 1])
        if self.k == 4:
            val = val + self.gamma * np.abs(A[..., 3])
        h = np.maximum(val, 0.0)
        return h.sum(axis=1) if self.metric == "linf" else h.max(axis=1)
