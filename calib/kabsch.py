r"""Closed-form optimum of (2.6): Kabsch/Umeyama (erratum 2; the SVD start of Table 2.4).

With weights :math:`w_i \ge 0`, centroids :math:`\bar c = \sum w_i c_i / \sum w_i`, :math:`\bar b =
\sum w_i b_i / \sum w_i` and the cross-covariance :math:`H = \sum_i w_i (c_i - \bar c)(b_i - \bar
b)^\top = U S V^\top`, the minimiser of :math:`\sum_i w_i \|R c_i + t - b_i\|^2` over :math:`SO(3)
\times \mathbb{R}^3` is

.. math:: R = V \operatorname{diag}(1, 1, \det(V U^\top)) U^\top, \qquad t = \bar b - R \bar c,

the determinant factor being the reflection fix (Umeyama 1991).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.status import CLOSED_FORM
from calib.point_pairs import RANK_TOL, PointPairs, check_spread
from calib.result import Registration

__all__ = ["kabsch", "kabsch_rt", "rotation_from_cross_covariance"]


def kabsch_rt(
    camera: FloatArray, base: FloatArray, weights: FloatArray | None = None
) -> tuple[FloatArray, FloatArray]:
    """Unchecked closed form: ``(R, t)`` minimising the (weighted) cost (2.6).

    For validated input use :func:`kabsch`; this is the inner step of ICP, CPD and the pooled
    hand-eye solve.
    """
    if weights is None:
        mc = camera.mean(axis=0)
        mb = base.mean(axis=0)
        H = (camera - mc).T @ (base - mb)
    else:
        w = weights / weights.sum()
        mc = w @ camera
        mb = w @ base
        H = ((camera - mc) * w[:, None]).T @ (base - mb)
    R, _ = rotation_from_cross_covariance(H)
    return R, mb - R @ mc


def rotation_from_cross_covariance(H: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``R = V diag(1, 1, det(V U^T)) U^T`` from ``H = U S V^T``; also returns ``S``."""
    U, sv, Vt = np.linalg.svd(H)
    R = Vt.T @ U.T
    if np.linalg.det(R) < 0:  # reflection fix: flip the axis of the smallest singular value
        Vt = Vt.copy()
        Vt[2] *= -1.0
        R = Vt.T @ U.T
    return R, sv


def kabsch(camera: Any, base: Any, weights: Any = None) -> Registration:
    """Closed-form rigid registration ``base ~ R camera + t`` (Kabsch/Umeyama, the optimum of
    (2.6)).

    Args:
        camera: ``(n, 3)`` points in the camera frame, n >= 3, not collinear.
        base: ``(n, 3)`` corresponding points in the base frame.
        weights: optional ``(n,)`` non-negative weights (weighted least squares).

    Returns:
        A :class:`Registration` (iterations 0, status ``"closed_form"``).

    Raises:
        InputError: too few, mismatched, non-finite, collinear or coincident points.
    """
    t0 = time.perf_counter()
    pairs = PointPairs.make(camera, base, weights, check_rank=False)
    C, B, w = pairs.camera, pairs.base, pairs.weights
    if w is None:
        mc, mb = C.mean(axis=0), B.mean(axis=0)
        H = (C - mc).T @ (B - mb)
    else:
        wn = w / w.sum()
        mc, mb = wn @ C, wn @ B
        H = ((C - mc) * wn[:, None]).T @ (B - mb)
    R, sv = rotation_from_cross_covariance(H)
    if not sv[1] > RANK_TOL**2 * sv[0]:
        # rank(H) < 2: one set is collinear/coincident (named), or the sets are unrelated
        check_spread("camera", C, w)
        check_spread("base", B, w)
        raise InputError("base", "cross-covariance with camera is rank-deficient")
    t = mb - R @ mc
    rms = float(np.sqrt(pairs.cost(R, t)))
    return Registration(R, t, rms, 0, time.perf_counter() - t0, True, "kabsch", CLOSED_FORM, {})
