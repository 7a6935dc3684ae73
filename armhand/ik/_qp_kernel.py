r"""The compiled dual active-set QP of :meth:`armhand.ik.hierarchy.Hierarchy.solve` (numba).

One level's problem, with the box written as rows of ``C`` (an identity block),

    min 1/2 y^T H y + g^T y    s.t.  l <= C y <= u,          (H symmetric positive definite)

is solved by the dual active-set method of Goldfarb and Idnani (*A numerically stable dual
method for solving strictly convex quadratic programs*, Math. Programming 27, 1983): start at
the unconstrained minimiser ``-H^{-1} g`` with an empty working set ``W`` (always dual
feasible), then repeatedly take the most broken row ``i`` (its inward normal ``n_p = a_i`` at a
lower side, ``-a_i`` at an upper one) and raise its multiplier ``t``: the point moves along
``z = H^{-1} (n_p - N_W r)`` and the working multipliers along ``-r``, where ``r`` makes ``z``
keep every working row, until either row ``i`` holds (it joins ``W``: a *full step*) or a
working multiplier reaches zero first (that row leaves ``W``: a *partial step*, then the same
row ``i`` again). Every step keeps the multipliers of ``W`` nonnegative, so the first point that
breaks no row is the optimum; a row that no step can mend (``z = 0`` and no multiplier to
release) proves the rows infeasible. Equality rows (``l = u``) are never released.

With the Cholesky factor ``H = L L^T``, ``V = L^{-1} N_W`` and ``v = L^{-1} n_p``: ``r =
argmin ||V r - v||`` (Householder QR of ``V``) and ``z = L^{-T} (v - V r)``, so ``N_W^T z = 0``
and ``z^T n_p = ||v - V r||^2``; the full step is ``t = (side - a_i^T y) / z^T n_p``. A row joins
``W`` only with ``z != 0``, i.e. independent of the rows there, so ``N_W`` keeps full column
rank. Every quantity is recomputed from ``W`` at each step (the QPs here have at most a few
dozen variables). Plain loops, no BLAS or LAPACK call: identical inputs give identical bits.

Status codes of :func:`active_set_qp`: ``0`` optimal, ``1`` iteration cap, ``2`` ``H`` not
positive definite, ``3`` infeasible rows, ``4`` a numerical failure of the least squares.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from armhand.core.status import INFEASIBLE, MAX_ITERATIONS, NUMERICAL_ERROR

__all__ = ["active_set_qp", "QP_STATUS", "kernel_calls"]

#: ``n_p`` counts as dependent on the working rows when ``||v - V r||^2 <= DEPENDENT ||v||^2``.
DEPENDENT = 1e-20

#: Names of :func:`active_set_qp`'s status codes (the index is the code).

QP_STATUS = ("solved", MAX_ITERATIONS, "not_positive_definite", INFEASIBLE, NUMERICAL_ERROR)


@njit(cache=True)
def _cholesky(H):  # type: ignore[no-untyped-def]
    """Lower Cholesky factor ``L`` of ``H`` (``H = L L^T``), and whether it exists."""
    n = H.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        d = H[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            return L, False
        d = np.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, n):
            s = H[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    return L, True


@njit(cache=True)
def _forward(L, b, out):  # type: ignore[no-untyped-def]
    """``out <- L^{-1} b`` (``L`` lower triangular)."""
    n = L.shape[0]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]


@njit(cache=True)
def _backward_t(L, b, out):  # type: ignore[no-untyped-def]
    """``out <- L^{-T} b`` (``L`` lower triangular)."""
    n = L.shape[0]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, n):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]


@njit(cache=True)
def _least_squares(V, w, s, lam, r, rank_tol):  # type: ignore[no-untyped-def]
    """``lam = argmin ||V[:, :w] lam - s||`` by Householder QR; ``r <- s - V lam``.

    Returns ``False`` when a pivot is below ``rank_tol`` times the largest column norm
    (dependent columns). ``V`` is overwritten by its factors.
    """
    n = V.shape[0]
    for i in range(n):
        r[i] = s[i]
    big = 0.0
    for j in range(w):
        c = 0.0
        for i in range(n):
            c += V[i, j] * V[i, j]
        big = max(big, np.sqrt(c))
    diag = np.empty(w)
    for j in range(w):  # Householder reflections, applied to V's right columns and to r
        norm = 0.0
        for i in range(j, n):
            norm += V[i, j] * V[i, j]
        norm = np.sqrt(norm)
        if norm <= rank_tol * big:
            return False
        alpha = -norm if V[j, j] >= 0.0 else norm
        V[j, j] -= alpha  # v = V[j:, j] (unnormalised), v^T v = 2 norm (norm + |x0|)
        vv = 0.0
        for i in range(j, n):
            vv += V[i, j] * V[i, j]
        for c in range(j + 1, w):
            t = 0.0
            for i in range(j, n):
                t += V[i, j] * V[i, c]
            t *= 2.0 / vv
            for i in range(j, n):
                V[i, c] -= t * V[i, j]
        t = 0.0
        for i in range(j, n):
            t += V[i, j] * r[i]
        t *= 2.0 / vv
        for i in range(j, n):
            r[i] -= t * V[i, j]
        diag[j] = alpha
    for j in range(w - 1, -1, -1):  # R lam = (Q^T s)[:w]; R above the diagonal in V
        t = r[j]
        for c in range(j + 1, w):
            t -= V[j, c] * lam[c]
        lam[j] = t / diag[j]
    # the residual s - V lam is Q [0; (Q^T s)[w:]]: zero the first w entries, reflect back
    for j in range(w):
        r[j] = 0.0
    for j in range(w - 1, -1, -1):
        vv = 0.0
        t = 0.0
        for i in range(j, n):
            vv += V[i, j] * V[i, j]
            t += V[i, j] * r[i]
        t *= 2.0 / vv
        for i in range(j, n):
            r[i] -= t * V[i, j]
    return True


@njit(cache=True)
def _direction(C, L, W, sides, w, i, sd, V, z, r):  # type: ignore[no-untyped-def]
    """The primal and dual directions of adding row ``i`` at side ``sd`` to ``W[:w]``.

    With ``n_p = sd' a_i`` the row's inward normal (``sd' = 1`` at a lower side, ``-1`` at an
    upper one), ``V = L^{-1} N_W`` and ``v = L^{-1} n_p``: ``r = argmin ||V r - v||`` (the
    working multipliers' rate of change) and ``z = L^{-T} (v - V r)`` (the primal step per unit
    multiplier of ``n_p``; ``z^T n_p = ||v - V r||^2``). Returns ``(z^T n_p, ||v||^2, ok)``.
    """
    n = L.shape[0]
    col = np.empty(n)
    for j in range(w):
        _forward(L, C[W[j]], col)
        f = 1.0 if sides[j] < 0 else -1.0
        for k in range(n):
            V[k, j] = f * col[k]
    a = np.empty(n)
    f = 1.0 if sd < 0 else -1.0
    for k in range(n):
        a[k] = f * C[i, k]
    v = np.empty(n)
    _forward(L, a, v)
    res = np.empty(n)
    if not _least_squares(V, w, v, r, res, 1e-300):
        return 0.0, 0.0, False
    _backward_t(L, res, z)
    zn = 0.0
    vn = 0.0
    for k in range(n):
        zn += res[k] * res[k]
        vn += v[k] * v[k]
    return zn, vn, True


@njit(cache=True)
def _most_violated(C, l, u, y, in_w, tol):  # type: ignore[no-untyped-def]
    """The row outside ``W`` that ``y`` breaks most (by its distance, ``|a_i|``-scaled) beyond
    ``tol`` (relative to ``1 + |side|``), its side and its value ``a_i^T y``; ``-1`` if none."""
    m, n = C.shape
    best, bi, bs = 0.0, -1, 0
    for i in range(m):
        if in_w[i]:
            continue
        a = 0.0
        cn = 0.0
        for k in range(n):
            a += C[i, k] * y[k]
            cn += C[i, k] * C[i, k]
        cn = np.sqrt(cn)
        if cn == 0.0:
            continue
        lo = l[i] - a
        hi = a - u[i]
        if lo > tol * (1.0 + abs(l[i])) and lo / cn > best:
            best, bi, bs = lo / cn, i, -1
        elif hi > tol * (1.0 + abs(u[i])) and hi / cn > best:
            best, bi, bs = hi / cn, i, 1
    return bi, bs


@njit(cache=True)
def active_set_qp(H, g, C, l, u, max_iter, tol):  # type: ignore[no-untyped-def]
    """Minimise ``1/2 y^T H y + g^T y`` s.t. ``l <= C y <= u`` by the dual active set.

    Args:
        H: ``(n, n)`` symmetric positive definite.
        g: ``(n,)``.
        C: ``(m, n)`` rows (the box as identity rows).
        l: ``(m,)`` lower sides (``-inf`` for none; ``l = u``: an equality).
        u: ``(m,)`` upper sides (``inf`` for none).
        max_iter: cap on the working-set changes.
        tol: a row counts as broken beyond ``tol (1 + |side|)``.

    Returns:
        ``(status, y, z, iterations)``; ``z[i]`` is row ``i``'s multiplier in ProxSuite's sign
        (``H y + g + C^T z = 0``: negative at a lower side, positive at an upper one, zero off
        the working set).
    """
    n = H.shape[0]
    m = C.shape[0]
    z_out = np.zeros(m)
    y = np.zeros(n)
    L, ok = _cholesky(H)
    if not ok:
        return 2, y, z_out, 0
    t = np.empty(n)
    _forward(L, g, t)
    _backward_t(L, t, y)
    for k in range(n):
        y[k] = -y[k]  # the unconstrained minimiser
    W = np.empty(n, dtype=np.int64)
    sides = np.empty(n, dtype=np.int64)
    lam = np.zeros(n)
    in_w = np.zeros(m, dtype=np.bool_)
    w = 0
    V = np.empty((n, n))
    z = np.empty(n)
    r = np.empty(n)
    it = 0
    while True:
        i, sd = _most_violated(C, l, u, y, in_w, tol)
        if i < 0:
            for j in range(w):
                z_out[W[j]] = -lam[j] if sides[j] < 0 else lam[j]
            return 0, y, z_out, it
        lam_p = 0.0
        while True:  # partial steps until row i holds (joins W)
            it += 1
            if it > max_iter:
                return 1, y, z_out, it
            zn, vn, ok = _direction(C, L, W, sides, w, i, sd, V, z, r)
            if not ok:
                return 4, y, z_out, it
            t1, jd = np.inf, -1  # the dual step: a working multiplier reaching zero
            for j in range(w):
                if r[j] > 0.0 and l[W[j]] != u[W[j]] and lam[j] / r[j] < t1:
                    t1, jd = lam[j] / r[j], j
            if zn > DEPENDENT * vn and w < n:  # n_p outside span(N_W): a primal step
                a = 0.0
                for k in range(n):
                    a += C[i, k] * y[k]
                gap = (l[i] - a) if sd < 0 else (a - u[i])
                t2 = max(gap, 0.0) / zn
            else:
                t2 = np.inf
            if t1 == np.inf and t2 == np.inf:
                return 3, y, z_out, it  # infeasible rows
            step = min(t1, t2)
            if t2 < np.inf:
                for k in range(n):
                    y[k] += step * z[k]
            for j in range(w):
                lam[j] -= step * r[j]
            lam_p += step
            if t2 <= t1:  # row i holds: it joins W
                W[w] = i
                sides[w] = sd
                lam[w] = lam_p
                in_w[i] = True
                w += 1
                break
            in_w[W[jd]] = False  # release row jd and try again
            for j in range(jd, w - 1):
                W[j] = W[j + 1]
                sides[j] = sides[j + 1]
                lam[j] = lam[j + 1]
            w -= 1


def kernel_calls() -> list[tuple[Any, tuple[Any, ...]]]:
    """The kernel with arguments of the types :meth:`armhand.ik.hierarchy.Hierarchy.solve`
    gives it."""
    one = np.ones((1, 1))
    return [(active_set_qp, (one, np.ones(1), one, -one[0], one[0], 10, 1e-12))]
