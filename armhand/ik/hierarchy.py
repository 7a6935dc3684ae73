"""A strict lexicographic hierarchy of least-squares levels, solved as a stack of QPs.

Given levels ``(A_k, b_k)``, k = 1..K, in priority order, a box ``lower <= x <= upper`` and
inequalities ``l <= C x <= u`` (the limits), the lexicographic problem is

    level 1:  x_1 = argmin ||A_1 x - b_1||^2                       s.t. limits,
    level k:  x_k = argmin ||A_k x - b_k||^2                       s.t. limits and
                           A_j x = A_j x_j  for every j < k.

Holding ``A_j x`` at its achieved value is exactly "level j stays at its optimum": a convex
quadratic ``||A_j x - b_j||^2`` over a convex set has a unique optimal ``A_j x`` (it is strictly
convex in ``y = A_j x``), so its optimal set is ``{x feasible : A_j x = A_j x_j}``. A lower level
therefore never worsens a higher one; the closed form without limits is the augmented null-space
projection ``x_k = x_{k-1} + (A_k N_{k-1})^+ (b_k - A_k x_{k-1})`` (4.2).

The holds are applied by **elimination**: after level k, ``Z_k`` is an orthonormal basis of the
null space of the stacked ``A_1..A_k`` (``Z_k = Z_{k-1} null(A_k Z_{k-1})``, by SVD), and level
k + 1 optimises only over ``x = x_k + Z_k y``, so every higher ``A_j x`` stays exactly where it is
(holding them as equality or two-sided inequality rows instead leaves ProxSuite with redundant,
nearly contradictory rows that it often fails to solve). The limits stay: level 1 has them as a
box (``l_box``/``u_box``) plus ``C``; deeper levels as the rows ``lower - x_k <= Z_k y <= upper -
x_k`` and ``l - C x_k <= C Z_k y <= u - C x_k``. ``x_k`` is feasible, so ``y = 0`` always is. Each
level adds ``damping ||x||^2`` (on the whole step, so that the limit is the minimum-norm
lexicographic solution), which makes every QP strictly convex. A level whose unconstrained
minimiser ``-H^{-1} g`` satisfies every limit takes it directly (0 QP iterations).

**Box only.** :meth:`Hierarchy.solve_box` solves the same stack under the box alone by a primal
active set per level (compiled, :mod:`armhand.ik._box_kernel`: pivoted Householder QR written
out, no QP solver, no BLAS/LAPACK call, so bit-identical results for identical inputs, which
ProxSuite's dense solver does not give, measured; :meth:`Hierarchy.box_stack_arrays` is its
unvalidated entry for the IK's inner loop);
:meth:`Hierarchy.solve` runs it first and solves QPs only when a row ``l <= C x <= u``
would be broken.

**The QPs.** A level whose limits bind is solved by the compiled dual active set of Goldfarb
and Idnani (:mod:`armhand.ik._qp_kernel`, ``backend="active_set"``, the default): exact (it
ends on the optimum's active face, to rounding), and written as plain loops, so equal inputs
give equal bits; rows that contradict each other are reported ``"infeasible"`` at once (the
level then leaves ``x`` where it was). ProxSuite's dense solver takes over only where the kernel
fails numerically or reaches its cap, and is the whole path with ``backend="proxsuite"``.

**Reproducibility on ProxSuite's path.** ProxSuite's point is replaced by the exact optimum on
the face it found (:func:`_reproducible`), so that equal inputs give equal bits. Where ProxSuite
stops short (its iteration cap, or an infeasibility flag next to a feasible point), which
happens or not for the same inputs depending on the heap's alignment, the level's QP is solved
by Clarabel instead (:func:`_clarabel_qp`, status :data:`CLARABEL`) and its point made
canonical the same way.

**Handing the QPs to another solver.** :meth:`Hierarchy.level_qps` poses every level's QP of a
stack as a ``qpsolvers.Problem`` (:class:`LevelQP`, with the map of its answer back to ``x``);
:func:`armhand.ik.build_problem` does it for one IK step of a robot, target and configuration.

"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.status import INFEASIBLE, MAX_ITERATIONS
from armhand.core.validation import as_array, as_choice, as_nonnegative, as_positive

__all__ = ["Level", "LevelQP", "HierarchyStep", "Hierarchy", "level_problem"]


#: How far a QP result that ProxSuite did not mark solved may violate a row and still be used.
FEASIBILITY_TOL = 1e-7
#: A level's status when ProxSuite stopped short and Clarabel solved its QP.
CLARABEL = "clarabel"
#: Who solves a level's QP (:class:`Hierarchy`'s ``backend``).
BACKENDS = ("active_set", "proxsuite")
#: The statuses whose point is used.
USED = ("solved", CLARABEL, "inaccurate")
#: Clarabel's iteration cap on a level's QP (an interior-point method: 10-20 are typical).
CLARABEL_MAX_ITERATIONS = 100


@dataclass(frozen=True)
class Level:
    """One priority level: minimise ``||A x - b||^2``.

    Attributes:
        A: ``(m, n)`` matrix (a task Jacobian, rows scaled by the task's weights).
        b: ``(m,)`` target (minus the weighted task error times the gain).
        name: label for traces.
    """

    A: FloatArray
    b: FloatArray
    name: str = ""


#: (primal tolerance, multiplier tolerance) pairs tried in turn to read ProxSuite's active set
_FACE_TOLERANCES = ((1e-6, 1e-7), (1e-6, np.inf), (1e-8, 1e-9), (1e-5, 1e-6), (1e-4, np.inf))
#: The grid a result is rounded to when no face reproduces it (2^-30 ~ 9.3e-10 rad).
_FALLBACK_GRID = 2.0**-30


def _violation(
    C: FloatArray, l: FloatArray, u: FloatArray,  # noqa: E741
    lb: FloatArray | None, ub: FloatArray | None, y: FloatArray,
) -> float:  # fmt: skip
    """The largest amount by which ``y`` breaks a row ``l <= C y <= u`` or a box bound (NaN
    when ``y`` holds one: never "feasible")."""
    parts = [0.0]
    if C.shape[0]:
        parts += [float(np.max(C @ y - u)), float(np.max(l - C @ y))]
    if lb is not None and ub is not None:
        parts += [float(np.max(lb - y)), float(np.max(y - ub))]
    return float(np.max(parts))


def _box_as_rows(
    C: FloatArray, l: FloatArray, u: FloatArray,  # noqa: E741
    lb: FloatArray | None, ub: FloatArray | None,
) -> tuple[FloatArray, FloatArray, FloatArray]:  # fmt: skip
    """The rows ``l <= C y <= u`` with the box ``lb <= y <= ub`` appended as identity rows
    (``C`` and its sides as they are without a box)."""
    if lb is None or ub is None:
        return C, l, u
    return np.vstack([C, np.eye(C.shape[1])]), np.concatenate([l, lb]), np.concatenate([u, ub])


def _reproducible(
    H: FloatArray, g: FloatArray, C: FloatArray, l: FloatArray,  # noqa: E741
    u: FloatArray, lb: FloatArray | None, ub: FloatArray | None, x: FloatArray, z: FloatArray,
) -> FloatArray:  # fmt: skip
    """ProxSuite's solution made reproducible: the exact optimum on its active face.

    ProxSuite 0.8 does not return the same bits for the same problem: two identical sequences
    of warm-started dense QPs differed by 1.5e-14, once in three (its SIMD reductions follow the
    arrays' memory alignment), and an IK solve's iterations amplified that into different
    solutions (up to 3.7 rad apart on planner targets, identical inputs to the first QP that
    differed). So a face is read from ProxSuite's point and multipliers (rows within a primal
    tolerance of a bound, or with a multiplier beyond a dual one; :data:`_FACE_TOLERANCES` in
    turn) and polished into the QP's own strictly active set (:func:`_polish`: primal active-set
    steps on the KKT system of ``min 1/2 y^T H y + g^T y`` s.t. ``A y = b``, until every row
    holds and every multiplier has its sign, then the rows whose multipliers vanish dropped):
    the certified optimum, on a face that does not depend on where the solver stopped, so equal
    inputs give equal bits. (Reading the face alone was not enough: a row 7.5e-9 off its bound
    in one run's point and on it in another's gave two faces, two results 1e-7 apart, and two
    plans.) When no start polishes to a certified optimum, the face as read is used when its
    point satisfies every row to :data:`FEASIBILITY_TOL` and is no worse than ProxSuite's (or
    within 1e-4 of it), and failing that ProxSuite's point is rounded to
    :data:`_FALLBACK_GRID` (``tests/test_ik_reproducible.py``).
    """
    n = len(x)
    fx = float(0.5 * x @ H @ x + g @ x)
    mC = C.shape[0]
    box = lb is not None and ub is not None
    Cf, lf, uf = _box_as_rows(C, l, u, lb, ub)
    rf = Cf @ x
    zf = np.zeros(Cf.shape[0])  # the multipliers z holds (none where it is short)
    if len(z) >= mC:
        zf[:mC] = z[:mC]
    if box and len(z) >= mC + n:
        zf[mC:] = z[mC : mC + n]
    faces = []
    for tol, ztol in _FACE_TOLERANCES:
        lo = (np.abs(rf - lf) <= tol) | (zf < -ztol)
        hi = ((np.abs(rf - uf) <= tol) | (zf > ztol)) & ~lo
        faces.append((lo, hi))
        polished = _polish(H, g, Cf, lf, uf, lo, hi)
        if polished is not None and _violation(C, l, u, lb, ub, polished) <= FEASIBILITY_TOL:
            return polished
    for lo, hi in faces:  # no start reached a certified optimum: the face as read
        y = _face_solution(H, g, Cf, lf, uf, lo, hi)[0]
        fy = float(0.5 * y @ H @ y + g @ y)
        if _violation(C, l, u, lb, ub, y) <= FEASIBILITY_TOL and (
            fy <= fx + 1e-12 * max(1.0, abs(fx)) or float(np.max(np.abs(y - x))) <= 1e-4
        ):
            return y
    return np.asarray(np.round(x / _FALLBACK_GRID) * _FALLBACK_GRID)


def _face_solution(
    H: FloatArray, g: FloatArray, Cf: FloatArray, lf: FloatArray, uf: FloatArray,
    lo: NDArray[np.bool_], hi: NDArray[np.bool_],
) -> tuple[FloatArray, FloatArray, FloatArray]:  # fmt: skip
    """The minimiser of ``1/2 y^T H y + g^T y`` with the rows ``lo`` at their lower sides and
    ``hi`` at their upper ones, by its KKT system ``[[H, A^T], [A, 0]] [y; m] = [-g; b]`` (a
    least-squares solve, for dependent rows), and the multipliers of the ``lo`` and ``hi`` rows
    (optimal when ``m_lo <= 0 <= m_hi``)."""
    n = len(g)
    k = int(lo.sum())
    m = k + int(hi.sum())
    K = np.zeros((n + m, n + m))  # assembled in place (np.block's checks cost more than the fill)
    K[:n, :n] = H
    K[n : n + k, :n] = Cf[lo]
    K[n + k :, :n] = Cf[hi]
    K[:n, n:] = K[n:, :n].T
    rhs = np.empty(n + m)
    rhs[:n] = -g
    rhs[n : n + k] = lf[lo]
    rhs[n + k :] = uf[hi]
    sol = np.asarray(np.linalg.lstsq(K, rhs, rcond=None)[0])
    return sol[:n], sol[n : n + k], sol[n + k :]


#: Cap on the active-set changes of :func:`_polish` (each one KKT solve).
_POLISH_STEPS = 50


def _polish(
    H: FloatArray, g: FloatArray, Cf: FloatArray, lf: FloatArray, uf: FloatArray,
    lo: NDArray[np.bool_], hi: NDArray[np.bool_],
) -> FloatArray | None:  # fmt: skip
    """The exact optimum of the QP from a face read off a solver's point, by primal active-set
    steps on the KKT system (:func:`_face_solution`): while a row is broken, the most broken one
    joins the face; while a multiplier has the wrong sign, the worst row leaves it; at the end,
    the rows whose multipliers vanish leave it too. So the face returned is the QP's own
    strictly active set, not the start's: two starts a little apart (ProxSuite's noisy points:
    a row 7.5e-9 off its bound in one run, on it in the other, measured) end on the same face
    and so give the same bits. ``None`` without a certified optimum in :data:`_POLISH_STEPS`."""
    lo, hi = lo.copy(), hi.copy()
    sides = np.abs(np.concatenate([lf, uf]))
    sides = sides[sides < 1e9]  # not infinite, nor a solver's stand-in for it (1e20)
    tol_p = 1e-12 * (1.0 + float(np.max(sides, initial=0.0)))
    tol_d = 1e-12 * (1.0 + float(np.max(np.abs(g), initial=0.0)))
    equal = lf == uf
    for _ in range(_POLISH_STEPS):
        y, m_lo, m_hi = _face_solution(H, g, Cf, lf, uf, lo, hi)
        r = Cf @ y
        with np.errstate(invalid="ignore"):
            below = np.where(np.isfinite(lf) & ~lo & ~hi, lf - r, -np.inf)
            above = np.where(np.isfinite(uf) & ~lo & ~hi, r - uf, -np.inf)
        i_b, i_a = int(np.argmax(below)), int(np.argmax(above))
        if max(below[i_b], above[i_a]) > tol_p:
            if below[i_b] >= above[i_a]:
                lo[i_b] = True
            elif equal[i_a]:
                lo[i_a] = True
            else:
                hi[i_a] = True
            continue
        rows_lo, rows_hi = np.flatnonzero(lo), np.flatnonzero(hi)
        wrong_lo = np.where(equal[rows_lo], -np.inf, m_lo)  # equality rows take either sign
        wrong = np.concatenate([wrong_lo, -m_hi])
        if wrong.size and float(np.max(wrong)) > tol_d:
            j = int(np.argmax(wrong))
            if j < rows_lo.size:
                lo[rows_lo[j]] = False
            else:
                hi[rows_hi[j - rows_lo.size]] = False
            continue
        # certified; the rows with vanishing multipliers leave the face (a degenerate row is on
        # its bound either way), when the point without them still keeps every row
        weak = np.concatenate([np.abs(m_lo), np.abs(m_hi)]) <= tol_d
        if weak.any():
            lo2, hi2 = lo.copy(), hi.copy()
            lo2[rows_lo[weak[: rows_lo.size]]] = False
            hi2[rows_hi[weak[rows_lo.size :]]] = False
            y2 = _face_solution(H, g, Cf, lf, uf, lo2, hi2)[0]
            if _violation(Cf, lf, uf, None, None, y2) <= tol_p:
                return y2
        return y
    return None


#: Cap on the working-set changes of :func:`_active_set` (beyond it ProxSuite takes over).
_ACTIVE_SET_STEPS = 200


def _by_active_set(
    H: FloatArray, g: FloatArray, C: FloatArray, l: FloatArray,  # noqa: E741
    u: FloatArray, lb: FloatArray | None, ub: FloatArray | None, eps: float,
) -> tuple[FloatArray | None, str, int] | None:  # fmt: skip
    """A level's QP by the compiled active set: ``(y, status, iterations)``, or ``None`` where
    the kernel fails (ProxSuite then takes it). A row counts as met within ``eps (1 + |side|)``
    (the hierarchy's ``eps_abs``, ProxSuite's tolerance on the other path): the null-space
    levels carry rows of numerically zero coefficients (``Z``'s entries of a joint that barely
    moves there, 1e-10 measured) whose exact enforcement would block a step over a violation of
    1e-12. The point is the exact optimum of the rows it holds, and its bits are reproducible
    (plain loops), so it is used as it is; rows that contradict each other leave the level
    ``"infeasible"``, unless they are met to :data:`FEASIBILITY_TOL` (then ``"inaccurate"``)."""
    code, y, its = _active_set(H, g, C, l, u, lb, ub, eps)
    if code == 0:
        return y, "solved", its
    if code != 3:
        return None
    code, y, its_b = _active_set(H, g, C, l, u, lb, ub, FEASIBILITY_TOL)
    if code == 0:
        return y, "inaccurate", its + its_b
    return None, INFEASIBLE, its + its_b


def _active_set(
    H: FloatArray, g: FloatArray, C: FloatArray, l: FloatArray,  # noqa: E741
    u: FloatArray, lb: FloatArray | None, ub: FloatArray | None, tol: float,
) -> tuple[int, FloatArray, int]:  # fmt: skip
    """The QP by the compiled dual active set of :mod:`armhand.ik._qp_kernel` (rows broken by
    at most ``tol (1 + |side|)`` count as met): ``(code, y, iterations)``, its status code
    (``0`` solved, ``3`` infeasible rows; see ``QP_STATUS``)."""
    from armhand.ik._qp_kernel import active_set_qp

    H, g, Cf, lf, uf = (np.ascontiguousarray(a, dtype=float)
                        for a in (H, g, *_box_as_rows(C, l, u, lb, ub)))  # fmt: skip
    code, y, _, its = active_set_qp(H, g, Cf, lf, uf, _ACTIVE_SET_STEPS, float(tol))
    return int(code), np.asarray(y), int(its)


def _clarabel_qp(
    H: FloatArray, g: FloatArray, C: FloatArray, l: FloatArray,  # noqa: E741
    u: FloatArray, lb: FloatArray | None, ub: FloatArray | None,
) -> tuple[FloatArray, FloatArray, int] | None:  # fmt: skip
    """``min 1/2 x^T H x + g^T x`` s.t. ``l <= C x <= u``, ``lb <= x <= ub`` by Clarabel.

    Every finite side becomes a row of ``A x + s = b``, ``s >= 0``. Returns ``(x, z, iterations)``
    with ``z`` in ProxSuite's convention (one multiplier per row of ``C``, then per variable:
    negative where the lower side binds, positive where the upper one does), or ``None`` when
    Clarabel does not report the QP (almost) solved within :data:`CLARABEL_MAX_ITERATIONS` or
    its point breaks a row by more than :data:`FEASIBILITY_TOL`. No time limit: it ends by its
    iteration cap, so that it gives the same answer on any machine.
    """
    import clarabel
    from scipy import sparse

    n = len(g)
    sides: list[tuple[FloatArray, FloatArray, FloatArray]] = [(C, l, u)]
    if lb is not None and ub is not None:
        sides.append((np.eye(n), lb, ub))
    rows, rhs, picks = [], [], []
    for M, lo, hi in sides:
        up, down = np.isfinite(hi), np.isfinite(lo)
        rows += [M[up], -M[down]]
        rhs += [hi[up], -lo[down]]
        picks.append((up, down))
    A = np.vstack(rows) if rows else np.zeros((0, n))
    b = np.concatenate(rhs) if rhs else np.zeros(0)
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.max_iter = CLARABEL_MAX_ITERATIONS
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-12
    settings.tol_ktratio = 1e-10
    cones = [clarabel.NonnegativeConeT(A.shape[0])] if A.shape[0] else []
    try:
        solver = clarabel.DefaultSolver(
            sparse.csc_matrix(np.triu(H)), np.asarray(g, dtype=float),
            sparse.csc_matrix(A), b, cones, settings,
        )  # fmt: skip
        res = solver.solve()
    except Exception:  # noqa: BLE001 (a solver error is a failed fallback, not a crash)
        return None
    if str(res.status) not in ("Solved", "AlmostSolved"):
        return None
    x = np.array(res.x, dtype=float)
    if not np.all(np.isfinite(x)) or _violation(C, l, u, lb, ub, x) > FEASIBILITY_TOL:
        return None
    z_all = np.array(res.z, dtype=float)
    z, k = [], 0
    for (M, _, _), (up, down) in zip(sides, picks):
        zu, zl = np.zeros(M.shape[0]), np.zeros(M.shape[0])
        zu[up] = z_all[k : k + int(up.sum())]
        k += int(up.sum())
        zl[down] = z_all[k : k + int(down.sum())]
        k += int(down.sum())
        z.append(zu - zl)
    return x, np.concatenate(z), int(res.iterations)


@dataclass(frozen=True)
class LevelQP:
    """One level's QP of a stack (:meth:`Hierarchy.level_qps`), to solve elsewhere.

    Attributes:
        level: the level's index (0: the highest priority).
        problem: its QP as a ``qpsolvers.Problem`` (:func:`level_problem`) in the level's
            null-space coordinates ``y``.
        x0: the stack's ``x`` before this level (the higher levels' solution; zeros at level 0).
        Z: the orthonormal basis of the higher levels' null space (the identity at level 0):
            the level's solution is ``x0 + Z y`` (:meth:`x`).
    """

    level: int
    problem: Any
    x0: FloatArray
    Z: FloatArray

    def x(self, y: ArrayLike) -> FloatArray:
        """The stack's ``x`` after this level for its QP's answer ``y``."""
        return np.asarray(self.x0 + self.Z @ np.asarray(y, dtype=float))


@dataclass(frozen=True)
class HierarchyStep:
    """The lexicographic solution of one call.

    Attributes:
        x: the solution (the last level's QP solution).
        residuals: ``||A_k x - b_k||`` of every level at ``x``.
        statuses: each level's QP status: ``"solved"`` (by the active set, or ProxSuite);
            ``"clarabel"`` (ProxSuite stopped short, Clarabel solved it: :data:`CLARABEL`);
            ``"inaccurate"`` (no exact optimum, but a point that satisfies every row to
            ``FEASIBILITY_TOL``, and is used); ``"max_iterations"`` or ``"infeasible"`` (not
            used: ``x`` stays where the level above put it).
        iterations: QP iterations per level (the active set's working-set changes, or
            ProxSuite's plus Clarabel's where they ran).
        time_s: wall time of the whole stack.
    """

    x: FloatArray
    residuals: tuple[float, ...]
    statuses: tuple[str, ...]
    iterations: tuple[int, ...]
    time_s: float

    @property
    def solved(self) -> bool:
        """True when every level's result was used (a status in :data:`USED`)."""
        return all(s in USED for s in self.statuses)


def _status(info: Any) -> str:
    from proxsuite import proxqp

    s = info.status
    if s == proxqp.QPSolverOutput.PROXQP_SOLVED:
        return "solved"
    if s == proxqp.QPSolverOutput.PROXQP_MAX_ITER_REACHED:
        return MAX_ITERATIONS
    if s in (
        proxqp.QPSolverOutput.PROXQP_PRIMAL_INFEASIBLE,
        proxqp.QPSolverOutput.PROXQP_DUAL_INFEASIBLE,
    ):
        return INFEASIBLE
    return str(s).rsplit(".", 1)[-1].lower()


class Hierarchy:
    """The QPs of a lexicographic stack (see the module docstring).

    Args:
        n: number of variables.
        damping: Tikhonov weight ``mu`` on the step (``mu ||x||^2`` in every level).
        rank_tolerance: singular values of ``A_k Z_{k-1}`` below this (relative to the largest)
            count as zero when the null space is updated.
        eps_abs: ProxSuite's absolute tolerance.
        max_qp_iterations: ProxSuite's iteration cap per level.
        max_qp_inner_iterations: ProxSuite's cap on the inner iterations of each of its
            iterations (``None``: ProxSuite's own, 1500). ``max_qp_iterations`` alone does not
            bound the work: an infeasible level (a distance row that the higher levels' null
            space cannot meet) was measured at 7,541 inner iterations, 0.23 s, for one QP of
            one variable.
        backend: with ``solver=None``, who solves a level's QP: ``"active_set"`` (default), the
            compiled dual active set (:mod:`armhand.ik._qp_kernel`; exact, bit-reproducible,
            ProxSuite only where it fails); ``"proxsuite"``: ProxSuite's dense solver, with
            Clarabel where it stops short, every answer made canonical (:func:`_reproducible`).
        solver: ``None`` (default): ``backend``; or any solver name of ``qpsolvers`` (e.g.
            ``"clarabel"``, ``"daqp"``, ``"osqp"``): each level's QP
            (:func:`level_problem`) is handed to it as posed, and its answer used as it is:
            the stack is then as accurate as that solver (Clarabel at its default tolerances
            put a second level 2.5e-4 off on one random stack of the tests; at 1e-10 its levels
            were within 9.2e-8 of ours on 162 random stacks and it stopped short on 5 more,
            ``docs/experiments/hierarchy_handoff.py``).
        solver_options: keyword arguments for that solver (``qpsolvers.solve_problem``'s, e.g.
            ``{"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}`` for Clarabel).
        keep_problems: keep the QPs of the last stack that needed them in :attr:`problems`
            (each a ``qpsolvers.Problem`` in the level's null-space coordinates ``y``,
            ``x_k = x_{k-1} + Z_{k-1} y``), to inspect or to solve elsewhere.
    """

    def __init__(
        self,
        n: int,
        damping: float = 1e-6,
        rank_tolerance: float = 1e-9,
        eps_abs: float = 1e-9,
        max_qp_iterations: int = 1000,
        max_qp_inner_iterations: int | None = None,
        solver: str | None = None,
        keep_problems: bool = False,
        solver_options: dict[str, Any] | None = None,
        backend: str = "active_set",
    ) -> None:
        if int(n) < 1:
            raise InputError("n", f"expected at least one variable, got {n}")
        self.n = int(n)
        self.damping = as_nonnegative("damping", damping)
        self.rank_tolerance = as_positive("rank_tolerance", rank_tolerance)
        self.eps_abs = as_positive("eps_abs", eps_abs)
        self.max_qp_iterations = int(max_qp_iterations)
        self.max_qp_inner_iterations = (
            None if max_qp_inner_iterations is None else int(max_qp_inner_iterations)
        )
        self._qps: dict[int, tuple[tuple[int, int, bool], Any]] = {}
        self.solver = solver
        if solver is not None:
            import qpsolvers

            if solver not in qpsolvers.available_solvers:
                names = ", ".join(qpsolvers.available_solvers)
                raise InputError(
                    "solver",
                    f"'{solver}' is not an installed qpsolvers solver; expected one of {names}",
                )
        self.solver_options = dict(solver_options or {})
        self.backend = as_choice("backend", backend, BACKENDS)
        self.keep_problems = bool(keep_problems)
        #: the QPs of the last stack that needed them (with ``keep_problems``)
        self.problems: list[Any] = []

    def _solve_qp(
        self, k: int, H: FloatArray, g: FloatArray, C: FloatArray, l: FloatArray,  # noqa: E741
        u: FloatArray, lb: FloatArray | None, ub: FloatArray | None,
    ) -> tuple[FloatArray | None, str, int]:  # fmt: skip
        """Solve level ``k``'s QP on its persistent object (rebuilt when its sizes change)."""
        from proxsuite import proxqp

        if self.keep_problems or self.solver is not None:
            problem = level_problem(H, g, C, l, u, lb, ub)
            if self.keep_problems:
                self.problems.append(problem)
            if self.solver is not None:
                return _other_solver(problem, self.solver, self.solver_options)

        # When no limit is active the unconstrained minimiser is the optimum: take it exactly
        # (ProxSuite converges slowly along the directions only the damping shapes).
        y_free: FloatArray = np.asarray(np.linalg.solve(H, -g), dtype=float)
        if (
            np.all(C @ y_free <= u)
            and np.all(C @ y_free >= l)
            and (lb is None or ub is None or (np.all(y_free >= lb) and np.all(y_free <= ub)))
        ):
            return y_free, "solved", 0
        if self.backend == "active_set":
            exact = _by_active_set(H, g, C, l, u, lb, ub, self.eps_abs)
            if exact is not None:
                return exact
        key = (H.shape[0], C.shape[0], lb is not None)
        Cq, lq, uq = (C, l, u) if C.shape[0] else (None, None, None)
        entry = self._qps.get(k)
        if entry is None or entry[0] != key:
            qp = proxqp.dense.QP(H.shape[0], 0, C.shape[0], box_constraints=lb is not None)
            qp.settings.eps_abs = self.eps_abs
            qp.settings.eps_rel = 0.0
            qp.settings.max_iter = self.max_qp_iterations
            if self.max_qp_inner_iterations is not None:
                qp.settings.max_iter_in = self.max_qp_inner_iterations
            qp.settings.verbose = False
            qp.settings.eps_primal_inf = 1e-12
            qp.settings.eps_dual_inf = 1e-12
            # Without the duality-gap test ProxSuite reports "solved" with small primal and dual
            # residuals but unmet complementarity at active bounds (x off by 1e-4 measured).
            qp.settings.check_duality_gap = True
            qp.settings.eps_duality_gap_abs = self.eps_abs
            qp.settings.eps_duality_gap_rel = 0.0
            if lb is not None:
                qp.init(H, g, None, None, Cq, lq, uq, l_box=lb, u_box=ub)
            else:
                qp.init(H, g, None, None, Cq, lq, uq)
            qp.solve()
            # Only after a first solve: ProxSuite 0.8 segfaults when a QP that has never been
            # solved is asked to warm start from its (absent) previous result.
            qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            self._qps[k] = (key, qp)
        else:
            qp = entry[1]
            if lb is not None:
                qp.update(H=H, g=g, C=Cq, l=lq, u=uq, l_box=lb, u_box=ub)
            else:
                qp.update(H=H, g=g, C=Cq, l=lq, u=uq)
            qp.solve()
        status = _status(qp.results.info)
        its = int(qp.results.info.iter)
        x = np.array(qp.results.x)
        if status == "solved":
            return _reproducible(H, g, C, l, u, lb, ub, x, np.array(qp.results.z)), status, its
        # ProxSuite stopped short. Whether it does is itself not reproducible (the same
        # warm-started sequence of QPs ran into its iteration cap in one process and was solved
        # in 216 iterations in another, by the heap's alignment), so the QP is solved again by
        # Clarabel (bit-reproducible) and that point made canonical the same way: both paths
        # reach the same face and therefore the same bits.
        fallback = _clarabel_qp(H, g, C, l, u, lb, ub)
        if fallback is not None:
            xc, zc, itc = fallback
            return _reproducible(H, g, C, l, u, lb, ub, xc, zc), CLARABEL, its + itc
        # Neither converged: a point that satisfies every row to FEASIBILITY_TOL is still
        # used, as "inaccurate" (made canonical too); anything else is not.
        if _violation(C, l, u, lb, ub, x) <= FEASIBILITY_TOL:
            return (
                _reproducible(H, g, C, l, u, lb, ub, x, np.array(qp.results.z)),
                "inaccurate",
                its,
            )
        return None, status, its

    def solve(
        self,
        levels: Sequence[Level],
        lower: ArrayLike,
        upper: ArrayLike,
        C: ArrayLike | None = None,
        l: ArrayLike | None = None,  # noqa: E741
        u: ArrayLike | None = None,
    ) -> HierarchyStep:
        """Solve the stack ``levels`` (highest priority first) under the limits.

        A level whose QP fails leaves ``x`` where the level above put it (see
        :attr:`HierarchyStep.statuses`); a level with no freedom left (``Z`` empty) is
        ``"solved"`` in 0 iterations.

        Args:
            levels: the priority levels.
            lower: the box's lower side on ``x`` (a scalar broadcasts; ``-inf`` allowed).
            upper: its upper side (``inf`` allowed).
            C: general inequality rows ``l <= C x <= u`` (``None``: none).
            l: their lower bounds (``None``: ``-inf``).
            u: their upper bounds (``None``: ``inf``).
        """
        t0 = time.perf_counter()
        As, bs, lb, ub, Cm, lo, hi = self._validated(levels, lower, upper, C, l, u)

        # The box alone first (active set, no QP): when every level's point also meets the
        # rows, it is the lexicographic optimum with them too (each level's optimum over a
        # larger set that lies in the smaller one), so a QP is solved only for binding rows.
        xb, st_b, it_b, xs = self._box_stack(As, bs, lb, ub)
        finite = np.isfinite(lo) | np.isfinite(hi)
        if not np.any(finite) or all(
            np.all(Cm[finite] @ xk >= lo[finite] - FEASIBILITY_TOL)
            and np.all(Cm[finite] @ xk <= hi[finite] + FEASIBILITY_TOL)
            for xk in xs
        ):
            residuals = tuple(float(np.linalg.norm(A @ xb - b)) for A, b in zip(As, bs))
            return HierarchyStep(xb, residuals, st_b, it_b, time.perf_counter() - t0)
        x, statuses, iterations = self._qp_stack(As, bs, lb, ub, Cm, lo, hi)
        residuals = tuple(float(np.linalg.norm(A @ x - b)) for A, b in zip(As, bs))
        return HierarchyStep(x, residuals, statuses, iterations, time.perf_counter() - t0)

    def level_qps(
        self,
        levels: Sequence[Level],
        lower: ArrayLike,
        upper: ArrayLike,
        C: ArrayLike | None = None,
        l: ArrayLike | None = None,  # noqa: E741
        u: ArrayLike | None = None,
    ) -> list[LevelQP]:
        """Every level's QP of the stack, as :meth:`solve` poses them (its arguments), each
        with what maps its answer ``y`` back to ``x`` (:class:`LevelQP`). The QP path is taken
        even where :meth:`solve` would not need it (no row binding): each level ``k`` is posed
        at this hierarchy's own ``x_{k-1}``; a level with no freedom left poses none."""
        posed: list[LevelQP] = []
        self._qp_stack(*self._validated(levels, lower, upper, C, l, u), posed=posed)
        return posed

    def _validated(
        self,
        levels: Sequence[Level],
        lower: ArrayLike,
        upper: ArrayLike,
        C: ArrayLike | None,
        l: ArrayLike | None,  # noqa: E741
        u: ArrayLike | None,
    ) -> tuple[list[FloatArray], list[FloatArray], FloatArray, FloatArray, FloatArray,
               FloatArray, FloatArray]:  # fmt: skip
        """:meth:`solve`'s arguments checked: the levels' ``A_k``, ``b_k``, the box and the rows
        ``l <= C x <= u`` (none: zero rows)."""
        n = self.n
        lb, ub = _box(lower, upper, n)
        if C is None:
            Cm, lo, hi = np.zeros((0, n)), np.zeros(0), np.zeros(0)
        else:
            Cm = as_array("C", C, (None, n))
            m = Cm.shape[0]
            lo = _bounds("l", -np.inf if l is None else l, m)
            hi = _bounds("u", np.inf if u is None else u, m)
        As = [as_array(f"levels[{k}].A", lv.A, (None, n)) for k, lv in enumerate(levels)]
        bs = [as_array(f"levels[{k}].b", lv.b, (a.shape[0],)) for k, (lv, a) in
              enumerate(zip(levels, As))]  # fmt: skip
        return As, bs, lb, ub, Cm, lo, hi

    def _qp_stack(
        self, As: Sequence[FloatArray], bs: Sequence[FloatArray], lb: FloatArray,
        ub: FloatArray, Cm: FloatArray, lo: FloatArray, hi: FloatArray,
        posed: list[LevelQP] | None = None,
    ) -> tuple[FloatArray, tuple[str, ...], tuple[int, ...]]:  # fmt: skip
        """The stack level by level as QPs in the null-space coordinates (module docstring),
        on validated arrays: ``x``, the statuses and iterations; each level's QP appended to
        ``posed`` (when given) before it is solved."""
        x = np.zeros(self.n)
        Z = np.eye(self.n)
        mu = self.damping
        self.problems = []
        statuses: list[str] = []
        iterations: list[int] = []
        for k, (A, b) in enumerate(zip(As, bs)):
            if Z.shape[1] == 0:
                statuses.append("solved")
                iterations.append(0)
                continue
            AZ = A @ Z
            H = AZ.T @ AZ + mu * np.eye(Z.shape[1])
            g = AZ.T @ (A @ x - b) + mu * (Z.T @ x)
            qp: tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray,
                      FloatArray | None, FloatArray | None]  # fmt: skip
            if k == 0:  # Z = I: the box stays a box
                qp = (H, g, Cm, lo, hi, lb, ub)
            else:
                Ck = np.vstack([Z, Cm @ Z])
                # y = 0 stays feasible even where x_k overshoots a limit by the solver's eps.
                lk = np.minimum(np.concatenate([lb - x, lo - Cm @ x]), 0.0)
                uk = np.maximum(np.concatenate([ub - x, hi - Cm @ x]), 0.0)
                qp = (H, g, Ck, lk, uk, None, None)
            if posed is not None:
                posed.append(LevelQP(k, level_problem(*qp), x, Z))
            y, status, its = self._solve_qp(k, *qp)
            statuses.append(status)
            iterations.append(its)
            if y is not None:
                x = x + Z @ y
            Z = _null_space_update(Z, AZ, self.rank_tolerance)
        return x, tuple(statuses), tuple(iterations)

    def solve_box(
        self,
        levels: Sequence[Level],
        lower: ArrayLike,
        upper: ArrayLike,
        max_active_set_iterations: int | None = None,
    ) -> HierarchyStep:
        r"""The stack under the box ``lower <= x <= upper`` alone, by a primal active set per
        level (no QP solver; exact, up to round-off, whenever the active bounds' rows of ``Z``
        are independent, which is the generic case).

        Level k minimises ``f(x) = ||A x - b||^2 + mu ||x||^2`` over ``x = x_{k-1} + Z y``
        (the higher levels held, module docstring) and the box. With ``W`` the working set of
        variables held at a bound, the free directions are ``N = Z null(Z_W)`` (``Z_W`` the
        rows ``W`` of ``Z``), and the face's minimiser from ``x`` is ``x + N w``,
        ``w = -(N^T A^T A N + mu I)^-1 N^T grad/2``. The step to it is cut at the first bound
        it meets (that variable joins ``W``); at the face's minimiser the bound multipliers
        ``sigma`` solve ``Z_W^T sigma = Z^T grad`` (stationarity on the held affine set:
        ``grad = E^T nu + sum_W sigma_j e_j``, and ``Z^T E^T = 0``); a held lower bound needs
        ``sigma_j >= 0``, an upper one ``sigma_j <= 0`` (KKT); the most violating one leaves
        ``W``, else the level is optimal. Each level starts from the previous level's
        ``x`` (feasible) with ``W`` the variables it left at a bound; level 1 starts from
        ``clip(0, lower, upper)``. A level whose loop reaches the cap (``2 n + 4`` changes,
        against cycling on degenerate faces) keeps its last feasible point, status
        ``"max_iterations"``. ``iterations`` counts working-set changes.

        With no bound active this is :meth:`solve_free` (the same formula per level).
        """
        t0 = time.perf_counter()
        As, bs, lb, ub = self._validated(levels, lower, upper, None, None, None)[:4]
        x, statuses, iterations, _ = self._box_stack(As, bs, lb, ub, max_active_set_iterations)
        residuals = tuple(float(np.linalg.norm(A @ x - b)) for A, b in zip(As, bs))
        return HierarchyStep(x, residuals, statuses, iterations, time.perf_counter() - t0)

    def _box_stack(
        self,
        As: Sequence[FloatArray],
        bs: Sequence[FloatArray],
        lb: FloatArray,
        ub: FloatArray,
        max_active_set_iterations: int | None = None,
    ) -> tuple[FloatArray, tuple[str, ...], tuple[int, ...], list[FloatArray]]:
        """:meth:`solve_box` on validated arrays (the compiled kernel,
        :mod:`armhand.ik._box_kernel`); also returns each level's ``x_k``."""
        from armhand.ik._box_kernel import box_stack

        n = self.n
        cap = 2 * n + 4 if max_active_set_iterations is None else int(max_active_set_iterations)
        sizes = [a.shape[0] for a in As]
        starts = np.zeros(len(As) + 1, dtype=np.int64)
        starts[1:] = np.cumsum(sizes)
        A = np.ascontiguousarray(np.vstack(As), dtype=float) if As else np.zeros((0, n))
        b = np.ascontiguousarray(np.concatenate(bs), dtype=float) if bs else np.zeros(0)
        x, st, ch, xs = box_stack(
            A, b, starts, np.ascontiguousarray(lb, dtype=float),
            np.ascontiguousarray(ub, dtype=float), float(self.damping),
            float(self.rank_tolerance), cap,
        )  # fmt: skip
        names = tuple("solved" if v == 0 else MAX_ITERATIONS for v in st)
        return x, names, tuple(int(v) for v in ch), list(xs)

    def box_stack_arrays(
        self,
        A: FloatArray,
        b: FloatArray,
        starts: NDArray[np.int64],
        lower: FloatArray,
        upper: FloatArray,
    ) -> FloatArray:
        """:meth:`solve_box`'s ``x`` on trusted arrays (the IK's inner loop: no validation, no
        step record): level ``k`` is rows ``starts[k]:starts[k+1]`` of ``A`` and ``b``; the
        cap on working-set changes is ``2 n + 4`` per level."""
        from armhand.ik._box_kernel import box_stack

        x = box_stack(
            A, b, starts, lower, upper, float(self.damping), float(self.rank_tolerance),
            2 * self.n + 4,
        )[0]  # fmt: skip
        return np.asarray(x)

    def solve_free(self, levels: Sequence[Level]) -> HierarchyStep:
        """The lexicographic solution without limits, in closed form (no QP).

        Per level, with ``A Z = U S V^T`` (full SVD) and ``r = b - A x``, the damped level
        ``min ||A Z y - r||^2 + mu ||x + Z y||^2`` has the solution
        ``y = V (S^2 + mu)^-1 (S U^T r - mu V^T Z^T x)`` and the next basis is ``Z V_0`` (the
        right singular vectors of the zero singular values): one SVD per level serves both.
        The result equals :meth:`solve` with infinite bounds (every level "solved", 0 QP
        iterations); the IK uses it first and falls back to :meth:`solve` only when the free
        step breaks a limit.
        """
        t0 = time.perf_counter()
        n = self.n
        As = [np.asarray(lv.A, dtype=float).reshape(-1, n) for lv in levels]
        bs = [np.asarray(lv.b, dtype=float).reshape(-1) for lv in levels]
        inf = np.full(n, np.inf)
        x, _, _, _ = self._box_stack(As, bs, -inf, inf)
        residuals = tuple(float(np.linalg.norm(A @ x - b)) for A, b in zip(As, bs))
        K = len(As)
        return HierarchyStep(x, residuals, ("solved",) * K, (0,) * K, time.perf_counter() - t0)


