"""Compiled expanding-polytope kernel for the exact Q (the fast path of :mod:`quality.exact`).

The same algorithm as :func:`quality.exact.exact_quality` (grow an inner polytope ``P = conv(S)``
of support points of the exact wrench set ``W``, refine the facet nearest to the origin), with its
own convex-hull bookkeeping for 6-D simplicial facets, compiled with numba, so that one expansion
costs tens of microseconds instead of a Qhull update.

Facet ``f`` has vertices ``F[f]``, neighbours ``NB[f, r]`` (the facet across the ridge opposite
vertex ``r``), outward unit normal ``NU[f]``, plane offset ``BPL[f]`` and certified offset
``BMIN[f] = min_j NU[f] . v_j`` (``inf`` once the facet is gone).

**The hull.** The seven seeds farthest from each other's affine hull form a simplex (its centroid
``c`` orients every plane: the seed facets solve ``n . (v_j - c) = 1``); the other seeds and then
every support point are added by a beneath-beyond step (:func:`_insert`): the facets strictly
below the new point are found breadth-first from one of them, each ridge of that region's
boundary (the horizon) gets a new facet with the point as apex, and the new facets are linked to
each other through a hash table of their 4-vertex sub-ridges. A new facet's plane is the member
of its ridge's pencil through the apex, ``hf (g's plane) - hg (f's plane)`` from the apex's
heights over the visible ``f`` and the hidden ``g`` (a few dot products instead of a 6 x 6
solve), accepted when its six vertices lie on it within ``1e-12`` of the scale, else solved for.

**Why the lower bound is certified.** Every ray from the origin meets some facet simplex ``T``
of a closed, locally convex complex around ``c``; for a unit ``x`` and any unit ``nu`` the
meeting point ``y = t x`` in ``T`` has ``|y| >= nu . y >= min_j nu . v_j``, and ``[0, y]`` lies
in ``conv(S) <= W``, so ``h(x) >= t >= BMIN[f]``: the bound does not depend on how accurately the
normal was computed, only on the complex being a closed convex surface. The kernel keeps that
invariant by construction (each horizon sub-ridge paired exactly once, every new facet checked for
local convexity against all six neighbours) and reports failure otherwise; the caller then
retries with other random pulls, and finally falls back to Qhull.

**Joggle that stays inside ``W``.** Support points of ``W`` are often exactly degenerate (flat
faces of the Minkowski sum; for L1 whole families in one contact's 3-D subspace). Every point
``s`` is moved towards its own random point ``q`` of the seeds' hull (a random convex combination
of the seeds) by a random fraction of the way (at most ``seed_pull`` for the seeds, ``pull`` for
the rest); the moved point lies on the segment ``[s, q]`` inside ``W``, so the bound stays
certified and the degeneracy is broken.

Status codes returned by :func:`run_epa`: ``0`` converged, ``1`` iteration cap, ``2`` stalled
(no support point beyond the nearest facet), ``3`` a direction with ``h(u) <= atol`` (not force
closure), ``4`` inconsistent complex (retry, then fall back), ``5`` capacity exceeded
(``max_facets`` facets or ``MAX_POINTS`` points; the facet arrays and the sub-ridge table start
small and double as the hull grows).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from armhand.core import status
from armhand.core.arrays import FloatArray, IntArray

__all__ = ["run_epa", "support_point", "EPA_STATUS", "INCONSISTENT", "MAX_POINTS"]


#: Names of the kernel's status codes (the index is the code).
EPA_STATUS = (
    status.CONVERGED,
    status.MAX_ITERATIONS,
    status.STALLED,
    status.NOT_FORCE_CLOSURE,
    status.INCONSISTENT,
    status.CAPACITY,
)
CONVERGED, MAX_ITERATIONS, STALLED, NOT_FORCE_CLOSURE, INCONSISTENT, CAPACITY = range(6)

#: Most points of one run: the sub-ridge keys pack four 15-bit vertex indices.
MAX_POINTS = 32768

#: Initial facet capacity and sub-ridge table size of a run; both double as the hull grows
#: (up to the caller's ``max_facets`` and ``16 max_facets``).
_FIRST_CAPACITY = 1 << 14
_FIRST_TABLE = 1 << 12


@njit(cache=True)
def _grow(a: NDArray, n: int) -> NDArray:  # type: ignore[type-arg]
    """A copy of the 1-D array ``a`` with room for ``n`` entries (the first ``len(a)`` kept)."""
    out = np.empty(n, a.dtype)
    out[: a.shape[0]] = a
    return out


@njit(cache=True)
def _grow2(a: NDArray, n: int) -> NDArray:  # type: ignore[type-arg]
    """A copy of the 2-D array ``a`` with room for ``n`` rows (the first ``len(a)`` kept)."""
    out = np.empty((n, a.shape[1]), a.dtype)
    out[: a.shape[0]] = a
    return out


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
def _xnorm(nu: FloatArray, arm: float) -> float:
    """``|D nu|`` for ``D = diag(1, 1, 1, 1/arm, 1/arm, 1/arm)``: see :func:`run_epa`."""
    a = nu[0] * nu[0] + nu[1] * nu[1] + nu[2] * nu[2]
    b = nu[3] * nu[3] + nu[4] * nu[4] + nu[5] * nu[5]
    return np.sqrt(a + b / (arm * arm))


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
def _pencil_plane(
    NU: FloatArray, BPL: FloatArray, f: int, g: int, hf: float, hg: float, pts: FloatArray,
    verts: IntArray, nu: FloatArray, res_tol: float,
) -> tuple[bool, float, float]:  # fmt: skip
    """Plane through the ridge of the visible ``f`` and hidden ``g`` and the new point.

    The hyperplanes through a ridge form a pencil, so the new facet's plane is
    ``hf (NU[g] . x - BPL[g]) - hg (NU[f] . x - BPL[f]) = 0`` with the new point's heights
    ``hf > 0 >= hg`` above the two planes: it passes through the ridge and the point, and the
    coefficients' signs keep the interior on its negative side. It is accepted only if all six
    vertices lie within ``res_tol`` of it (``ok = False`` otherwise; the caller then solves for
    the plane with :func:`_plane`). Writes the unit normal into ``nu``; returns
    ``(ok, offset, certified offset)``.
    """
    a = hf
    b = -hg
    norm = 0.0
    for j in range(6):
        x = a * NU[g, j] + b * NU[f, j]
        nu[j] = x
        norm += x * x
    norm = np.sqrt(norm)
    if not (norm > 0.0 and np.isfinite(norm)):
        return False, 0.0, 0.0
    off = (a * BPL[g] + b * BPL[f]) / norm
    for j in range(6):
        nu[j] /= norm
    bmin = np.inf
    for i in range(6):
        d = 0.0
        v = verts[i]
        for j in range(6):
            d += nu[j] * pts[v, j]
        if abs(d - off) > res_tol:
            return False, 0.0, 0.0
        bmin = min(bmin, d)
    return True, off, bmin


@njit(cache=True)
def _height(NU: FloatArray, BPL: FloatArray, f: int, pts: FloatArray, w: int) -> float:
    """Signed height of point ``w`` above the plane of facet ``f``."""
    d = -BPL[f]
    for t in range(6):
        d += NU[f, t] * pts[w, t]
    return d


@njit(cache=True)
def _nearest_facet(top: int, BMIN: FloatArray) -> tuple[int, float]:
    """The live facet with the smallest certified offset (dead ones hold ``inf``), and it."""
    jf = -1
    lower = np.inf
    for f in range(top):
        if BMIN[f] < lower:
            lower = BMIN[f]
            jf = f
    return jf, lower


@njit(cache=True)
def _closed(lower: float, upper: float, rtol: float, atol: float) -> bool:
    """Stopping test: ``lower > 0`` and ``upper - lower <= rtol upper + atol``."""
    return lower > 0.0 and upper - lower <= rtol * upper + atol


@njit(cache=True)
def _subridge_key(F: IntArray, nf: int, mm: int, quad: IntArray) -> int:
    """Key of the sub-ridge of new facet ``nf`` without ridge vertex ``F[nf, mm]``.

    The four remaining ridge vertices (the new point, shared by all new facets, is left out),
    sorted, packed as 15-bit fields (``MAX_POINTS``).
    """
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
    return ((quad[0] * 32768 + quad[1]) * 32768 + quad[2]) * 32768 + quad[3]


@njit(cache=True)
def _initial_simplex(pts: FloatArray, n: int, order: IntArray, tol: float) -> bool:
    """Reorder ``order`` so that its first seven points are affinely independent.

    Greedy: the point farthest from the seeds' centroid, then each time the point farthest from
    the affine hull of those chosen (Gram-Schmidt on the differences). ``False`` when no point
    is farther than ``tol`` (the seeds do not span six dimensions).
    """
    basis = np.zeros((6, 6))
    c = np.zeros(6)
    for i in range(n):
        for j in range(6):
            c[j] += pts[i, j] / n
    r = np.empty(6)
    rbest = np.empty(6)  # the chosen point's residual (its direction joins the basis)
    for step in range(7):
        best = -1.0
        bi = step
        for a in range(step, n):
            i = order[a]
            for j in range(6):
                r[j] = pts[i, j] - (c[j] if step == 0 else pts[order[0], j])
            for b in range(step - 1):
                d = 0.0
                for j in range(6):
                    d += r[j] * basis[b, j]
                for j in range(6):
                    r[j] -= d * basis[b, j]
            d = 0.0
            for j in range(6):
                d += r[j] * r[j]
            if d > best:
                best = d
                bi = a
                rbest[:] = r
        if np.sqrt(best) <= tol:
            return False
        tmp = order[step]
        order[step] = order[bi]
        order[bi] = tmp
        if step > 0:  # the new direction, orthonormalised
            for j in range(6):
                basis[step - 1, j] = rbest[j] / np.sqrt(best)
    return True


@njit(cache=True)
def _pull(pts: FloatArray, ip: int, S: FloatArray, frac: float) -> None:
    """Move point ``ip`` a random fraction ``<= frac`` of the way to a random point of conv(S)."""
    n = S.shape[0]
    w = np.empty(n)
    tot = 0.0
    for i in range(n):
        w[i] = np.random.random() + 1e-3
        tot += w[i]
    t = np.random.random() * frac
    for j in range(6):
        q = 0.0
        for i in range(n):
            q += w[i] * S[i, j]
        pts[ip, j] += t * (q / tot - pts[ip, j])


@njit(cache=True)
def _insert(
    ip: int, jf: int, pts: FloatArray, c: FloatArray,
    F: IntArray, NB: IntArray, NU: FloatArray, BPL: FloatArray, BMIN: FloatArray,
    state: NDArray[np.int8], HGT: FloatArray, vis: IntArray, touched: IntArray,
    hor_f: IntArray, hor_r: IntArray, hor_g: IntArray, free: IntArray,
    HK: IntArray, HV: IntArray, HU: NDArray[np.bool_], work: FloatArray, A: FloatArray,
    quad: IntArray, top: int, n_free: int, tols: FloatArray,
) -> tuple[int, int, int, int]:  # fmt: skip
    """Add point ``ip``, visible from facet ``jf``, to the complex (one beneath-beyond step).

    The visible region (strictly above the plane; a threshold above 0 leaves folds) is grown
    breadth-first from ``jf``; each horizon ridge gets a new facet with the point as apex, whose
    plane comes from the pencil of its ridge (:func:`_pencil_plane`, else :func:`_plane`); new
    facets are linked to each other through a hash table of their sub-ridges (each must pair
    exactly once) and checked for local convexity across every ridge.

    Returns:
        ``(status, top, n_free, change in the number of facets)``; status ``-1`` ok, else
        ``INCONSISTENT`` or ``CAPACITY`` (the facet arrays or the sub-ridge table are too
        small; the complex is then unchanged, so the step can be retried after growing them).
    """
    piv_tol, res_tol, cvx_tol = tols[0], tols[1], tols[2]
    max_facets = F.shape[0]
    nu = work[:6]
    nvec = work[6:12]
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
                d = _height(NU, BPL, g, pts, ip)
                HGT[g] = d
                touched[nt] = g
                nt += 1
                if d > 0.0:
                    state[g] = 1
                    vis[nv] = g
                    nv += 1
                else:
                    state[g] = 2
            if state[g] == 2:
                if nh == hor_f.shape[0]:
                    for q in range(nt):
                        state[touched[q]] = 0
                    return CAPACITY, top, n_free, 0
                hor_f[nh] = f
                hor_r[nh] = r
                hor_g[nh] = g
                nh += 1
    # slots for the new facets: freed in earlier steps, or fresh (never this step's visible
    # facets, whose vertices and links are still read below); when they or the sub-ridge table
    # do not suffice, nothing has changed yet: the caller grows the arrays and calls again
    size = 64
    while size < 10 * nh:
        size *= 2
    if n_free + (max_facets - top) < nh or size > HK.shape[0]:
        for q in range(nt):
            state[touched[q]] = 0
        return CAPACITY, top, n_free, 0
    new_ids = np.empty(nh, dtype=np.int64)
    for q in range(nh):
        if n_free > 0:
            n_free -= 1
            new_ids[q] = free[n_free]
        else:
            new_ids[q] = top
            top += 1
    mask = size - 1
    HU[:size] = False
    n_open = 0
    for q in range(nh):  # new facet q: horizon ridge q + the new point
        f = hor_f[q]
        r = hor_r[q]
        g = hor_g[q]
        nf = new_ids[q]
        col = 0
        for j in range(6):
            if j != r:
                F[nf, col] = F[f, j]
                col += 1
        F[nf, 5] = ip
        NB[nf, 5] = g
        far = -1
        for j in range(6):
            if NB[g, j] == f:
                NB[g, j] = nf
                far = F[g, j]  # g's vertex off the horizon ridge
                break
        if far < 0:
            return INCONSISTENT, top, n_free, 0
        ok, off, bmin = _pencil_plane(NU, BPL, f, g, HGT[f], HGT[g], pts, F[nf], nu, res_tol)
        if not ok:
            ok, off, bmin = _plane(pts, F[nf], c, nu, piv_tol, A, nvec)
            if not ok:
                return INCONSISTENT, top, n_free, 0
        NU[nf] = nu
        BPL[nf] = off
        BMIN[nf] = bmin / _xnorm(nu, tols[3])  # the distance in wrench space
        state[nf] = 0
        # local convexity across the horizon ridge (the point is below g's plane: g is hidden)
        if _height(NU, BPL, nf, pts, far) > cvx_tol:
            return INCONSISTENT, top, n_free, 0
        # pair each sub-ridge with the other new facet on it (exactly one)
        for mm in range(5):
            key = _subridge_key(F, nf, mm, quad)
            slot = ((key * -7046029254386353131) >> 20) & mask  # Fibonacci hashing
            while True:
                if not HU[slot]:  # empty: wait here for the partner
                    HU[slot] = True
                    HK[slot] = key
                    HV[slot] = 5 * q + mm
                    n_open += 1
                    break
                if HK[slot] == key:
                    e2 = HV[slot]
                    if e2 < 0:  # a third facet on this sub-ridge
                        return INCONSISTENT, top, n_free, 0
                    HV[slot] = -1
                    n_open -= 1
                    f2 = new_ids[e2 // 5]
                    m2 = e2 % 5
                    NB[nf, mm] = f2
                    NB[f2, m2] = nf
                    # local convexity: each one's off-ridge vertex below the other's plane
                    if _height(NU, BPL, nf, pts, F[f2, m2]) > cvx_tol:
                        return INCONSISTENT, top, n_free, 0
                    if _height(NU, BPL, f2, pts, F[nf, mm]) > cvx_tol:
                        return INCONSISTENT, top, n_free, 0
                    break
                slot = (slot + 1) & mask
    if n_open != 0:  # a sub-ridge of the horizon without its partner
        return INCONSISTENT, top, n_free, 0
    for q in range(nt):
        state[touched[q]] = 0
    for q in range(nv):
        free[n_free] = vis[q]
        n_free += 1
        BMIN[vis[q]] = np.inf
    return -1, top, n_free, nh - nv


@njit(cache=True)
def _insert_growing(
    ip: int, jf: int, pts: FloatArray, c: FloatArray,
    F: IntArray, NB: IntArray, NU: FloatArray, BPL: FloatArray, BMIN: FloatArray,
    state: NDArray[np.int8], HGT: FloatArray, vis: IntArray, touched: IntArray,
    hor_f: IntArray, hor_r: IntArray, hor_g: IntArray, free: IntArray,
    HK: IntArray, HV: IntArray, HU: NDArray[np.bool_], work: FloatArray, A: FloatArray,
    quad: IntArray, top: int, n_free: int, tols: FloatArray, max_facets: int,
) -> tuple:  # type: ignore[type-arg]  # fmt: skip
    """:func:`_insert`, retried after doubling the facet arrays (up to ``max_facets``) and the
    sub-ridge table (up to 16 x that) for as long as it reports ``CAPACITY`` and can grow (a
    ``CAPACITY`` step leaves the complex unchanged).

    Returns:
        ``(status, top, n_free, dn)`` of the last :func:`_insert`, then the (possibly
        reallocated) arrays ``F, NB, NU, BPL, BMIN, state, HGT, free, vis, touched, hor_f,
        hor_r, hor_g, HK, HV, HU``.
    """
    while True:
        code, top, n_free, dn = _insert(
            ip, jf, pts, c, F, NB, NU, BPL, BMIN, state, HGT, vis, touched, hor_f, hor_r,
            hor_g, free, HK, HV, HU, work, A, quad, top, n_free, tols,
        )  # fmt: skip
        if code != CAPACITY or (F.shape[0] >= max_facets and HK.shape[0] >= 16 * max_facets):
            break
        if F.shape[0] < max_facets:  # grow (the step left the complex unchanged)
            n = min(2 * F.shape[0], max_facets)
            F, NB, NU, BPL, BMIN = (
                _grow2(F, n),
                _grow2(NB, n),
                _grow2(NU, n),
                _grow(BPL, n),
                _grow(BMIN, n),
            )
            state, HGT, free, vis = (
                _grow(state, n),
                _grow(HGT, n),
                _grow(free, n),
                _grow(vis, n),
            )
            touched, hor_f, hor_r, hor_g = (
                _grow(touched, n),
                _grow(hor_f, n),
                _grow(hor_r, n),
                _grow(hor_g, n),
            )
        if HK.shape[0] < 16 * max_facets:
            HK, HV, HU = (
                _grow(HK, 2 * HK.shape[0]),
                _grow(HV, 2 * HK.shape[0]),
                _grow(HU, 2 * HK.shape[0]),
            )
    return (
        code, top, n_free, dn, F, NB, NU, BPL, BMIN, state, HGT, free, vis, touched, hor_f,
        hor_r, hor_g, HK, HV, HU,
    )  # fmt: skip


@njit(cache=True)
def run_epa(
    Gf: FloatArray, n_contacts: int, k: int, mu: float, gamma: float, linf: bool,
    S: FloatArray, seed_pull: float, pull: float, rng_seed: int,
    upper0: float, u0: FloatArray, rtol: float, atol: float, max_iterations: int, max_facets: int,
    arm: float,
) -> tuple[int, float, float, int, int, int, FloatArray]:  # fmt: skip
    """Expand an inner polytope of ``W`` from the support points ``S`` of the seed directions.

    The hull lives in coordinates ``y = D x`` with ``D = diag(1, 1, 1, 1/arm, 1/arm, 1/arm)``
    (torques divided by the torque arm), where force and torque are of one magnitude whatever
    the grasp's size, so the relative tolerances hold at any scale. ``Gf`` and ``S`` are given
    in those coordinates. Distances are those of wrench space: a facet ``nu . y = b`` is
    ``(D nu) . x = b``, at distance ``b / |D nu|`` (:func:`_xnorm`); the support value in the
    wrench direction ``u = D nu / |D nu|`` is ``h_y(nu) / |D nu|``. Bounds, the direction
    returned and the stopping test are all in wrench space.

    Args:
        Gf: ``(6, N k)`` stacked grasp matrices, torque rows divided by ``arm``.
        n_contacts: number of contacts ``N``.
        k: force coordinates per contact (3 hard, 4 soft).
        mu: Coulomb friction coefficient.
        gamma: torsional coefficient (soft contacts).
        linf: L-inf metric (Minkowski sum) if true, else L1 (hull of the union).
        S: ``(n0, 6)`` seed support points (torques divided by ``arm``).
        seed_pull: largest fraction of the way each seed is pulled towards a random point of
            ``conv(S)``.
        pull: the same for every added support point.
        rng_seed: seed of the pulls' random numbers (numba's generator).
        upper0: the best upper bound so far (from the seeds).
        u0: its direction.
        rtol: relative gap at which to stop.
        atol: absolute gap at which to stop.
        max_iterations: expansion cap.
        max_facets: facet capacity (the arrays start smaller and double as needed).
        arm: the torque arm (m) dividing the torque coordinates.

    Returns:
        ``(status, lower, upper, iterations, points, facets, best_u)``.
    """
    np.random.seed(rng_seed)
    n0 = S.shape[0]
    max_pts = n0 + max_iterations + 1
    best_u = u0.copy()
    if n0 < 7 or max_pts > MAX_POINTS:  # sub-ridge keys hold 15-bit vertex indices
        return CAPACITY, 0.0, upper0, 0, n0, 0, best_u
    pts = np.empty((max_pts, 6))
    for i in range(n0):
        for j in range(6):
            pts[i, j] = S[i, j]
        _pull(pts, i, S, seed_pull)
    scale = 0.0
    for i in range(n0):
        for j in range(6):
            scale = max(scale, abs(pts[i, j] - pts[0, j]))
    # pivot, pencil and convexity tolerances; the torque arm of the coordinates
    tols = np.array([1e-14 * scale, 1e-12 * scale, 1e-11 * scale, arm])
    order = np.arange(n0)
    if not _initial_simplex(pts, n0, order, 1e-9 * scale):
        return INCONSISTENT, 0.0, upper0, 0, n0, 0, best_u
    # facets: vertices, neighbours, unit normal, plane offset, certified offset (inf: dead),
    # this step's visibility state (0 unknown, 1 visible, 2 hidden), the new point's height
    cap = min(max_facets, _FIRST_CAPACITY)
    F = np.empty((cap, 6), dtype=np.int64)
    NB = np.empty((cap, 6), dtype=np.int64)
    NU = np.empty((cap, 6))
    BPL = np.empty(cap)
    BMIN = np.empty(cap)
    state = np.empty(cap, dtype=np.int8)
    HGT = np.empty(cap)
    work = np.empty(12)
    A = np.empty((6, 7))
    quad = np.empty(4, dtype=np.int64)
    HK = np.empty(_FIRST_TABLE, dtype=np.int64)  # sub-ridge table: key,
    HV = np.empty(_FIRST_TABLE, dtype=np.int64)  # entry 5 q + mm waiting for its partner (-1:
    HU = np.empty(_FIRST_TABLE, dtype=np.bool_)  # paired), slot in use in this step
    free = np.empty(cap, dtype=np.int64)
    vis = np.empty(cap, dtype=np.int64)
    touched = np.empty(cap, dtype=np.int64)
    hor_f = np.empty(cap, dtype=np.int64)
    hor_r = np.empty(cap, dtype=np.int64)
    hor_g = np.empty(cap, dtype=np.int64)
    # the simplex of the first seven: facet f omits vertex order[f]; the facet across the
    # ridge opposite vertex order[r] omits that vertex too, so it is facet r
    c = np.zeros(6)
    for a in range(7):
        for j in range(6):
            c[j] += pts[order[a], j] / 7.0
    for f in range(7):
        col = 0
        for a in range(7):
            if a != f:
                F[f, col] = order[a]
                NB[f, col] = a
                col += 1
        ok, off, bmin = _plane(pts, F[f], c, work[:6], tols[0], A, work[6:12])
        if not ok:
            return INCONSISTENT, 0.0, upper0, 0, n0, 0, best_u
        NU[f] = work[:6]
        BPL[f] = off
        BMIN[f] = bmin / _xnorm(NU[f], arm)
        state[f] = 0
    top = 7
    n_free = 0
    n_alive = 7
    for a in range(7, n0):  # the other seeds, where they lie outside
        ip = order[a]
        jf = -1
        hmax = 0.0
        for f in range(top):
            if BMIN[f] < np.inf:
                d = _height(NU, BPL, f, pts, ip)
                if d > hmax:
                    hmax = d
                    jf = f
        if jf < 0:
            continue
        HGT[jf] = hmax
        (
            code, top, n_free, dn, F, NB, NU, BPL, BMIN, state, HGT, free, vis, touched, hor_f,
            hor_r, hor_g, HK, HV, HU,
        ) = _insert_growing(
            ip, jf, pts, c, F, NB, NU, BPL, BMIN, state, HGT, vis, touched, hor_f, hor_r,
            hor_g, free, HK, HV, HU, work, A, quad, top, n_free, tols, max_facets,
        )  # fmt: skip
        if code >= 0:
            return code, 0.0, upper0, 0, n0, n_alive, best_u
        n_alive += dn
    n_pts = n0
    upper = upper0
    s = np.empty(6)
    u = np.empty(6)
    for it in range(1, max_iterations + 1):
        jf, lower = _nearest_facet(top, BMIN)
        if _closed(lower, upper, rtol, atol):
            return CONVERGED, lower, upper, it - 1, n_pts, n_alive, best_u
        for j in range(6):
            u[j] = NU[jf, j]
        hv = support_point(Gf, n_contacts, k, mu, gamma, linf, u, s)
        xn = _xnorm(u, arm)  # h(D u / |D u|) = hv / xn in wrench space
        if hv / xn < upper:
            upper = hv / xn
            for j in range(6):
                best_u[j] = u[j] / xn if j < 3 else u[j] / (arm * xn)
            if upper <= atol:
                return NOT_FORCE_CLOSURE, 0.0, upper, it, n_pts, n_alive, best_u
        ip = n_pts
        for j in range(6):
            pts[ip, j] = s[j]
        _pull(pts, ip, S, pull)  # (stays inside W)
        HGT[jf] = _height(NU, BPL, jf, pts, ip)
        if (hv - BPL[jf]) / xn <= 0.25 * max(rtol * upper, atol) or HGT[jf] <= 0.0:
            # (upper may have dropped onto the bracket with this very support value)
            status = CONVERGED if _closed(lower, upper, rtol, atol) else STALLED
            return status, lower, upper, it, n_pts, n_alive, best_u
        n_pts += 1
        (
            code, top, n_free, dn, F, NB, NU, BPL, BMIN, state, HGT, free, vis, touched, hor_f,
            hor_r, hor_g, HK, HV, HU,
        ) = _insert_growing(
            ip, jf, pts, c, F, NB, NU, BPL, BMIN, state, HGT, vis, touched, hor_f, hor_r,
            hor_g, free, HK, HV, HU, work, A, quad, top, n_free, tols, max_facets,
        )  # fmt: skip
        if code >= 0:
            return code, lower, upper, it, n_pts, n_alive, best_u
        n_alive += dn
    lower = _nearest_facet(top, BMIN)[1]
    return MAX_ITERATIONS, lower, upper, max_iterations, n_pts, n_alive, best_u
