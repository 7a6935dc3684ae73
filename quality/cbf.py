"""The thesis' method: the continuous boundary formulation (CBF), Algorithm 3.1.

Chapter 3 models each contact's wrench set as the Cartesian product ``F_i x T_i`` of a force cone
``F_i = R_i LC`` (3.12) and a torque set ``T_i = S_i R_i LC (+ n_i t)`` (3.13, 3.14), so that (3.17)
``W = (+)F_i x (+)T_i`` and (3.18)-(3.19), (3.39)-(3.43)::

    Q_cbf = sqrt(2 min(d1f + d1t, d2f + d2t))                                          (3.39)
    d1f = min_{f in bd((+)F_i)} |f|^2/2     (3.44, trigonometric: solved with scipy, multi-start)
    d1t = min_{t in (+)T_i}     |t|^2/2     (3.45 HF / 3.46 SF, an SOCP: clarabel)
    d2f = min_{f in (+)F_i}     |f|^2/2     (3.47, an SOCP: clarabel)
    d2t = min_{t in bd((+)T_i)} |t|^2/2     (3.48 HF / 3.49 SF, trigonometric: scipy, multi-start)

with the normal components bounded below by ``eps = 1e-3`` in the SOCPs to exclude the trivial
solution (the Remark after 3.49), and cone height ``h = 1``.

**This is an upper bound on the true Q, not Q** (thesis erratum 1): the torque of a contact is
``(p_i - c) x f_i`` for the same ``f_i``, so the true ``W_i`` is a 3-D set strictly inside
``F_i x T_i``. Because the true set is contained in the product, ``Q <= Q_product <= Q_cbf``
(``d1t, d2f >= 0``, and a local minimum of d1f or d2t is never below the global one). Chapter 5's
QT.3 uses it exactly so. It can be positive for grasps that are not force closure.

Implementation note on (3.25)/(3.35): as printed they eliminate ``sin(theta_1)`` with the third
row of ``R_i^T R_1 v(theta_1) = v(theta_i)`` and drop ``cos^2 + sin^2 = 1`` for ``i > 1``, so they
do not parameterise boundary points. We use the exact statement they encode, (3.20)/(3.31): a
boundary point of a Minkowski sum with outward normal ``v`` is the sum of the summands' support
points in ``v``.
With ``v = (cos a cos b, sin a cos b, sin b)`` the two trigonometric problems become
``min_{a, b} h(v)^2 / 2`` for the closed-form support function ``h`` of ``(+)F_i`` or ``(+)T_i``
(``h_F(v) = sum_i max(0, an + mu |a_t|)`` with ``a = R_i^T v``; for ``T_i`` with
``a = (S_i R_i)^T v`` plus ``gamma |n_i . v|`` for the soft finger), minimised from the best points
of a Fibonacci grid with Nelder-Mead.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.optimize import minimize

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.status import CONVERGED
from quality.force_closure import contact_force_cones
from quality.grasp import Grasp
from quality.grasp_matrix import grasp_matrices
from quality.result import QualityResult
from quality.wrench_set import Metric, check_metric

__all__ = ["CBFTerms", "cbf_quality", "cbf_terms"]


#: Lower bound on normal components in the SOCPs (Remark after 3.49).
EPS_NORMAL = 1e-3


@dataclass(frozen=True)
class CBFTerms:
    """The four least-squares values of Algorithm 3.1 (3.44-3.49) and their solver statuses."""

    d1f: float
    d1t: float
    d2f: float
    d2t: float
    status: str
    iterations: int


def _fibonacci_sphere(n: int) -> FloatArray:
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    r = np.sqrt(1 - z**2)
    t = np.pi * (1 + 5**0.5) * k
    return np.column_stack([r * np.cos(t), r * np.sin(t), z])


def _angles_to_v(x: FloatArray) -> FloatArray:
    a, b = x[..., 0], x[..., 1]
    return np.stack([np.cos(a) * np.cos(b), np.sin(a) * np.cos(b), np.sin(b)], axis=-1)


def _support_3d(B: FloatArray, mu: float, gamma_n: FloatArray | None, V: FloatArray) -> FloatArray:
    """``sum_i max(0, a_n + mu |a_t| (+ gamma |n_i . v|))`` with ``a = B_i^T v``; B is (N, 3, 3)."""
    A = np.einsum("mj,ijk->mik", V, B)  # (M, N, 3)
    val = A[..., 2] + mu * np.hypot(A[..., 0], A[..., 1])
    if gamma_n is not None:
        val = val + np.abs(V @ gamma_n.T)  # gamma_n rows are gamma * n_i
    return np.maximum(val, 0.0).sum(axis=1)


def _min_boundary_distance(
    B: FloatArray,
    mu: float,
    gamma_n: FloatArray | None,
    starts: int,
    grid: int,
    max_iterations: int,
) -> tuple[float, int]:
    """``min_{|v|=1} h(v)``: distance from 0 to the boundary of the Minkowski sum (multi-start)."""
    V = _fibonacci_sphere(grid)
    h = _support_3d(B, mu, gamma_n, V)
    best = float(h.min())
    n_it = 0
    for j in np.argsort(h)[:starts]:
        v = V[j]
        x0 = np.array([np.arctan2(v[1], v[0]), np.arcsin(np.clip(v[2], -1, 1))])
        res = minimize(
            lambda x: float(_support_3d(B, mu, gamma_n, _angles_to_v(x)[None])[0]),
            x0,
            method="Nelder-Mead",
            options={"maxiter": max_iterations, "xatol": 1e-10, "fatol": 1e-14},
        )
        n_it += int(res.nit)
        best = min(best, float(res.fun))
    return best, n_it


def _min_norm_socp(
    Bmat: FloatArray, grasp: Grasp, k: int, eps: float, time_budget_s: float
) -> tuple[float, str]:
    """``min |B x|^2 / 2`` over contact forces with ``eps <= x_in <= 1`` in the cones (SOCP)."""
    import clarabel

    N = grasp.n_contacts
    n = N * k
    P = sp.csc_matrix(np.triu(Bmat.T @ Bmat))
    rows, b, cones = contact_force_cones(grasp, k, fn_min=eps, fn_max=1.0)
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.max_iter = 200
    settings.time_limit = time_budget_s
    solver = clarabel.DefaultSolver(
        P, np.zeros(n), sp.csc_matrix(np.vstack(rows)), np.array(b), cones, settings
    )
    sol = solver.solve()
    x = np.asarray(sol.x, dtype=float)
    return 0.5 * float(np.sum((Bmat @ x) ** 2)), str(sol.status)


def cbf_terms(
    grasp: Grasp,
    eps: float = EPS_NORMAL,
    starts: int = 4,
    grid: int = 200,
    max_iterations: int = 400,
    time_budget_s: float = 1.0,
) -> CBFTerms:
    """The four minimisations of Algorithm 3.1 (steps 2-6).

    Args:
        grasp: the grasp (hard: 3.45, 3.48; soft: 3.46, 3.49).
        eps: lower bound on normal components in the SOCPs (d1t, d2f).
        starts: local searches (Nelder-Mead) per trigonometric problem.
        grid: Fibonacci-sphere directions evaluated to pick the starts.
        max_iterations: iteration cap of each local search.
        time_budget_s: time cap of each SOCP (s).
    """
    G = grasp_matrices(grasp)  # (N, 6, k)
    N, _, k = G.shape
    R = G[:, :3, :3]  # the contact frames (tangents scaled where mu differs per contact)
    SR = G[:, 3:, :3]
    gamma_n = grasp.gamma * grasp.normals if grasp.contact == "soft" else None
    # d1f (3.44) and d2t (3.48/3.49): distances to the boundaries of the Minkowski sums
    hF, it1 = _min_boundary_distance(R, grasp.mu, None, starts, grid, max_iterations)
    hT, it2 = _min_boundary_distance(SR, grasp.mu, gamma_n, starts, grid, max_iterations)
    # d1t (3.45/3.46) and d2f (3.47): SOCPs over the sums themselves
    Bt = np.concatenate(list(G[:, 3:, :]), axis=1)  # torque rows of G
    Bf = np.concatenate(list(G[:, :3, :]), axis=1)  # force rows of G
    d1t, s1 = _min_norm_socp(Bt, grasp, k, eps, time_budget_s)
    d2f, s2 = _min_norm_socp(Bf, grasp, k, eps, time_budget_s)
    status = CONVERGED if s1 == "Solved" and s2 == "Solved" else f"d1t:{s1},d2f:{s2}"
    return CBFTerms(0.5 * hF**2, d1t, d2f, 0.5 * hT**2, status, it1 + it2)


def cbf_quality(grasp: Grasp, metric: Metric | str = "linf", **kwargs: float) -> QualityResult:
    """Q by the thesis' continuous boundary formulation (Alg. 3.1): an UPPER BOUND on Q.

    ``q = upper = sqrt(2 min(d1f + d1t, d2f + d2t))`` (3.39); ``lower = 0`` (no lower certificate);
    ``force_closure`` is NOT taken from ``q`` (an upper bound is positive for grasps that are not
    force closure, erratum 1): it is the rank test and SOCP of
    :func:`quality.force_closure.is_force_closure` (QT.1 + the dual of 5.5), as in Chapter 5.
    Only the L-inf metric is defined in the thesis.
    """
    if check_metric("metric", metric) != "linf":
        raise InputError("metric", "the thesis' method (cbf) is defined for 'linf' only")
    t0 = time.perf_counter()
    t = cbf_terms(grasp, **kwargs)  # type: ignore[arg-type]
    q = float(np.sqrt(2.0 * min(t.d1f + t.d1t, t.d2f + t.d2t)))
    from quality.force_closure import is_force_closure

    return QualityResult(
        q,
        0.0,
        q,
        is_force_closure(grasp),
        t.iterations,
        time.perf_counter() - t0,
        t.status,
        None,
        "cbf",
        "linf",
        {"d1f": t.d1f, "d1t": t.d1t, "d2f": t.d2f, "d2t": t.d2t},
    )