def level_problem(
    H: FloatArray, g: FloatArray, C: FloatArray, l: FloatArray, u: FloatArray,  # noqa: E741
    lb: FloatArray | None, ub: FloatArray | None,
) -> Any:  # fmt: skip
    """One level's QP as a ``qpsolvers.Problem``: ``min 1/2 y^T H y + g^T y`` subject to
    ``l <= C y <= u`` (as ``G y <= h``: the finite sides of ``C y <= u`` and ``-C y <= -l``)
    and ``lb <= y <= ub``."""
    from qpsolvers import Problem

    up, lo = np.isfinite(u), np.isfinite(l)
    G = np.vstack([C[up], -C[lo]])
    h = np.concatenate([u[up], -l[lo]])
    return Problem(H, g, G if len(h) else None, h if len(h) else None, lb=lb, ub=ub)


def _other_solver(
    problem: Any, solver: str, options: dict[str, Any]
) -> tuple[FloatArray | None, str, int]:
    """``problem`` solved by the ``qpsolvers`` solver ``solver`` with ``options``: its answer
    as it is."""
    import qpsolvers

    sol = qpsolvers.solve_problem(problem, solver=solver, **options)
    if not sol.found or sol.x is None:
        return None, "failed", 0
    return np.asarray(sol.x, dtype=float), "solved", 0


