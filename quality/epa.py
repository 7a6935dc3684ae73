"""Compiled expanding-polytope kernel for the exact Q (the fast path of :mod:`quality.exact`).

The same algorithm as :func:`quality.exact.exact_quality` (grow an inner polytope ``P = conv(S)``
of support points of the exact wrench set ``W``, refine the facet nearest to the origin), with the
facet bookkeeping written out for 6-D simplicial facets and compiled with numba, so that one
expansion costs microseconds instead of a Qhull update.

Facet ``f`` has vertices ``F[f]``, neighbours ``NB[f, r]`` (the facet across the ridge opposite
vertex ``r``), outward unit normal ``NU[f]`` (computed relative to a fixed interior point ``c``:
``n . (x - c) = 1`` through its six vertices, so the orientation needs no bookkeeping), plane
offset ``BPL[f]`` and certified offset ``BMIN[f] = min_j NU[f] . v_j``.

**Why the lower bound is certified.** Every ray from the origin meets some facet simplex ``T``
of a closed, locally convex complex around ``c``; for a unit ``x`` and any unit ``nu`` the
meeting point ``y = t x`` in ``T`` has ``|y| >= nu . y >= min_j nu . v_j``, and ``[0, y]`` lies
in ``conv(S) <= W``, so ``h(x) >= t >= BMIN[f]``: the bound does not depend on how accurately the
normal was computed, only on the complex being a closed convex surface. The kernel keeps that
invariant by construction (visible region grown by breadth-first search from the refined facet,
each horizon ridge matched exactly twice, every new facet checked for local convexity against
its neighbours) and reports failure otherwise; the caller then falls back to Qhull.

**Joggle that stays inside ``W``.** Support points of ``W`` are often exactly degenerate (flat
faces of the Minkowski sum; for L1 whole families in one contact's 3-D subspace). Every point
``s`` is moved towards its own random point ``q`` of the seeds' hull (a random convex combination
of the seeds) by a random fraction in ``[0, 1e-10]`` of the way; the moved point lies on the
segment ``[s, q]`` inside ``W``, so the bound stays certified and the degeneracy is broken.

Status codes returned by :func:`run_epa`: ``0`` converged, ``1`` iteration cap, ``2`` stalled
(no support point beyond the nearest facet), ``3`` a direction with ``h(u) <= atol`` (not force
closure), ``4`` inconsistent complex (fall back), ``5`` capacity exceeded (fall back).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["run_epa", "support_point", "EPA_STATUS", "INCONSISTENT"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Names of the kernel's status codes (the index is the code).
EPA_STATUS = (
    "converged",
    "max_iter",
    "stalled",
    "not_force_closure",
    "inconsistent",
    "capacity",
)
CONVERGED, MAX_ITER, STALLED, NOT_FORCE_CLOSURE, INCONSISTENT, CAPACITY = range(6)


@njit(cache=True)
def support_point(
    Gf: FloatArray, n_contacts: int, k: int, mu: float, gamma: float, linf: bool,
    u: FloatArray, s: FloatArray,
) -> float:  # fmt: skip
    """``h(u)`` of the exact wrench set; writes the support point into ``s``.

    Same closed form as :meth:`quality.wrench_set.WrenchSet.contact_support`: with
    ``a = G_i^T u``, ``h_i(u) = max(0, an + mu |(a1, a2)| (+ gamma |at|))``; L-inf sums the
    contacts (Minkowski sum, 3.8), L1 takes the largest (convex hull of the union, 3.9).
    """
    h = 0.0
    for r in range(6):
        s[r] = 0.0
    for i in range(n_contacts):
        base = i * k
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        a3 = 0.0
        for r in range(6):
            a0 += u[r] * Gf[r, base]
            a1 += u[r] * Gf[r, base + 1]
            a2 += u[r] * Gf[r, base + 2]
            if k == 4:
                a3 += u[r] * Gf[r, base + 3]
        at = np.sqrt(a0 * a0 + a1 * a1)
        val = a2 + mu * at
        if k == 4:
            val += gamma * abs(a3)
        if val <= 0.0:
            continue
        f0 = mu * a0 / at if at > 0.0 else 0.0
        f1 = mu * a1 / at if at > 0.0 else 0.0
        f3 = 0.0
        if k == 4:
            f3 = gamma if a3 > 0.0 else (-gamma if a3 < 0.0 else 0.0)
        if not linf and val <= h:
            continue  # L1 keeps the largest contact only
        h = h + val if linf else val
        for r in range(6):
            w = Gf[r, base] * f0 + Gf[r, base + 1] * f1 + Gf[r, base + 2]
            if k == 4:
                w += Gf[r, base + 3] * f3
            s[r] = s[r] + w if linf else w
    return h


@njit(cache=True)
def _plane(
    pts: FloatArray, verts: IntArray, c: FloatArray, nu: FloatArray, piv_tol: float,
    A: FloatArray, n: FloatArray,
) -> tuple[bool, float, float]:  # fmt: skip
    """Unit normal (into ``nu``), plane offset and certified offset of one facet.

    Solves ``(v_j - c) . n = 1`` for the six vertices by Gaussian elimination with partial
    pivoting (``A`` and ``n`` are scratch space); returns ``ok = False`` for a (numerically)
    degenerate facet.
    """
    for i in range(6):
        v = verts[i]
        for j in range(6):
            A[i, j] = pts[v, j] - c[j]
        A[i, 6] = 1.0
    for col in range(6):
        p = col
        best = abs(A[col, col])
        for i in range(col + 1, 6):
            if abs(A[i, col]) > best:
                best = abs(A[i, col])
                p = i
        if best <= piv_tol:
            return False, 0.0, 0.0
        if p != col:
            for j in range(7):
                tmp = A[col, j]
                A[col, j] = A[p, j]
                A[p, j] = tmp
        for i in range(col + 1, 6):
            fct = A[i, col] / A[col, col]
            if fct != 0.0:
                for j in range(col, 7):
                    A[i, j] -= fct * A[col, j]
    for i in range(5, -1, -1):
        acc = A[i, 6]
        for j in range(i + 1, 6):
            acc -= A[i, j] * n[j]
        n[i] = acc / A[i, i]
    norm = 0.0
    for j in range(6):
        norm += n[j] * n[j]
    norm = np.sqrt(norm)
    if not np.isfinite(norm) or norm <= 0.0:
        return False, 0.0, 0.0
    off = 1.0 / norm
    for j in range(6):
        nu[j] = n[j] / norm
        off += nu[j] * c[j]
    bmin = np.inf
    for i in range(6):
        d = 0.0
        v = verts[i]
        for j in range(6):
            d += nu[j] * pts[v, j]
        if d < bmin:
            bmin = d
    return True, off, bmin


@njit(cache=True)
def _nearest_facet(top: int, alive: NDArray[np.bool_], BMIN: FloatArray) -> tuple[int, float]:
    """The live facet with the smallest certified offset, and that offset."""
    jf = -1
    lower = np.inf
    for f in range(top):
        if alive[f] and BMIN[f] < lower:
            lower = BMIN[f]
            jf = f
    return jf, lower


@njit(cache=True)
def _closed(lower: float, upper: float, rtol: float, atol: float) -> bool:
    """Stopping test: ``lower > 0`` and ``upper - lower <= rtol upper + atol``."""
    return lower > 0.0 and upper - lower <= rtol * upper + atol


@njit(cache=True)
def run_epa(
    Gf: FloatArray, n_contacts: int, k: int, mu: float, gamma: float, linf: bool,
    P0: FloatArray, F0: IntArray, NB0: IntArray, joggle: FloatArray, targets: FloatArray,
    upper0: float, u0: FloatArray, rtol: float, atol: float, max_iter: int, max_facets: int,
) -> tuple[int, float, float, int, int, int, FloatArray]:  # fmt: skip
    """Expand the inner polytope from the simplicial hull ``(P0, F0, NB0)`` of the seeds.

    Args:
        Gf: ``(6, N k)`` stacked grasp matrices.
        n_contacts: number of contacts ``N``.
        k: force coordinates per contact (3 hard, 4 soft).
        mu: Coulomb friction coefficient.
        gamma: torsional coefficient (soft contacts).
        linf: L-inf metric (Minkowski sum) if true, else L1 (hull of the union).
        P0: ``(n0, 6)`` seed support points (already pulled towards the interior).
        F0: ``(m0, 6)`` facets of their hull.
        NB0: ``(m0, 6)`` neighbours (Qhull's convention: ``NB0[f, r]`` is opposite
            vertex ``F0[f, r]``).
        joggle: ``(max_iter,)`` pull fractions of the added points.
        targets: ``(max_iter, 6)`` points of ``conv(P0)`` towards which they are pulled.
        upper0: the best upper bound so far (from the seeds).
        u0: its direction.
        rtol: relative gap at which to stop.
        atol: absolute gap at which to stop.
        max_iter: expansion cap.
        max_facets: facet capacity.

    Returns:
        ``(status, lower, upper, iterations, points, facets, best_u)``.
    """
    n0 = P0.shape[0]
    max_pts = n0 + max_iter + 1
    if max_pts > 2048 or max_facets > 100000:  # the sub-ridge keys hold 11-bit vertex indices
        return CAPACITY, 0.0, upper0, 0, n0, 0, u0.copy()
    pts = np.empty((max_pts, 6))
    c = np.zeros(6)
    for i in range(n0):
        for j in range(6):
            pts[i, j] = P0[i, j]
            c[j] += P0[i, j] / n0
    scale = 0.0
    for i in range(n0):
        for j in range(6):
            scale = max(scale, abs(P0[i, j] - c[j]))
    piv_tol = 1e-14 * scale
    tau = 0.0  # visibility: strictly above the plane (a threshold above 0 leaves folds)
    cvx_tol = 1e-11 * scale  # local convexity tolerance
    F = np.empty((max_facets, 6), dtype=np.int64)
    NB = np.empty((max_facets, 6), dtype=np.int64)
    NU = np.zeros((max_facets, 6))
    BPL = np.full(max_facets, np.inf)
    BMIN = np.full(max_facets, np.inf)
    alive = np.zeros(max_facets, dtype=np.bool_)
    state = np.zeros(max_facets, dtype=np.int8)  # 0 unknown, 1 visible, 2 hidden
    best_u = u0.copy()
    m0 = F0.shape[0]
    if m0 > max_facets:
        return CAPACITY, 0.0, upper0, 0, n0, 0, best_u
    nu = np.empty(6)
    A = np.empty((6, 7))
    nvec = np.empty(6)
    quad = np.empty(4, dtype=np.int64)
    keys = np.empty(5 * max_facets, dtype=np.int64)
    for f in range(m0):
        for r in range(6):
            F[f, r] = F0[f, r]
            NB[f, r] = NB0[f, r]
        ok, off, bmin = _plane(pts, F[f], c, nu, piv_tol, A, nvec)
        if not ok:
            return INCONSISTENT, 0.0, upper0, 0, n0, m0, best_u
        NU[f] = nu
        BPL[f] = off
        BMIN[f] = bmin
        alive[f] = True
    top = m0  # facets in use are < top
    free = np.empty(max_facets, dtype=np.int64)
    n_free = 0
    n_pts = n0
    upper = upper0
    s = np.empty(6)
    u = np.empty(6)
    vis = np.empty(max_facets, dtype=np.int64)
    touched = np.empty(max_facets, dtype=np.int64)
    hor_f = np.empty(max_facets, dtype=np.int64)
    hor_r = np.empty(max_facets, dtype=np.int64)
    hor_g = np.empty(max_facets, dtype=np.int64)
    n_alive = m0
    for it in range(1, max_iter + 1):
        jf, lower = _nearest_facet(top, alive, BMIN)
        if _closed(lower, upper, rtol, atol):
            return CONVERGED, lower, upper, it - 1, n_pts, n_alive, best_u
        for j in range(6):
            u[j] = NU[jf, j]
        hv = support_point(Gf, n_contacts, k, mu, gamma, linf, u, s)
        if hv < upper:
            upper = hv
            best_u[:] = u
            if upper <= atol:
                return NOT_FORCE_CLOSURE, 0.0, upper, it, n_pts, n_alive, best_u
        gain = hv - BPL[jf]
        if gain <= 0.25 * max(rtol * upper, atol) + tau:
            # (upper may have dropped onto the bracket with this very support value)
            status = CONVERGED if _closed(lower, upper, rtol, atol) else STALLED
            return status, lower, upper, it, n_pts, n_alive, best_u
        # the new point, pulled towards an interior target (stays inside W)
        ip = n_pts
        for j in range(6):
            pts[ip, j] = s[j] + joggle[it - 1] * (targets[it - 1, j] - s[j])
        n_pts += 1
        p = pts[ip]
        # visible region: breadth-first from the refined facet
        nv = 0
        nt = 0
        nh = 0
        vis[nv] = jf
        nv += 1
        state[jf] = 1
        touched[nt] = jf
        nt += 1
        head = 0
        while head < nv:
            f = vis[head]
            head += 1
            for r in range(6):
                g = NB[f, r]
                if state[g] == 0:
                    d = -BPL[g]
                    for j in range(6):
                        d += NU[g, j] * p[j]
                    touched[nt] = g
                    nt += 1
                    if d > tau:
                        state[g] = 1
                        vis[nv] = g
                        nv += 1
                    else:
                        state[g] = 2
                if state[g] == 2:
                    hor_f[nh] = f
                    hor_r[nh] = r
                    hor_g[nh] = g
                    nh += 1
        # new facets: horizon ridge + the new point (slot = the ridge's index in the new list)
        # slots for the new facets: freed in earlier iterations, or fresh (never this
        # iteration's visible facets, whose vertices and links are still read below)
        if n_free + (max_facets - top) < nh:
            return CAPACITY, lower, upper, it, n_pts, n_alive, best_u
        new_ids = np.empty(nh, dtype=np.int64)
        for q in range(nh):
            if n_free > 0:
                n_free -= 1
                new_ids[q] = free[n_free]
            else:
                new_ids[q] = top
                top += 1
        for q in range(nh):
            f = hor_f[q]
            r = hor_r[q]
            nf = new_ids[q]
            col = 0
            for j in range(6):
                if j != r:
                    F[nf, col] = F[f, j]
                    col += 1
            F[nf, 5] = ip
            NB[nf, 5] = hor_g[q]
            g = hor_g[q]
            found = False
            for j in range(6):
                if NB[g, j] == f:
                    NB[g, j] = nf
                    found = True
                    break
            if not found:
                return INCONSISTENT, lower, upper, it, n_pts, n_alive, best_u
            # each 4-vertex sub-ridge (ridge minus one vertex) as sorted 11-bit vertex indices,
            # with the entry number in the low 19 bits, so that one sort pairs them up
            for mm in range(5):
                cc = 0
                for j in range(5):
                    if j != mm:
                        quad[cc] = F[nf, j]
                        cc += 1
                for x in range(1, 4):  # insertion sort of four indices
                    y = quad[x]
                    z = x - 1
                    while z >= 0 and quad[z] > y:
                        quad[z + 1] = quad[z]
                        z -= 1
                    quad[z + 1] = y
                key = ((quad[0] * 2048 + quad[1]) * 2048 + quad[2]) * 2048 + quad[3]
                keys[q * 5 + mm] = key * 524288 + (q * 5 + mm)
        ks = np.sort(keys[: nh * 5])
        q = 0
        while q < nh * 5:
            kq = ks[q] >> 19
            if q + 1 >= nh * 5 or (ks[q + 1] >> 19) != kq:
                return INCONSISTENT, lower, upper, it, n_pts, n_alive, best_u
            if q + 2 < nh * 5 and (ks[q + 2] >> 19) == kq:
                return INCONSISTENT, lower, upper, it, n_pts, n_alive, best_u
            e1 = ks[q] & 524287
            e2 = ks[q + 1] & 524287
            NB[new_ids[e1 // 5], e1 % 5] = new_ids[e2 // 5]
            NB[new_ids[e2 // 5], e2 % 5] = new_ids[e1 // 5]
            q += 2
        for q in range(nh):
            nf = new_ids[q]
            ok, off, bmin = _plane(pts, F[nf], c, nu, piv_tol, A, nvec)
            if not ok:
                return INCONSISTENT, lower, upper, it, n_pts, n_alive, best_u
            NU[nf] = nu
            BPL[nf] = off
            BMIN[nf] = bmin
            alive[nf] = True
        # local convexity: across each ridge of a new facet, the neighbour's far vertex lies
        # below the new facet's plane
        for q in range(nh):
            nf = new_ids[q]
            for r in range(6):
                g = NB[nf, r]
                for j in range(6):
                    w = F[g, j]
                    inside = False
                    for t in range(6):
                        if F[nf, t] == w:
                            inside = True
                            break
                    if not inside:
                        d = -BPL[nf]
                        for t in range(6):
                            d += NU[nf, t] * pts[w, t]
                        if d > cvx_tol:
                            return INCONSISTENT, lower, upper, it, n_pts, n_alive, best_u
                        break
        for q in range(nt):
            state[touched[q]] = 0
        for q in range(nv):
            free[n_free] = vis[q]
            n_free += 1
            alive[vis[q]] = False
        n_alive += nh - nv
    lower = _nearest_facet(top, alive, BMIN)[1]
    return MAX_ITER, lower, upper, max_iter, n_pts, n_alive, best_u
