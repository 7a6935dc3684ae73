r"""The compiled kernel of :meth:`armhand.ik.hierarchy.Hierarchy.solve_box` (numba): a strict
lexicographic stack of damped least-squares levels under a box, one primal active set per level.

Level k minimises ``||A_k x - b_k||^2 + mu ||x||^2`` over ``x = x_{k-1} + Z y`` (``Z`` an
orthonormal basis of the null space of the levels above) and ``lower <= x <= upper``. With
``W`` the variables held at a bound, the free directions are ``N = Z null(Z_W)``; the face's
minimiser is ``x + N w``,

    w = argmin ||A N w - r||^2 + mu ||N^T x + w||^2,    r = b - A x

(undamped, ``mu = 0``: the minimum-norm solution, the pseudo-inverse cut at the rank). The step
to it stops at the first bound it meets (that variable joins ``W``); at the face's minimiser
the bound multipliers ``sigma`` solve ``Z_W^T sigma = Z^T grad`` (``grad = A^T (A x - b) + mu
x``), and a held lower bound needs ``sigma_j >= 0``, an upper one ``sigma_j <= 0`` (KKT); the
most violating one leaves ``W`` (a variable with ``lower = upper`` never does). Then
``Z <- Z null(A Z)``. See :mod:`armhand.ik.hierarchy` for why holding ``A_j x`` is the strict
hierarchy.

**Factorisations.** Every null space, solve and multiplier comes from one rank-revealing
Householder QR with column pivoting (:func:`qr_pivoted`, written out here: the matrices are at
most ``nv x nv``, where LAPACK's call overhead through numba, 15-90 us per SVD measured,
dominated the step). For ``M^T P = Q R`` (``M`` of ``p`` rows over ``r`` coordinates, ``P`` the
column permutation, ``rho`` the numerical rank: the ``|R_jj|`` above the cut-off):

* ``null(M) = Q[:, rho:]`` (orthonormal), and ``row(M) = Q[:, :rho]``;
* ``M = P G Q_1^T`` with ``G = R[:rho]^T`` (``p x rho``, lower trapezoidal, full column rank),
  so with ``alpha = Q_1^T w`` the face problem splits into
  ``min ||G alpha - P^T r||^2 + mu ||alpha + Q_1^T u||^2`` (``u = N^T x``; solved by a
  Householder QR of ``[G; sqrt(mu) I]``, no normal equations) and, along ``null(A N)``, the
  damping alone: ``w_2 = -Q_2 Q_2^T u`` (``mu > 0``; 0 when ``mu = 0``: the minimum norm);
* the multipliers (``M = Z_W``): the basic solution ``sigma = P R_11^{-1} (Q^T Z^T grad)[:rho]``
  (the least-squares solution when ``Z_W`` has full row rank, the generic case).

Everything is plain loops: no BLAS or LAPACK call, so identical inputs give bit-identical
results.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

#: a variable within this of a bound counts as at it
AT_BOUND = 1e-12
#: rows of ``Z_W`` (unit-norm rows of an orthonormal basis) count as dependent below this
BOUND_RANK_TOL = 1e-10


@njit(cache=True)
def qr_pivoted(M, tol_rel, tol_floor):  # type: ignore[no-untyped-def]
    """Householder QR with column pivoting of ``M`` (``r x p``): ``M[:, perm] = Q R``.

    Returns ``(F, beta, perm, rank)``: ``F`` holds ``R`` on and above the diagonal and the
    Householder vectors below it (``v_j = [1, F[j+1:, j]]``, ``H_j = I - beta_j v_j v_j^T``,
    ``Q = H_0 ... H_{rank-1}``); the factorisation stops at the first pivot column whose
    remaining norm is ``<= tol_rel * max(|R_00|, tol_floor)`` (its value is the numerical
    rank). Column norms are recomputed at each step (no downdating: exact, and cheap here).
    """
    r, p = M.shape
    F = M.copy()
    perm = np.arange(p)
    beta = np.zeros(min(r, p))
    rank = 0
    cut = -1.0
    for j in range(min(r, p)):
        best, bn = j, -1.0
        for c in range(j, p):
            s = 0.0
            for i in range(j, r):
                s += F[i, c] * F[i, c]
            if s > bn:
                bn, best = s, c
        if best != j:
            for i in range(r):
                F[i, j], F[i, best] = F[i, best], F[i, j]
            perm[j], perm[best] = perm[best], perm[j]
        norm = np.sqrt(bn)
        if j == 0:
            cut = tol_rel * max(norm, tol_floor)
        if norm <= cut:
            break
        rank += 1
        _householder_step(F, beta, j, norm)
    return F, beta, perm, rank


@njit(cache=True, inline="always")
def _householder_step(F, beta, j, norm):  # type: ignore[no-untyped-def]
    """One Householder step of a QR of ``F`` (``r x p``, in place) at column ``j``.

    ``norm`` is ``||F[j:, j]||``. The reflection ``H_j = I - beta_j v_j v_j^T`` with ``v_j =
    [1, F[j+1:, j]]`` (stored below the diagonal, scaled to ``v[0] = 1``) maps ``F[j:, j]`` to
    ``alpha e_0`` (``alpha = -sign(F[j, j]) norm``) and is applied to the columns right of
    ``j``; ``beta[j] = 2 / (v^T v)``, ``F[j, j] = alpha``. A column already zero below the
    diagonal with ``F[j, j] = 0`` (``v0 = 0``) is left as it is (``beta[j]`` untouched).
    """
    r, p = F.shape
    x0 = F[j, j]
    alpha = -norm if x0 >= 0.0 else norm
    v0 = x0 - alpha
    if v0 == 0.0:  # the column is zero below the diagonal and F[j, j] = alpha = 0
        return
    # v = [v0, F[j+1:, j]] scaled to v[0] = 1; beta = 2 / (v^T v)
    vv = 1.0
    for i in range(j + 1, r):
        F[i, j] /= v0
        vv += F[i, j] * F[i, j]
    b = 2.0 / vv
    beta[j] = b
    for c in range(j + 1, p):
        s = F[j, c]
        for i in range(j + 1, r):
            s += F[i, j] * F[i, c]
        s *= b
        F[j, c] -= s
        for i in range(j + 1, r):
            F[i, c] -= s * F[i, j]
    F[j, j] = alpha


@njit(cache=True, inline="always")
def _reflect(F, beta, j, out):  # type: ignore[no-untyped-def]
    """``out <- H_j out`` in place: the ``j``-th Householder reflection of the factors of
    :func:`qr_pivoted` (``H_j = I - beta_j v_j v_j^T``, ``v_j = [1, F[j+1:, j]]``; symmetric,
    so also ``out^T <- out^T H_j``)."""
    r = F.shape[0]
    s = out[j]
    for i in range(j + 1, r):
        s += F[i, j] * out[i]
    s *= beta[j]
    out[j] -= s
    for i in range(j + 1, r):
        out[i] -= s * F[i, j]


@njit(cache=True)
def _apply_qt(F, beta, rank, y):  # type: ignore[no-untyped-def]
    """``Q^T y`` (a new vector) for the factors of :func:`qr_pivoted`."""
    out = y.copy()
    for j in range(rank):
        _reflect(F, beta, j, out)
    return out


@njit(cache=True)
def _apply_q(F, beta, rank, y):  # type: ignore[no-untyped-def]
    """``Q y`` (a new vector) for the factors of :func:`qr_pivoted`."""
    out = y.copy()
    for j in range(rank - 1, -1, -1):
        _reflect(F, beta, j, out)
    return out


@njit(cache=True)
def _times_q_tail(Z, F, beta, rank):  # type: ignore[no-untyped-def]
    """``Z Q[:, rank:]`` (``Z`` ``n x r``): the basis ``Z`` restricted to ``null(M)``."""
    n = Z.shape[0]
    B = Z.copy()
    for j in range(rank):  # B <- B H_j, in order (Q = H_0 ... H_{rank-1})
        for row in range(n):
            _reflect(F, beta, j, B[row])
    return np.ascontiguousarray(B[:, rank:])


@njit(cache=True)
def null_basis(Z, M, tol_rel, tol_floor):  # type: ignore[no-untyped-def]
    """``Z null(M)``: ``M`` (``p x r``) in the coordinates of ``Z`` (``n x r``), rank by
    :func:`qr_pivoted` of ``M^T``."""
    if M.shape[0] == 0 or Z.shape[1] == 0:
        return Z.copy()
    F, beta, _, rank = qr_pivoted(np.ascontiguousarray(M.T), tol_rel, tol_floor)
    return _times_q_tail(Z, F, beta, rank)


@njit(cache=True)
def _matmul(A, B):  # type: ignore[no-untyped-def]
    m, k = A.shape
    n = B.shape[1]
    C = np.zeros((m, n))
    for i in range(m):
        for t in range(k):
            a = A[i, t]
            if a != 0.0:
                for j in range(n):
                    C[i, j] += a * B[t, j]
    return C


@njit(cache=True)
def _matvec(A, x):  # type: ignore[no-untyped-def]
    m, k = A.shape
    y = np.zeros(m)
    for i in range(m):
        s = 0.0
        for t in range(k):
            s += A[i, t] * x[t]
        y[i] = s
    return y


@njit(cache=True)
def _tmatvec(A, x):  # type: ignore[no-untyped-def]
    """``A^T x``."""
    m, k = A.shape
    y = np.zeros(k)
    for i in range(m):
        xi = x[i]
        if xi != 0.0:
            for t in range(k):
                y[t] += A[i, t] * xi
    return y


@njit(cache=True)
def face_step(A, res, N, u, mu, rtol):  # type: ignore[no-untyped-def]
    """``w = argmin ||A N w - res||^2 + mu ||u + w||^2`` (minimum norm when ``mu = 0``; module
    docstring), ``N`` with orthonormal columns, ``u = N^T x``."""
    M = _matmul(A, N)  # p x r
    p, r = M.shape
    # Damped, every direction has curvature: no cut-off (only exact zeros end the QR).
    F, beta, perm, rho = qr_pivoted(np.ascontiguousarray(M.T), rtol if mu == 0.0 else 0.0, 1.0)
    c = _apply_qt(F, beta, rho, u)  # [Q_1^T u; Q_2^T u]
    z = np.zeros(r)
    if mu > 0.0:
        for i in range(rho, r):
            z[i] = -c[i]  # w_2 = -Q_2 Q_2^T u
    if rho > 0:
        # T = [G; sqrt(mu) I], G = R[:rho]^T (p x rho), rhs = [P^T res; -sqrt(mu) c_1]
        sm = np.sqrt(mu)
        rows = p + rho if mu > 0.0 else p
        T = np.zeros((rows, rho))
        h = np.zeros(rows)
        for i in range(p):
            h[i] = res[perm[i]]
            for j in range(min(i + 1, rho)):
                T[i, j] = F[j, i]  # G[i, j] = R[j, i], zero for j > i
        if mu > 0.0:
            for j in range(rho):
                T[p + j, j] = sm
                h[p + j] = -sm * c[j]
        G, gb, _, _ = _qr_plain(T)
        hq = _apply_qt(G, gb, rho, h)
        alpha = np.zeros(rho)
        for i in range(rho - 1, -1, -1):
            s = hq[i]
            for j in range(i + 1, rho):
                s -= G[i, j] * alpha[j]
            alpha[i] = s / G[i, i]
        for i in range(rho):
            z[i] = alpha[i]
    return _apply_q(F, beta, rho, z)


@njit(cache=True)
def _qr_plain(T):  # type: ignore[no-untyped-def]
    """Householder QR without pivoting of a full-column-rank ``T`` (same storage as
    :func:`qr_pivoted`)."""
    r, p = T.shape
    F = T.copy()
    beta = np.zeros(p)
    for j in range(p):
        s = 0.0
        for i in range(j, r):
            s += F[i, j] * F[i, j]
        _householder_step(F, beta, j, np.sqrt(s))
    return F, beta, np.arange(p), p


@njit(cache=True)
def _rows_t(Z, idx):  # type: ignore[no-untyped-def]
    """``Z[idx].T`` (contiguous)."""
    r = Z.shape[1]
    out = np.empty((r, idx.size))
    for i in range(idx.size):
        for c in range(r):
            out[c, i] = Z[idx[i], c]
    return out


@njit(cache=True)
def _restrict(Z, W):  # type: ignore[no-untyped-def]
    """``N = Z null(Z_W)``: the directions of ``Z`` that leave the variables ``W`` alone."""
    idx = np.flatnonzero(W)
    if idx.size == 0 or Z.shape[1] == 0:
        return Z.copy()
    F, beta, _, rank = qr_pivoted(_rows_t(Z, idx), BOUND_RANK_TOL, 1.0)
    return _times_q_tail(Z, F, beta, rank)


@njit(cache=True)
def _drop_row(N, j):  # type: ignore[no-untyped-def]
    """``N null(N_j)``: one more variable held (one Householder reflection of ``N``'s
    columns that puts row ``j`` into the first column, which is dropped)."""
    n, r = N.shape
    if r == 0:
        return N.copy()
    v = N[j].copy()
    norm = np.sqrt(np.sum(v * v))
    if norm <= BOUND_RANK_TOL:  # the variable is already fixed within N
        return N.copy()
    alpha = -norm if v[0] >= 0.0 else norm
    v[0] -= alpha
    b = 2.0 / np.sum(v * v)
    out = np.empty((n, r - 1))
    for row in range(n):
        s = 0.0
        for c in range(r):
            s += N[row, c] * v[c]
        s *= b
        for c in range(1, r):
            out[row, c - 1] = N[row, c] - s * v[c]
    out[j, :] = 0.0  # exactly: the row is now (alpha, 0, ..., 0) up to round-off
    return out


@njit(cache=True)
def box_stack(A, b, starts, lb, ub, mu, rtol, cap):  # type: ignore[no-untyped-def]
    """The stack (module docstring). ``A`` holds every level's rows, level ``k`` being rows
    ``starts[k]:starts[k+1]``. Returns ``x``, per level: status (0 solved, 1 the cap on
    working-set changes reached: the last feasible point kept) and working-set changes, and
    every level's ``x_k`` (rows)."""
    n = A.shape[1]
    K = starts.shape[0] - 1
    x = np.minimum(np.maximum(np.zeros(n), lb), ub)
    Z = np.eye(n)
    status = np.zeros(K, np.int64)
    changes = np.zeros(K, np.int64)
    xs = np.zeros((K, n))
    for k in range(K):
        Ak = np.ascontiguousarray(A[starts[k] : starts[k + 1]])
        bk = b[starts[k] : starts[k + 1]]
        r = Z.shape[1]
        if r == 0 or Ak.shape[0] == 0:
            xs[k] = x
            continue
        W = np.zeros(n, np.bool_)
        for j in range(n):
            W[j] = x[j] <= lb[j] + AT_BOUND or x[j] >= ub[j] - AT_BOUND
        N = _restrict(Z, W)
        while True:
            idx = np.flatnonzero(W)
            nw = idx.size
            p = np.zeros(n)
            if N.shape[1]:
                res = bk - _matvec(Ak, x)
                w = face_step(Ak, res, N, _tmatvec(N, x), mu, rtol)
                p = _matvec(N, w)
                for j in idx:
                    p[j] = 0.0
            # ratio test
            t = 1.0
            block = -1
            for j in range(n):
                if W[j]:
                    continue
                if p[j] > 0.0:
                    tj = (ub[j] - x[j]) / p[j]
                elif p[j] < 0.0:
                    tj = (lb[j] - x[j]) / p[j]
                else:
                    continue
                if tj < t:
                    t = max(tj, 0.0)
                    block = j
            x = x + t * p
            if block >= 0:
                x[block] = ub[block] if p[block] > 0.0 else lb[block]
                W[block] = True
                N = _drop_row(N, block)
                changes[k] += 1
                if changes[k] >= cap:
                    x = np.minimum(np.maximum(x, lb), ub)
                    status[k] = 1
                    break
                continue
            if nw == 0:
                break
            grad = _tmatvec(Ak, _matvec(Ak, x) - bk) + mu * x
            FW, bW, pW, rW = qr_pivoted(_rows_t(Z, idx), BOUND_RANK_TOL, 1.0)
            g = _apply_qt(FW, bW, rW, _tmatvec(Z, grad))
            tau = np.zeros(nw)
            for i in range(rW - 1, -1, -1):
                s = g[i]
                for j in range(i + 1, rW):
                    s -= FW[i, j] * tau[j]
                tau[i] = s / FW[i, i]
            sigma = np.zeros(nw)
            for i in range(nw):
                sigma[pW[i]] = tau[i]
            worst = 0.0
            kw = -1
            scale = 1.0
            for j in range(n):
                scale = max(scale, abs(grad[j]))
            for i in range(nw):
                j = idx[i]
                if ub[j] - lb[j] <= AT_BOUND:
                    continue  # a fixed variable never leaves
                wrong = -sigma[i] if x[j] <= lb[j] + AT_BOUND else sigma[i]
                if wrong > worst:
                    worst = wrong
                    kw = j
            if kw < 0 or worst <= 1e-10 * scale:
                break
            W[kw] = False
            N = _restrict(Z, W)
            changes[k] += 1
            if changes[k] >= cap:
                status[k] = 1
                break
        xs[k] = x
        if k + 1 < K:  # (the last level's null space is never used)
            Z = null_basis(Z, _matmul(Ak, Z), rtol, 1.0)
    return x, status, changes, xs


def kernel_calls() -> list[tuple[Any, tuple[Any, ...]]]:
    """The kernel with arguments of the types :meth:`armhand.ik.hierarchy.Hierarchy.solve_box`
    gives it."""
    one = np.ones((1, 1))
    return [(box_stack, (one, np.ones(1), np.array([0, 1]), -one[0], one[0], 1e-4, 1e-9, 4))]