def _null_space_update(Z: FloatArray, AZ: FloatArray, rtol: float) -> FloatArray:
    """``Z null(A Z)``: an orthonormal basis of the directions that leave ``A x`` unchanged."""
    if AZ.shape[0] == 0:
        return Z
    _, s, Vt = np.linalg.svd(AZ, full_matrices=True)
    rank = int(np.sum(s > rtol * max(float(s[0]), 1.0))) if s.size else 0
    return np.asarray(Z @ Vt[rank:].T)


def _box(lower: ArrayLike, upper: ArrayLike, n: int) -> tuple[FloatArray, FloatArray]:
    """The box ``lower <= x <= upper`` on ``n`` variables as two length-``n`` vectors
    (:func:`_bounds`), the first variable whose ``lower`` exceeds its ``upper`` named."""
    lb, ub = _bounds("lower", lower, n), _bounds("upper", upper, n)
    if np.any(lb > ub):
        k = int(np.flatnonzero(lb > ub)[0])
        raise InputError(f"lower[{k}]", f"exceeds upper[{k}] ({lb[k]} > {ub[k]})")
    return lb, ub


def _bounds(name: str, value: ArrayLike, m: int) -> FloatArray:
    """A length-``m`` bound vector (a scalar broadcasts; +-inf allowed, NaN not)."""
    try:
        arr = np.broadcast_to(np.asarray(value, dtype=float), (m,)).copy()
    except ValueError:
        raise InputError(name, f"expected {m} values, got shape {np.shape(value)}") from None
    if np.isnan(arr).any():
        raise InputError(name, "contains NaN")
    return arr
