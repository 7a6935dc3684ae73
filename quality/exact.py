"""Exact Ferrari-Canny Q (L-inf and L1, hard and soft finger) with a certified bracket.

``Q = min_{|u| = 1} h(u)`` for the support function ``h`` of the exact coupled grasp wrench set
``W`` (:mod:`quality.wrench_set`). The algorithm grows an inner polytope ``P = conv(S)`` from
support points ``S`` of ``W`` (an expanding-polytope scheme in the spirit of Zheng's method [26] of
Chapter 3; one of the two engines below does the facet bookkeeping):

1. seed ``S`` with the support points along the 12 coordinate directions ``+-e_k``;
2. take the facet of ``P`` nearest to the origin (outward unit normal ``u``, plane distance ``b``),
   evaluate ``h(u)`` and add the support point ``s(u)`` (``batch`` nearest facets per iteration);
3. since ``P`` is inside ``W``, ``lower = max(0, min b) <= Q``; since ``h(u) >= Q`` for every unit
   ``u``, ``upper = min`` of every evaluated ``h(u) >= Q``;
4. stop when ``upper - lower <= rtol * upper + atol``, or at the iteration or time cap.

Both engines build the hull in coordinates ``y = D x``, ``D = diag(1, 1, 1, 1/a, 1/a, 1/a)`` with
the torque arm ``a`` (:attr:`quality.grasp.Grasp.arm`): force and torque then have one magnitude
whatever the grasp's size, so every relative tolerance (rank test, pivots, joggles) holds at any
scale, and a grasp scaled by ``s`` gets the same relative bracket. Bounds are converted back: a
facet ``nu . y = b`` lies at distance ``b / |D nu|`` from the origin of wrench space.

On the Qhull engine, Qhull gets the points after a known random joggle of at most
``J = 1e-12 max|D S|`` per coordinate (more, in steps, if Qhull still reports a precision error);
the joggled hull lies within ``sqrt(6) J`` of ``D P``, so each facet's distance is reduced by
``sqrt(6) J / |D nu|`` and ``lower`` stays certified. On a Qhull precision error the hull is
rebuilt from scratch with the next larger joggle.

Two engines do the facet bookkeeping. The default (``engine="auto"``) is the compiled kernel of
:mod:`quality.epa` (its own beneath-beyond hull: breadth-first visible region, planes from the
ridge pencil, horizon paired through a hash table, every new facet checked for local convexity;
points joggled by pulling them a small random fraction of the way towards an interior point, so
they stay inside ``W``). When the kernel reports an inconsistent complex it is rerun with the seeds
pulled further and from more seed directions (``_ATTEMPTS``; ``details["attempts"]``); when that
fails too, or it stalls, the computation restarts on scipy's incremental Qhull (``engine="qhull"``,
the loop below), from the kernel's best bounds (the best bracket of both engines is kept), and
``details["fallback_from"]`` says why. The kernel's caps (iterations; facets, whose arrays
double as the hull grows) end the computation there: its random pulls are seeded, so its result
is a function of the input alone, never of wall time.

When the origin stays outside ``P`` the dual SOCP of
:func:`quality.force_closure.separating_direction` is solved once: a separating direction certifies
``Q = 0`` (not force closure); otherwise the expansion continues and must enclose the origin.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from armhand.core.arrays import FloatArray
from armhand.core.status import (
    CONVERGED,
    INCONSISTENT,
    MAX_ITERATIONS,
    MAX_TIME,
    NOT_FORCE_CLOSURE,
    NUMERICAL_ERROR,
    RANK_DEFICIENT,
    STALLED,
)
from armhand.core.validation import as_choice
from quality import kernel
from quality.force_closure import _rank_of, separating_direction
from quality.grasp import Grasp
from quality.result import QualityResult
from quality.wrench_set import Metric, WrenchSet, check_metric

__all__ = ["exact_quality", "DEFAULT_RTOL", "ENGINES"]


#: Default relative gap of the certified bracket.
DEFAULT_RTOL = 1e-6

#: Relative joggles tried in turn when Qhull reports a precision error.
_JOGGLES = (1e-12, 1e-10, 1e-8)

_SEEDS = np.vstack([np.eye(6), -np.eye(6)])

#: Engines of :func:`exact_quality`.
ENGINES = ("auto", "epa", "qhull")

#: Largest fraction of the way a point is pulled towards an interior point (keeps it in ``W``).
_PULL = 1e-10

#: The kernel's successive attempts (seed pull, whether ``_MORE_SEEDS`` join the axes): when its
#: complex fails a consistency check (exactly degenerate seeds, e.g. L1 support points that span
#: only a 5-D affine subspace), it is rerun with the seeds pulled further inside (they stay in
#: ``W``; the added points keep ``_PULL``) and from more seed directions.
_ATTEMPTS = ((1e-8, False), (1e-6, True), (1e-4, True))

#: 24 fixed unit directions (seeded draw) that join the 12 axes after a failed attempt.
_MORE_SEEDS = np.random.default_rng(2021).normal(size=(24, 6))
_MORE_SEEDS /= np.linalg.norm(_MORE_SEEDS, axis=1, keepdims=True)

#: Facet cap of the compiled kernel (about 220 bytes a facet, so about 230 MB at most; its arrays
#: start small and double as needed). With its iteration cap it bounds the kernel's cost.
_EPA_MAX_FACETS = 1 << 20

#: Kernel statuses after which ``engine="auto"`` restarts on Qhull: numerical failures of the
#: kernel's own bookkeeping. Not its caps (``max_iterations``, ``capacity``): Qhull grows the
#: same hull more slowly and would stop at its time cap, which makes a result depend on wall
#: time (a kernel run is a function of its input alone: its random pulls are seeded).
_FALL_BACK_ON = (INCONSISTENT, STALLED)


def exact_quality(
    grasp: Grasp,
    metric: Metric | str = "linf",
    rtol: float = DEFAULT_RTOL,
    atol: float = 1e-12,
    max_iterations: int = 2000,
    time_budget_s: float = 5.0,
    batch: int = 1,
    incremental: bool = False,
    engine: str = "auto",
) -> QualityResult:
    """Exact Q-distance of ``grasp`` with a certified bracket ``lower <= Q <= upper``: the rank
    test, the upper bound of 12 seed directions, then the compiled polytope expansion
    (:func:`_kernel_engine`) and, where it fails or is not asked for, Qhull's
    (:func:`_qhull_engine`).

    Args:
        grasp: the grasp (points, inward normals, ``mu``, ``gamma``, hard/soft, centre).
        metric: ``"linf"`` (normal forces <= 1, Minkowski sum 3.8) or ``"l1"`` (3.9).
        rtol: relative gap at which to stop.
        atol: absolute gap at which to stop (for Q near zero), in newtons per metre of torque
            arm below 1 m: the gap used is ``atol * min(1, grasp.arm)``, so that it shrinks with
            the torques of a small grasp (Q of a grasp scaled by ``s < 1`` is at least ``s`` times
            the unscaled Q) and a scaled grasp gets the same relative bracket.
        max_iterations: iteration cap (polytope expansions).
        time_budget_s: time cap (s); the bracket found so far is returned with status
            ``"max_time"``.
        batch: facets refined per iteration (the nearest ones).
        incremental: grow one Qhull hull point by point instead of rebuilding it (Qhull engine;
            about 3x faster, but off by default: scipy's incremental Qhull can end the whole
            process on a topology error, Qhull's exit code 7 with no exception, which a banana
            L1 grasp of the quality benchmark hit).
        engine: ``"auto"`` (the compiled kernel of :mod:`quality.epa`, rerun with other seeds
            when its complex fails a consistency check (``details["attempts"]``), falling back to
            Qhull when that keeps failing or it does not converge), ``"epa"`` (the kernel only;
            its last status is returned as is) or ``"qhull"`` (scipy's Qhull only).

    Returns:
        A :class:`QualityResult` (``method="exact"``); ``q`` is the bracket's midpoint, or 0 when
        the grasp is certified not force closure (``status`` ``"rank_deficient"`` or
        ``"not_force_closure"``, ``weakest_wrench`` then a direction with ``h(u) = 0``).
        ``time_s`` excludes the kernel's one-time load (or, on first use, compile) in this
        process (:mod:`quality.kernel`); the call that paid it has it in ``details["load_s"]``.
    """
    m = check_metric("metric", metric)
    engine = as_choice("engine", engine, ENGINES)
    call = _Call(time.perf_counter(), m, WrenchSet(grasp, m), float(atol) * min(1.0, grasp.arm))
    rank, null_dir = _rank_of(call.ws._Gflat, grasp.arm)
    if rank < 6:
        return call.done(0.0, 0.0, 0.0, False, 0, RANK_DEFICIENT, null_dir)
    h, P = call.ws.support(_SEEDS)
    j = int(np.argmin(h))
    br = _Bracket(float(h[j]), _SEEDS[j].copy())
    if br.upper <= call.atol:
        return call.done(0.0, 0.0, br.upper, False, 0, NOT_FORCE_CLOSURE, br.best_u)
    fallback_reason = ""
    if engine in ("auto", "epa"):
        out = _kernel_engine(call, br, P, engine, rtol, max_iterations)
        if isinstance(out, QualityResult):
            return out
        fallback_reason = out
    return _qhull_engine(call, br, P, grasp, rtol, max_iterations, time_budget_s, batch,
                         incremental, fallback_reason)  # fmt: skip


@dataclass
class _Call:
    """One call of :func:`exact_quality`: its clock, metric, wrench set and absolute gap."""

    t0: float
    m: Metric
    ws: WrenchSet
    atol: float
    load_s: float = 0.0  # the kernel's one-time load or compile in this process, not in time_s

    def elapsed(self) -> float:
        """Seconds of this call, the kernel's load left out."""
        return time.perf_counter() - self.t0 - self.load_s

    def done(
        self, q: float, lo: float, up: float, fc: bool, it: int, status: str, u: FloatArray | None
    ) -> QualityResult:
        """The result, timed."""
        out = QualityResult(q, lo, up, fc, it, self.elapsed(), status, u, "exact", self.m)
        if self.load_s > 0:
            out.details["load_s"] = self.load_s
        return out


@dataclass
class _Bracket:
    """The best certified bounds so far: ``upper = h(best_u)`` and ``lower`` (the kernel's)."""

    upper: float
    best_u: FloatArray
    lower: float = 0.0


def _kernel_engine(
    call: _Call, br: _Bracket, P: FloatArray, engine: str, rtol: float, max_iterations: int
) -> QualityResult | str:
    """The compiled kernel's attempts (:data:`_ATTEMPTS`; more seed directions from the second):
    the result, or the reason to fall back to Qhull (``engine="auto"``); ``br`` keeps the best
    certified bracket across attempts and engines."""
    from quality.epa import MAX_POINTS

    ws, atol = call.ws, call.atol
    call.load_s = kernel.ensure_loaded()  # numba's import and the kernel: once per process
    S = P
    fallback_reason = ""
    for attempt, (pull, more_seeds) in enumerate(_ATTEMPTS):
        if more_seeds and len(S) == len(P):
            he, Pe = ws.support(_MORE_SEEDS)
            S = np.vstack([P, Pe])
            je = int(np.argmin(he))
            if he[je] < br.upper:
                br.upper, br.best_u = float(he[je]), _MORE_SEEDS[je].copy()
                if br.upper <= atol:
                    return call.done(0.0, 0.0, br.upper, False, 0, NOT_FORCE_CLOSURE, br.best_u)
        kernel_iter = min(max_iterations, MAX_POINTS - len(S) - 1)
        fast = _run_compiled(ws, S, br.upper, br.best_u, rtol, atol, kernel_iter, attempt, pull)
        name, lo_f, up_f, it_f, n_pts, n_fac, u_f = fast
        if name == NOT_FORCE_CLOSURE:
            out = call.done(0.0, 0.0, up_f, False, it_f, name, u_f)
            out.details.update(engine="epa", attempts=attempt + 1.0)
            return out
        # every run's bounds are certified (a failed step leaves the last closed complex's
        # lower bound): keep the best bracket across attempts and engines
        br.lower = max(br.lower, lo_f)
        if up_f < br.upper:
            br.upper, br.best_u = up_f, u_f
        last_attempt = attempt + 1 == len(_ATTEMPTS)
        if (
            name == CONVERGED
            or (engine == "epa" and (name != INCONSISTENT or last_attempt))
            or (engine == "auto" and name not in _FALL_BACK_ON)
        ):
            lo, up = br.lower, br.upper
            closed = lo > 0 and up - lo <= rtol * up + atol
            status = CONVERGED if closed else name
            out = call.done(0.5 * (lo + up), lo, up, lo > 0, it_f, status, br.best_u)
            out.details.update(
                points=float(n_pts), facets=float(n_fac), engine="epa", attempts=attempt + 1.0
            )
            return out
        fallback_reason = name
        if name != INCONSISTENT:
            break  # a cap or a stall: another pull would not change it
    return fallback_reason


def _qhull_engine(
    call: _Call, br: _Bracket, P: FloatArray, grasp: Grasp, rtol: float, max_iterations: int,
    time_budget_s: float, batch: int, incremental: bool, fallback_reason: str,
) -> QualityResult:  # fmt: skip
    """The polytope expansion on scipy's Qhull, rebuilt each iteration (or grown, with
    ``incremental``), joggled more when Qhull fails; the separating-direction test decides a
    grasp whose lower bound stays at 0."""
    ws, atol = call.ws, call.atol
    rng = np.random.default_rng(12345)
    d = _torque_weights(grasp)  # the hull is built on y = D x (torques / torque arm)
    Y = P * d
    scale = float(np.abs(Y).max())
    jog_level = 0
    checked_fc = False
    lower = 0.0
    status = MAX_ITERATIONS
    it = 0
    n_facets = 0
    hull: ConvexHull | None = None
    pending = Y
    for it in range(1, max_iterations + 1):
        jog = _JOGGLES[jog_level] * scale
        try:
            hull = _joggled_hull(hull, Y, pending, jog, rng, incremental)
        except QhullError:
            if hull is not None and incremental:
                hull.close()
            hull = None
            if jog_level + 1 < len(_JOGGLES):
                jog_level += 1
                continue
            status = NUMERICAL_ERROR
            break
        eq = hull.equations
        xn, off, margin = _facet_offsets(eq, d, jog)
        n_facets = len(off)
        dmin = float((off - margin).min())
        lower = max(0.0, dmin, br.lower)
        if lower > 0 and br.upper - lower <= rtol * br.upper + atol:
            status = CONVERGED
            break
        if lower <= 0 and not checked_fc and it >= 8:
            checked_fc = True
            sep = separating_direction(grasp)
            if sep is not None:
                hs = float(ws.value(sep[None])[0])
                return call.done(0.0, 0.0, min(br.upper, hs), False, it, NOT_FORCE_CLOSURE, sep)
        if call.elapsed() > time_budget_s:
            status = MAX_TIME
            break
        new = _support_points(ws, br, eq, d, xn, off, margin, batch, rtol, atol)
        if new is None:  # a direction the grasp cannot resist: a certificate of Q = 0
            if incremental:
                hull.close()
            return call.done(0.0, 0.0, br.upper, False, it, NOT_FORCE_CLOSURE, br.best_u)
        if len(new) == 0:  # (converged only where the stated gap holds, not merely dmin > 0)
            closed = lower > 0 and br.upper - lower <= rtol * br.upper + atol
            status = CONVERGED if closed else STALLED
            break
        P = np.vstack([P, new])
        Y = np.vstack([Y, new * d])
        pending = new * d
        if not incremental:
            hull = None
    if hull is not None and incremental:
        hull.close()
    if lower <= 0 and not checked_fc:
        sep = separating_direction(grasp)
        if sep is not None:
            return call.done(0.0, 0.0, br.upper, False, it, NOT_FORCE_CLOSURE, sep)
    out = call.done(0.5 * (lower + br.upper), lower, br.upper, lower > 0, it, status, br.best_u)
    out.details.update(points=float(len(P)), facets=float(n_facets), engine="qhull")
    if fallback_reason:
        out.details["fallback_from"] = fallback_reason
    return out


def _joggled_hull(
    hull: ConvexHull | None, Y: FloatArray, pending: FloatArray, jog: float,
    rng: np.random.Generator, incremental: bool,
) -> ConvexHull:  # fmt: skip
    """The hull of the points ``Y``, each moved by a uniform joggle in ``[-jog, jog]``: built
    anew when ``hull`` is ``None``, else ``hull`` grown by the ``pending`` points (joggled).
    Raises :class:`QhullError` where Qhull fails (``hull`` then unchanged or partly grown)."""
    if hull is None:
        return ConvexHull(Y + rng.uniform(-jog, jog, size=Y.shape), incremental=incremental)
    hull.add_points(pending + rng.uniform(-jog, jog, size=pending.shape))
    return hull


def _facet_offsets(
    eq: FloatArray, d: FloatArray, jog: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Per facet ``nu . y = b`` of the hull on ``y = D x``: ``|D nu|``, the facet's distance
    ``b / |D nu|`` from the origin in ``x`` and the joggle's bound on its error,
    ``jog sqrt(6) / |D nu|``."""
    xn = np.linalg.norm(eq[:, :6] * d, axis=1)  # facet nu . y = b is at b / |D nu|
    off = -eq[:, 6] / xn
    margin = jog * np.sqrt(6.0) / xn
    return xn, off, margin


def _support_points(
    ws: WrenchSet, br: _Bracket, eq: FloatArray, d: FloatArray, xn: FloatArray,
    off: FloatArray, margin: FloatArray, batch: int, rtol: float, atol: float,
) -> FloatArray | None:  # fmt: skip
    """One expansion step: the support points of the wrench set along the normals of the
    ``batch`` nearest facets (which lower ``br.upper`` where a support value is smaller), kept
    where they gain more than a quarter of the stated gap beyond the joggle; ``None`` when the
    new upper bound is ``<= atol`` (a direction the grasp cannot resist: Q = 0)."""
    n_facets = len(off)
    kk = min(batch, n_facets)
    cand = np.argpartition(off, kk - 1)[:kk] if n_facets > kk else np.arange(n_facets)
    U = eq[cand, :6] * d / xn[cand, None]
    hc, Pc = ws.support(U)
    jm = int(np.argmin(hc))
    if hc[jm] < br.upper:
        br.upper, br.best_u = float(hc[jm]), U[jm].copy()
        if br.upper <= atol:
            return None
    gain = hc - off[cand]
    new: FloatArray = Pc[gain > 0.25 * max(rtol * br.upper, atol) + 2 * margin[cand]]
    return new


def _torque_weights(grasp: Grasp) -> FloatArray:
    """``diag(D) = (1, 1, 1, 1/arm, 1/arm, 1/arm)``: the hull's coordinates are ``y = D x``.

    Dividing torques by the torque arm (:attr:`Grasp.arm`) puts force and torque on one scale
    whatever the grasp's size, so the engines' relative tolerances hold at any scale; bounds are
    converted back to wrench space (a facet ``nu . y = b`` lies at distance ``b / |D nu|``).
    """
    d = np.ones(6)
    if grasp.arm > 0:
        d[3:] = 1.0 / grasp.arm
    return d


def _run_compiled(
    ws: WrenchSet,
    P: FloatArray,
    upper: float,
    best_u: FloatArray,
    rtol: float,
    atol: float,
    max_iterations: int,
    rng_seed: int,
    seed_pull: float = _PULL,
) -> tuple[str, float, float, int, int, int, FloatArray]:
    """Run :func:`quality.epa.run_epa` from the seeds ``P``; its status by name (``EPA_STATUS``).

    Each seed is pulled towards a random point of the seeds' hull by a random fraction in
    ``[0, seed_pull]`` of the way, each added point likewise by at most ``1e-10``, so they stay
    inside ``W``.
    """
    from quality import epa  # numba loads on the first exact Q, not with every CLI command

    # the argument types are those of quality.kernel.kernel_arg_types (one specialisation, the
    # one quality.kernel.warm_up compiles): C-contiguous float64 arrays, int, float and bool
    d = _torque_weights(ws.grasp)
    code, lo, up, it, n_pts, n_fac, u = epa.run_epa(
        np.ascontiguousarray(d[:, None] * ws._Gflat, dtype=np.float64), int(ws.N), int(ws.k),
        float(ws.mu), float(ws.gamma), bool(ws.metric == "linf"),
        np.ascontiguousarray(P * d, dtype=np.float64), float(seed_pull), float(_PULL),
        int(rng_seed), float(upper), np.ascontiguousarray(best_u, dtype=np.float64),
        float(rtol), float(atol), int(max_iterations), int(_EPA_MAX_FACETS), 1.0 / float(d[3]),
    )  # fmt: skip
    name = epa.EPA_STATUS[int(code)]
    return name, float(lo), float(up), int(it), int(n_pts), int(n_fac), u.copy()
