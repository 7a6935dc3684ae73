"""Force-closure tests: the rank test (QT.1), the SOCP feasibility test (5.5) and its dual.

A grasp is force closure when its wrench set ``W`` (:mod:`quality.wrench_set`) contains the
origin in its interior, i.e. ``Q > 0``. Three tests are offered:

* **QT.1 rank test** (Chapter 5): ``rank(G) = 6`` for the grasp matrix ``G`` (3.5/3.6); necessary.
* **SOCP test (5.5)** (QT.2 of Chapter 5, solved with clarabel)::

      find f = [f_1; ...; f_N]
      s.t. ||G f|| <= eps_w                              (5.5b)
           sqrt(f_i1^2 + f_i2^2) <= mu f_in              (5.5c)   (and |f_it| <= gamma f_in, SF)
           f_in >= eps_f,  i = 1..N                      (5.5d)

  Together with the rank test this is the thesis' force-closure verdict. Its tolerances make it
  accept grasps whose only internal forces lie on the cone boundary (a limit case with Q = 0).
* **Separating direction** (the dual certificate, used by :mod:`quality.exact`): the grasp is NOT
  force closure iff some ``u != 0`` has ``h_i(u) = 0`` for every contact, i.e. every
  ``a_i = G_i^T u`` lies in the polar cone ``a_in + mu |a_it| (+ gamma |a_iz|) <= 0``. With rank
  6 the normalisation ``sum_i (-a_in) = 1`` is valid, which makes it an SOCP feasibility problem;
  a solution ``u`` is a wrench direction the grasp cannot resist at all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from armhand.core.arrays import FloatArray
from armhand.core.status import RANK_DEFICIENT
from quality.grasp import Grasp
from quality.grasp_matrix import grasp_matrices, grasp_matrix

__all__ = [
    "contact_force_cones",
    "ForceClosureResult",
    "rank_test",
    "socp_force_closure",
    "separating_direction",
    "is_force_closure",
]


@dataclass(frozen=True)
class ForceClosureResult:
    """Result of a force-closure test.

    Attributes:
        force_closure: the verdict.
        rank: rank of the grasp matrix (QT.1).
        status: solver status text (``"rank_deficient"`` when QT.1 failed).
        forces: for (5.5), the internal contact forces found (``(N, k)``), else ``None``.
        direction: a unit wrench direction the grasp cannot resist (non-force-closure
            certificate), when found.
    """

    force_closure: bool
    rank: int
    status: str
    forces: FloatArray | None = None
    direction: FloatArray | None = None


def _rank(grasp: Grasp, tol: float = 1e-9) -> tuple[int, FloatArray]:
    return _rank_of(grasp_matrix(grasp), grasp.arm, tol)


def _rank_of(G: FloatArray, arm: float, tol: float = 1e-9) -> tuple[int, FloatArray]:
    """Numerical rank of the grasp matrix ``G`` and a unit wrench direction of least gain.

    The torque rows are divided by the grasp's torque arm ``arm`` (largest contact distance from
    the centre) first: ``D G`` with ``D = diag(1, 1, 1, 1/arm, 1/arm, 1/arm)`` has the rank of
    ``G`` (``D`` is invertible), but its rows are of one magnitude, so the relative tolerance
    ``tol`` does not depend on the grasp's size (a grasp scaled by ``s`` has torque rows ``s``
    times as large). A null direction ``u'`` of ``D G`` gives ``u = D u' / |D u'|`` for ``G``.
    """
    d = np.ones(6)
    if arm > 0:
        d[3:] = 1.0 / arm
    Uu, s, _ = np.linalg.svd(d[:, None] * G)
    rank = int(np.sum(s > tol * max(s[0], 1e-300)))
    u = d * Uu[:, -1]
    return rank, u / np.linalg.norm(u)


def rank_test(grasp: Grasp, tol: float = 1e-9) -> bool:
    """QT.1: whether the grasp matrix ``G`` has full row rank 6.

    ``tol`` is relative to the largest singular value of ``G`` with its torque rows divided by
    the torque arm (:attr:`quality.grasp.Grasp.arm`), so the verdict does not depend on scale.
    """
    return _rank(grasp, tol)[0] == 6


def contact_force_cones(
    grasp: Grasp, k: int, fn_min: float, fn_max: float | None = None
) -> tuple[list[FloatArray], list[float], list[object]]:
    """Clarabel constraints ``s = b - A x`` on the stacked contact forces ``x`` (``k`` per contact).

    Per contact, in this order: the Coulomb cone ``|(f1, f2)| <= mu fn`` (SOC(3)); then, in one
    nonnegative cone, ``fn >= fn_min``, ``fn <= fn_max`` (when given) and, for the soft finger,
    ``|ft| <= gamma fn`` (3.4). Shared by the force-closure SOCP (5.5) and the thesis' SOCPs.

    Returns:
        The rows of ``A``, the entries of ``b`` and the cones, to append after the caller's own.
    """
    import clarabel

    N = grasp.n_contacts
    n = N * k
    rows: list[FloatArray] = []
    b: list[float] = []
    cones: list[object] = []
    for i in range(N):
        o = i * k
        blk = np.zeros((3, n))  # s = [mu fn, f1, f2]
        blk[0, o + 2] = -grasp.mu
        blk[1, o] = -1.0
        blk[2, o + 1] = -1.0
        rows.append(blk)
        b += [0.0, 0.0, 0.0]
        cones.append(clarabel.SecondOrderConeT(3))
    lin: list[FloatArray] = []
    for i in range(N):
        o = i * k
        r = np.zeros(n)
        r[o + 2] = -1.0  # s = fn - fn_min >= 0
        lin.append(r)
        b.append(-fn_min)
        if fn_max is not None:
            r = np.zeros(n)
            r[o + 2] = 1.0  # s = fn_max - fn >= 0
            lin.append(r)
            b.append(fn_max)
        if k == 4:
            for sgn in (1.0, -1.0):  # s = gamma fn -+ ft >= 0
                r = np.zeros(n)
                r[o + 2] = -grasp.gamma
                r[o + 3] = sgn
                lin.append(r)
                b.append(0.0)
    rows.append(np.array(lin))
    cones.append(clarabel.NonnegativeConeT(len(lin)))
    return rows, b, cones


def _clarabel_solve(
    P: sp.csc_matrix,
    q: FloatArray,
    A: sp.csc_matrix,
    b: FloatArray,
    cones: list[object],
    max_iterations: int = 100,
    time_budget_s: float = 1.0,
) -> tuple[str, FloatArray]:
    import clarabel

    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.max_iter = max_iterations
    settings.time_limit = time_budget_s
    solver = clarabel.DefaultSolver(P, q, A, b, cones, settings)
    sol = solver.solve()
    return str(sol.status), np.asarray(sol.x, dtype=float)


def socp_force_closure(
    grasp: Grasp, eps_w: float = 1e-9, eps_f: float = 1e-3, time_budget_s: float = 1.0
) -> ForceClosureResult:
    """QT.1 then the SOCP feasibility test (5.5), solved with clarabel.

    Args:
        grasp: the grasp.
        eps_w: bound on the net wrench ``||G f||`` (5.5b).
        eps_f: lower bound on every normal force (5.5d).
        time_budget_s: solver time cap (s).
    """
    import clarabel

    rank, null_dir = _rank(grasp)
    if rank < 6:
        return ForceClosureResult(False, rank, RANK_DEFICIENT, direction=null_dir)
    G = grasp_matrix(grasp)
    N, k = grasp.n_contacts, 3 if grasp.contact == "hard" else 4
    n = N * k
    rows: list[FloatArray] = []
    b: list[float] = []
    cones: list[object] = []
    # (5.5b): s = [eps_w; G f] in SOC(7)
    blk = np.zeros((7, n))
    blk[1:] = -G
    rows.append(blk)
    b += [eps_w] + [0.0] * 6
    cones.append(clarabel.SecondOrderConeT(7))
    c_rows, c_b, c_cones = contact_force_cones(grasp, k, fn_min=eps_f)
    rows += c_rows
    b += c_b
    cones += c_cones
    A = sp.csc_matrix(np.vstack(rows))
    status, x = _clarabel_solve(
        sp.csc_matrix((n, n)), np.zeros(n), A, np.array(b), cones, time_budget_s=time_budget_s
    )
    ok = status in ("Solved", "AlmostSolved")
    return ForceClosureResult(ok, rank, status, forces=x.reshape(N, k) if ok else None)


def separating_direction(grasp: Grasp, time_budget_s: float = 1.0) -> FloatArray | None:
    """A unit wrench direction ``u`` with ``h_i(u) <= 0`` for all contacts, or ``None``.

    Solves the dual certificate SOCP described in the module docstring with clarabel. A returned
    ``u`` proves (to solver accuracy) that the grasp is not force closure: ``Q = 0``. ``None``
    (infeasible) with ``rank(G) = 6`` means force closure. For a rank-deficient ``G`` the left
    null vector is returned.
    """
    import clarabel

    rank, null_dir = _rank(grasp)
    if rank < 6:
        return null_dir / np.linalg.norm(null_dir)
    Gs = grasp_matrices(grasp)  # (N, 6, k)
    N, _, k = Gs.shape
    soft = k == 4 and grasp.gamma > 0
    n = 6 + (N if soft else 0)
    rows: list[FloatArray] = []
    b: list[float] = []
    cones: list[object] = []
    eq = np.zeros((1, n))
    eq[0, :6] = -Gs[:, :, 2].sum(axis=0)  # s = 1 + sum_i g_in . u = 0
    rows.append(eq)
    b.append(1.0)
    cones.append(clarabel.ZeroConeT(1))
    for i in range(N):
        blk = np.zeros((3, n))  # s = [-g_n.u - gamma s_i, mu g_1.u, mu g_2.u]
        blk[0, :6] = Gs[i, :, 2]
        if soft:
            blk[0, 6 + i] = grasp.gamma
        blk[1, :6] = -grasp.mu * Gs[i, :, 0]
        blk[2, :6] = -grasp.mu * Gs[i, :, 1]
        rows.append(blk)
        b += [0.0, 0.0, 0.0]
        cones.append(clarabel.SecondOrderConeT(3))
    if soft:
        blk = np.zeros((2 * N, n))
        for i in range(N):  # s_i -+ g_t.u >= 0
            blk[2 * i, 6 + i] = -1.0
            blk[2 * i, :6] = Gs[i, :, 3]
            blk[2 * i + 1, 6 + i] = -1.0
            blk[2 * i + 1, :6] = -Gs[i, :, 3]
        rows.append(blk)
        b += [0.0] * (2 * N)
        cones.append(clarabel.NonnegativeConeT(2 * N))
    A = sp.csc_matrix(np.vstack(rows))
    status, x = _clarabel_solve(
        sp.csc_matrix((n, n)), np.zeros(n), A, np.array(b), cones, time_budget_s=time_budget_s
    )
    if status not in ("Solved", "AlmostSolved"):
        return None
    u = x[:6]
    nu = float(np.linalg.norm(u))
    return u / nu if nu > 0 else None


def is_force_closure(grasp: Grasp) -> bool:
    """Force closure by QT.1 and the dual certificate (no separating direction exists)."""
    return rank_test(grasp) and separating_direction(grasp) is None
