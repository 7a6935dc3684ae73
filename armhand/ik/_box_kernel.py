r"""The compiled kernel of :meth:`armhand.ik.hierarchy.Hierarchy.solve_box` (numba): a strict
lexicographic stack of damped least-squares levels under a box, one primal active set per level.

Level k minimises ``||A_k x - b_k||^2 + mu ||x||^2`` over ``x = x_{k-1} + Z y`` (``Z`` an
orthonormal basis of the null space of the levels above) and ``lower <= x <= upper``. With
``W`` the variables held at a bound, the free directions are ``N = Z null(Z_W)``; with
``A N = U S V^T`` and ``r = b - A x`` the face's minimiser is ``x + N w``,

    w = V (S^2 + mu)^-1 (S U^T r - mu V^T N^T x)

(undamped, ``mu = 0``: the pseudo-inverse cut at the rank). The step to it stops at the first
bound it meets (that variable joins ``W``); at the face's minimiser the bound multipliers
``sigma`` solve ``Z_W^T sigma = Z^T grad`` (``grad = A^T (A x - b) + mu x``), and a held lower
bound needs ``sigma_j >= 0``, an upper one ``sigma_j <= 0`` (KKT); the most violating one leaves
``W`` (a variable with ``lower = upper`` never does). Then ``Z <- Z null(A Z)``. See
:mod:`armhand.ik.hierarchy` for why holding ``A_j x`` is the strict hierarchy.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: a variable within this of a bound counts as at it
AT_BOUND = 1e-12


@njit(cache=True)
def _null_update(Z, A, rtol):  # type: ignore[no-untyped-def]
    AZ = np.ascontiguousarray(A) @ Z
    if AZ.shape[0] == 0 or Z.shape[1] == 0:
        return Z
    _, s, Vt = np.linalg.svd(AZ)
    top = max(s[0], 1.0) if s.size else 1.0
    rank = 0
    for v in s:
        if v > rtol * top:
            rank += 1
    return np.ascontiguousarray(Z @ np.ascontiguousarray(Vt[rank:].T))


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
        if Z.shape[1] == 0 or Ak.shape[0] == 0:
            xs[k] = x
            continue
        W = np.zeros(n, np.bool_)
        for j in range(n):
            W[j] = x[j] <= lb[j] + AT_BOUND or x[j] >= ub[j] - AT_BOUND
        while True:
            idx = np.flatnonzero(W)
            if idx.size:
                ZW = np.ascontiguousarray(Z[idx])
                _, sw, Vw = np.linalg.svd(ZW)
                rw = 0
                for v in sw:
                    if v > 1e-10:
                        rw += 1
                N = np.ascontiguousarray(Z @ np.ascontiguousarray(Vw[rw:].T))
            else:
                N = Z
            p = np.zeros(n)
            if N.shape[1]:
                AN = Ak @ N
                U, s, Vt = np.linalg.svd(AN)
                res = bk - Ak @ x
                rhs = -mu * (Vt @ (np.ascontiguousarray(N.T) @ x))
                ks = s.size
                top = max(s[0], 1.0) if ks else 1.0
                ur = np.ascontiguousarray(U[:, :ks].T) @ res
                denom = np.full(Vt.shape[0], mu)
                for i in range(ks):
                    rhs[i] += s[i] * ur[i]
                    denom[i] += s[i] * s[i]
                if mu == 0.0:
                    for i in range(Vt.shape[0]):
                        if i >= ks or s[i] <= rtol * top:
                            denom[i] = np.inf
                w = np.ascontiguousarray(Vt.T) @ (rhs / denom)
                p = N @ w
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
                changes[k] += 1
                if changes[k] >= cap:
                    x = np.minimum(np.maximum(x, lb), ub)
                    status[k] = 1
                    break
                continue
            if idx.size == 0:
                break
            grad = Ak.T @ (Ak @ x - bk) + mu * x
            ZWt = np.ascontiguousarray(Z[idx].T)
            sigma = np.linalg.lstsq(ZWt, np.ascontiguousarray(Z.T) @ grad)[0]
            worst = 0.0
            kw = -1
            scale = 1.0
            for j in range(n):
                scale = max(scale, abs(grad[j]))
            for i in range(idx.size):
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
            changes[k] += 1
            if changes[k] >= cap:
                status[k] = 1
                break
        xs[k] = x
        Z = _null_update(Z, Ak, rtol)
    return x, status, changes, xs


_WARM = False


def warm() -> None:
    """Compile (or load from numba's cache) the kernel once, outside any solve's clock."""
    global _WARM
    if not _WARM:
        one = np.ones((1, 1))
        box_stack(one, np.ones(1), np.array([0, 1]), -one[0], one[0], 1e-4, 1e-9, 4)
        _WARM = True
