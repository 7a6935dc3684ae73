"""armhand.ik.hierarchy: the stacked ProxSuite QPs are lexicographic (brute-force references)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from armhand.core.errors import InputError
from armhand.ik.hierarchy import Hierarchy, Level

# qpsolvers converts the reference's dense matrices for Clarabel and says so each time.
# (and reports an "AlmostSolved" reference, whose values the tolerances below still check).
pytestmark = [
    pytest.mark.filterwarnings("ignore:Converted matrix"),
    pytest.mark.filterwarnings("ignore:Clarabel.rs terminated"),
]


def _stack(rng, n, sizes, rank_deficient=False):
    levels = []
    for k, m in enumerate(sizes):
        A = rng.normal(size=(m, n))
        if rank_deficient and m > 1 and k == 1:
            A[-1] = A[0] * 2.0  # a level whose own rows are dependent
        levels.append(Level(A, rng.normal(size=m), f"level{k}"))
    return levels


def _pinv(M, tol=1e-9):
    """Moore-Penrose inverse with an absolute singular-value cut-off."""
    U, s, Vt = np.linalg.svd(M, full_matrices=False)
    inv = np.where(s > tol, 1.0 / np.where(s > tol, s, 1.0), 0.0)
    return (Vt.T * inv) @ U.T


def _nullspace_closed_form(levels, n):
    """Augmented null-space projection (4.2): x_k = x + (A_k N)^+ (b_k - A_k x), no limits."""
    x = np.zeros(n)
    N = np.eye(n)
    stacked = np.zeros((0, n))
    smallest = np.inf  # the smallest non-zero singular value of any A_k N_{k-1}
    for lv in levels:
        sv = np.linalg.svd(lv.A @ N, compute_uv=False)
        smallest = min(smallest, float(np.min(sv[sv > 1e-9], initial=np.inf)))
        x = x + _pinv(lv.A @ N) @ (lv.b - lv.A @ x)
        stacked = np.vstack([stacked, lv.A])
        N = np.eye(n) - _pinv(stacked) @ stacked
    return x, smallest


def _held_reference(levels, n, lower, upper, C=None, lo=None, hi=None):
    """Level by level with the higher levels held by equality rows, solved by Clarabel.

    This is the textbook formulation (A_j x = A_j x_j for j < k, the held rows reduced to a
    basis of their row space so that the interior-point solver sees no redundant equalities),
    a different formulation and a different solver from the code under test (null-space
    elimination with ProxSuite). Returns each level's optimal A_k x.
    """
    from qpsolvers import solve_qp

    x = np.zeros(n)
    held_A, held_y = np.zeros((0, n)), np.zeros(0)
    values = []
    for lv in levels:
        P = lv.A.T @ lv.A + 1e-12 * np.eye(n)
        q = -lv.A.T @ lv.b
        G = [np.eye(n), -np.eye(n)]
        h = [upper, -lower]
        if C is not None:
            G += [C, -C]
            h += [hi, -lo]
        # The limits widened by 1e-9: the held values come from a solver with its own round-off,
        # and an interior-point method needs the feasible set not to collapse onto a face.
        G, h = np.vstack(G), np.concatenate(h) + 1e-9
        keep = np.isfinite(h)
        Aeq = beq = None
        if held_A.shape[0]:
            U, s, _ = np.linalg.svd(held_A, full_matrices=False)
            basis = U[:, s > 1e-9 * s[0]].T  # combinations of the held rows, independent
            Aeq, beq = basis @ held_A, basis @ held_y
        if Aeq is not None and Aeq.shape[0] == n:
            pass  # the levels above fix x completely
        else:
            for tol in (1e-11, 1e-9, 1e-7):  # Clarabel stalls on some degenerate faces
                sol = solve_qp(P, q, G[keep], h[keep], Aeq, beq, solver="clarabel",
                               tol_feas=tol, tol_gap_abs=tol, tol_gap_rel=tol)  # fmt: skip
                if sol is not None:
                    break
            assert sol is not None
            x = sol
        values.append(lv.A @ x)
        held_A = np.vstack([held_A, lv.A])
        held_y = np.concatenate([held_y, lv.A @ x])
    return values


@settings(max_examples=25)
@given(seed=st.integers(0, 10_000), n=st.integers(3, 8), deficient=st.booleans())
def test_unconstrained_stack_equals_the_nullspace_closed_form(seed, n, deficient):
    rng = np.random.default_rng(seed)
    sizes = list(rng.integers(1, 4, size=rng.integers(2, 5)))
    levels = _stack(rng, n, sizes, deficient)
    step = Hierarchy(n, damping=1e-10).solve(levels, -np.inf, np.inf)
    # (A level may end "max_iterations" here: with damping 1e-10 the directions no level
    # constrains have almost no curvature; the levels' values are what must hold.)
    x_ref, smallest = _nullspace_closed_form(levels, n)
    # The damping biases a level by about damping / sigma^2: keep the stacks where that is < 1e-6.
    assume(smallest > 1e-2)
    for lv in levels:
        np.testing.assert_allclose(lv.A @ step.x, lv.A @ x_ref, rtol=1e-5, atol=1e-5)
    # (x itself is unique only up to the null space of the whole stack, where the damping is
    # the only, very weak, objective: the levels' values are what the hierarchy defines.)


@settings(max_examples=25)
@given(seed=st.integers(0, 10_000), n=st.integers(3, 8), with_inequalities=st.booleans())
def test_limited_stack_is_lexicographic_against_brute_force(seed, n, with_inequalities):
    rng = np.random.default_rng(seed)
    sizes = list(rng.integers(1, 4, size=rng.integers(2, 5)))
    levels = _stack(rng, n, sizes)
    lower = -rng.uniform(0.05, 1.0, size=n)
    upper = rng.uniform(0.05, 1.0, size=n)
    C = lo = hi = None
    if with_inequalities:
        C = rng.normal(size=(2, n))
        lo, hi = np.array([-0.3, -np.inf]), np.array([np.inf, 0.2])
    step = Hierarchy(n, damping=1e-10).solve(levels, lower, upper, C, lo, hi)
    assert step.solved, step.statuses
    assert np.all(step.x >= lower - 1e-7) and np.all(step.x <= upper + 1e-7)
    if C is not None:
        assert (C @ step.x)[0] >= -0.3 - 1e-7 and (C @ step.x)[1] <= 0.2 + 1e-7
    reference = _held_reference(levels, n, lower, upper, C, lo, hi)
    for k, (lv, y_ref) in enumerate(zip(levels, reference)):
        np.testing.assert_allclose(lv.A @ step.x, y_ref, rtol=1e-5, atol=2e-5, err_msg=f"level {k}")
        # Never worse than the level's optimum under the levels above it.
        assert step.residuals[k] <= np.linalg.norm(y_ref - lv.b) * (1 + 1e-5) + 2e-5


def test_a_lower_level_cannot_pull_a_higher_one():
    """Two conflicting one-row levels on one variable: the first wins exactly."""
    levels = [Level(np.array([[1.0]]), np.array([0.3])), Level(np.array([[1.0]]), np.array([-5.0]))]
    step = Hierarchy(1).solve(levels, -1.0, 1.0)
    assert step.x[0] == pytest.approx(0.3, abs=1e-6)
    assert step.residuals == pytest.approx((0.0, 5.3), abs=1e-6)
    # With the box tighter than the first target, level 1 is optimal at the bound.
    step = Hierarchy(1).solve(levels, -1.0, 0.1)
    assert step.x[0] == pytest.approx(0.1, abs=1e-6)


def test_persistent_qps_warm_start_and_rebuild_on_new_sizes():
    rng = np.random.default_rng(1)
    h = Hierarchy(6)
    for _ in range(3):  # same sizes: update + warm start
        levels = _stack(rng, 6, [3, 2, 4])
        lower, upper = -rng.uniform(0.1, 1, 6), rng.uniform(0.1, 1, 6)
        warm = h.solve(levels, lower, upper)
        cold = Hierarchy(6).solve(levels, lower, upper)
        for lv in levels:
            np.testing.assert_allclose(lv.A @ warm.x, lv.A @ cold.x, atol=1e-6)
    levels = _stack(rng, 6, [2, 2])  # new sizes: the QPs are rebuilt
    warm, cold = h.solve(levels, -1, 1), Hierarchy(6).solve(levels, -1, 1)
    for lv in levels:
        np.testing.assert_allclose(lv.A @ warm.x, lv.A @ cold.x, atol=1e-6)


def test_bad_input_names_the_field():
    h = Hierarchy(2)
    good = [Level(np.eye(2), np.zeros(2))]
    with pytest.raises(InputError, match=r"levels\[0\]\.A"):
        h.solve([Level(np.eye(3), np.zeros(3))], -1, 1)
    with pytest.raises(InputError, match=r"levels\[0\]\.b"):
        h.solve([Level(np.eye(2), np.array([np.nan, 0.0]))], -1, 1)
    with pytest.raises(InputError, match=r"lower\[1\]"):
        h.solve(good, [0.0, 2.0], [1.0, 1.0])
    with pytest.raises(InputError, match="^upper"):
        h.solve(good, -1, [1.0, 1.0, 1.0])
    with pytest.raises(InputError, match="^n:"):
        Hierarchy(0)


@settings(max_examples=15)
@given(seed=st.integers(0, 10_000), mu=st.sampled_from([0.0, 1e-6, 1e-3]))
def test_solve_free_is_the_augmented_null_space_closed_form(seed, mu):
    """Without limits, solve_free (one SVD per level) equals the closed form (4.2) (mu = 0)
    and the QP path with infinite bounds (any mu)."""
    rng = np.random.default_rng(seed)
    n = 12
    levels = _stack(rng, n, [3, 4, 2, n], rank_deficient=True)
    free = Hierarchy(n, damping=mu).solve_free(levels)
    assert free.statuses == ("solved",) * 4
    if mu == 0.0:
        x, smallest = _nullspace_closed_form(levels, n)
        assume(smallest > 1e-3)
        np.testing.assert_allclose(free.x, x, atol=1e-8)
    else:
        qp = Hierarchy(n, damping=mu).solve(levels, -np.inf, np.inf)
        np.testing.assert_allclose(free.x, qp.x, atol=1e-8)


def _damped_reference(levels, n, lower, upper, mu):
    """Level by level, the damped objective ||A_k x - b_k||^2 + mu ||x||^2 under the box and
    the held equalities A_j x = A_j x_j (j < k), by Clarabel at tight tolerance: a different
    formulation (explicit equalities, an interior-point solver) from the active set under test,
    each level's answer then polished to the exact optimum and certified by its KKT conditions
    (_polish). With mu > 0 each level's minimiser is unique, so x itself is compared."""
    from qpsolvers import solve_qp

    x = np.zeros(n)
    held_A, held_y = np.zeros((0, n)), np.zeros(0)
    G = np.vstack([np.eye(n), -np.eye(n)])
    h = np.concatenate([upper, -lower])
    for lv in levels:
        P = 2 * (lv.A.T @ lv.A + mu * np.eye(n))
        q = -2 * lv.A.T @ lv.b
        Aeq = beq = None
        if held_A.shape[0]:
            U, s, _ = np.linalg.svd(held_A, full_matrices=False)
            basis = U[:, s > 1e-9 * s[0]].T
            Aeq, beq = basis @ held_A, basis @ held_y
        for tol in (1e-12, 1e-10, 1e-9):  # Clarabel stalls on some degenerate faces
            sol = solve_qp(P, q, G, h, Aeq, beq, solver="clarabel",
                           tol_feas=tol, tol_gap_abs=tol, tol_gap_rel=tol)  # fmt: skip
            if sol is not None:
                break
        assert sol is not None
        x = _polish(lv, held_A, held_y, lower, upper, mu, sol)
        held_A = np.vstack([held_A, lv.A])
        held_y = np.concatenate([held_y, lv.A @ x])
    return x


def _polish(lv, held_A, held_y, lower, upper, mu, x):
    """Clarabel's level optimum made exact and certified. An interior-point answer meets the
    held equalities only to its feasibility tolerance (hypothesis' seed 5443: 6e-8 off
    A_0 x = y_0 bought 8e-8 at level 1) and stops short of a bound it should touch (seed 332:
    1.9e-5 inside). Guess the active bounds from Clarabel's x (those within 1e-9..1e-3 of a
    bound), solve the KKT system on that guess, and keep the first point that is feasible and
    satisfies the KKT conditions (multipliers of the right sign): for this convex QP that
    certifies the exact optimum, with no use of the code under test."""
    if held_A.shape[0]:
        U, s, _ = np.linalg.svd(held_A, full_matrices=False)
        basis = U[:, s > 1e-9 * s[0]].T
        E, e = basis @ held_A, basis @ held_y
    else:
        E, e = np.zeros((0, x.size)), np.zeros(0)
    for gap in (1e-9, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3):
        point = _kkt_point(lv, E, e, lower, upper, mu, x - lower < gap, upper - x < gap)
        if point is not None:
            return point
    raise AssertionError("the reference could not certify Clarabel's level optimum")


def _kkt_point(lv, E, e, lower, upper, mu, at_lo, at_hi):
    """The minimiser of level ``lv`` with the bounds ``at_lo``/``at_hi`` held as equalities and
    E x = e, if it is in the box and its bound multipliers have the KKT sign; else None."""
    free = ~(at_lo | at_hi)
    x0 = np.where(at_lo, lower, np.where(at_hi, upper, 0.0))
    H = lv.A.T @ lv.A + mu * np.eye(x0.size)  # half the Hessian; gradient/2 = H x - A^T b
    k, m = int(free.sum()), E.shape[0]
    Ef = E[:, free]
    K = np.block([[H[np.ix_(free, free)], Ef.T], [Ef, np.zeros((m, m))]])
    rhs = np.concatenate([lv.A[:, free].T @ lv.b - H[free] @ x0, e - E @ x0])
    z = np.linalg.lstsq(K, rhs, rcond=1e-13)[0]
    x = x0.copy()
    x[free] = z[:k]
    if np.linalg.norm(K @ z - rhs) > 1e-10 * (1 + np.linalg.norm(rhs)):
        return None  # the held bounds and equalities are inconsistent
    if np.any(x < lower - 1e-12) or np.any(x > upper + 1e-12):
        return None
    # KKT: g + E^T lam + nu_hi - nu_lo = 0 with nu >= 0 on the held bounds and lam free; lam
    # need not be unique (the bounds and E may fix the same variable), so the multipliers are
    # found together by non-negative least squares, lam = lam+ - lam-.
    from scipy.optimize import nnls

    g = H @ x - lv.A.T @ lv.b
    eye = np.eye(x.size)
    M = np.hstack([E.T, -E.T, eye[:, at_hi], -eye[:, at_lo]])
    if M.shape[1]:
        residual = nnls(M, -g, maxiter=50 * M.shape[1])[1]
    else:
        residual = float(np.linalg.norm(g))
    if residual > 1e-9 * (1.0 + np.abs(lv.A.T @ lv.b).max()):
        return None
    return np.clip(x, lower, upper)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 100_000), n=st.integers(2, 9), deficient=st.booleans(),
       mu=st.sampled_from([1e-4, 1e-2]))  # fmt: skip
def test_solve_box_active_set_equals_a_tight_qp_reference(seed, n, deficient, mu):
    """The box-only active set (no ProxSuite) is the exact lexicographic optimum: x equal to
    Clarabel's held-equality solution on random stacks, with tight boxes that bind."""
    rng = np.random.default_rng(seed)
    sizes = list(rng.integers(1, 4, size=rng.integers(1, 5)))
    levels = _stack(rng, n, sizes, deficient)
    lower = -rng.uniform(0.01, 0.5, size=n)
    upper = rng.uniform(0.01, 0.5, size=n)
    step = Hierarchy(n, damping=mu).solve_box(levels, lower, upper)
    assert step.statuses == ("solved",) * len(levels)
    assert np.all(step.x >= lower) and np.all(step.x <= upper)
    ref = _damped_reference(levels, n, lower, upper, mu)
    # the reference is certified exact (KKT, see _polish) and, with mu > 0, each level's
    # minimiser is unique: x itself and every level's value agree to rounding
    for lv in levels:
        ours = float(np.sum((lv.A @ step.x - lv.b) ** 2) + mu * step.x @ step.x)
        theirs = float(np.sum((lv.A @ ref - lv.b) ** 2) + mu * ref @ ref)
        assert abs(ours - theirs) <= 1e-10 * (1.0 + theirs)
    np.testing.assert_allclose(step.x, ref, atol=1e-8)


def test_solve_box_from_a_start_outside_the_box_and_equal_bounds():
    """A box that excludes 0 (a joint beyond its limit, pulled back) and a fixed variable."""
    levels = [Level(np.array([[1.0, 1.0]]), np.array([1.0]))]
    step = Hierarchy(2, damping=1e-6).solve_box(levels, [0.2, 0.0], [0.5, 0.0])
    np.testing.assert_allclose(step.x, [0.5, 0.0], atol=1e-12)


def test_solve_box_is_bit_identical_across_calls():
    rng = np.random.default_rng(3)
    levels = _stack(rng, 8, [3, 2, 8])
    lo, hi = -rng.uniform(0.05, 0.2, 8), rng.uniform(0.05, 0.2, 8)
    a = Hierarchy(8, damping=1e-4).solve_box(levels, lo, hi)
    b = Hierarchy(8, damping=1e-4).solve_box([Level(lv.A.copy(), lv.b.copy()) for lv in levels],
                                             lo.copy(), hi.copy())  # fmt: skip
    np.testing.assert_array_equal(a.x, b.x)


# ------------------------------------------------------------------ the kernel's factorisations
# (armhand.ik._box_kernel replaces LAPACK's SVD by a pivoted Householder QR written out; each
# primitive is checked against numpy's SVD / least squares, an independent implementation.)


def _rank_deficient(rng, m, n, rank):
    return rng.normal(size=(m, rank)) @ rng.normal(size=(rank, n))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 100_000), m=st.integers(1, 8), n=st.integers(1, 16))
def test_pivoted_qr_null_space_equals_the_svd_null_space(seed, m, n):
    from armhand.ik._box_kernel import null_basis

    rng = np.random.default_rng(seed)
    rank = int(rng.integers(0, min(m, n) + 1))
    M = _rank_deficient(rng, m, n, rank) if rank else np.zeros((m, n))
    N = null_basis(np.eye(n), M, 1e-9, 1.0)
    s = np.linalg.svd(M, compute_uv=False)
    expected = n - int(np.sum(s > 1e-9 * max(s.max(initial=0.0), 1.0)))
    assert N.shape == (n, expected)
    np.testing.assert_allclose(N.T @ N, np.eye(expected), atol=1e-12)
    np.testing.assert_allclose(M @ N, 0.0, atol=1e-9 * max(1.0, np.abs(M).max()))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 100_000), p=st.integers(1, 8), r=st.integers(1, 12),
       mu=st.sampled_from([0.0, 1e-4, 1e-2]), deficient=st.booleans())  # fmt: skip
def test_face_step_equals_numpy_damped_least_squares(seed, p, r, mu, deficient):
    """w = argmin ||A N w - res||^2 + mu ||u + w||^2 (minimum norm when mu = 0)."""
    from armhand.ik._box_kernel import face_step

    rng = np.random.default_rng(seed)
    n = r + int(rng.integers(0, 4))
    N = np.linalg.qr(rng.normal(size=(n, n)))[0][:, :r].copy()
    A = _rank_deficient(rng, p, n, max(1, min(p, r) - 1)) if deficient else rng.normal(size=(p, n))
    res, u = rng.normal(size=p), rng.normal(size=r)
    w = face_step(A, res, N, u, mu, 1e-9)
    M = A @ N
    if mu > 0:
        ref = np.linalg.solve(M.T @ M + mu * np.eye(r), M.T @ res - mu * u)
    else:
        ref = np.linalg.lstsq(M, res, rcond=1e-9)[0]  # the minimum-norm solution
    np.testing.assert_allclose(w, ref, atol=1e-8 * max(1.0, np.abs(ref).max()))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 100_000), n=st.integers(2, 16))
def test_one_more_held_variable_by_one_reflection_equals_a_fresh_basis(seed, n):
    """_drop_row (one Householder reflection) spans the same subspace as the basis computed
    from scratch for the enlarged working set."""
    from armhand.ik._box_kernel import _drop_row, _restrict

    rng = np.random.default_rng(seed)
    Z = np.linalg.qr(rng.normal(size=(n, n)))[0][:, : int(rng.integers(1, n + 1))].copy()
    W = rng.random(n) < 0.3
    free = np.flatnonzero(~W)
    if free.size == 0:
        return
    j = int(rng.choice(free))
    N = _restrict(Z, W)
    W2 = W.copy()
    W2[j] = True
    a, b = _drop_row(N, j), _restrict(Z, W2)
    assert a.shape == b.shape
    np.testing.assert_allclose(a @ a.T, b @ b.T, atol=1e-10)  # the same orthogonal projector
    np.testing.assert_allclose(a[W2], 0.0, atol=1e-12)


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 100_000), n=st.sampled_from([14, 15, 23, 24]))
def test_solve_box_at_the_ik_sizes_equals_a_tight_qp_reference(seed, n):
    """Stacks shaped like the IK's (3-, 2-, 3-row task levels over nv = 14..24 variables, then a
    weighted posture level with one row per variable) under a trust box that binds, against
    Clarabel's held-equality solution."""
    rng = np.random.default_rng(seed)
    levels = _stack(rng, n, [3, 2, 3])
    levels.append(Level(0.1 * np.eye(n), 0.1 * rng.normal(scale=0.1, size=n)))
    r = rng.uniform(0.05, 0.3)
    lower = np.maximum(-rng.uniform(0.0, 1.0, n), -r)
    upper = np.minimum(rng.uniform(0.0, 1.0, n), r)
    step = Hierarchy(n, damping=1e-4).solve_box(levels, lower, upper)
    assert step.statuses == ("solved",) * len(levels)
    assert np.all(step.x >= lower) and np.all(step.x <= upper)
    np.testing.assert_allclose(step.x, _damped_reference(levels, n, lower, upper, 1e-4), atol=1e-8)


@settings(max_examples=15)
@given(seed=st.integers(0, 10_000), n=st.integers(3, 8))
def test_the_levels_qps_handed_to_another_solver_give_the_same_stack(seed, n):
    """With binding rows the stack poses one QP per level; ``keep_problems`` keeps them as
    ``qpsolvers.Problem``s, and ``solver="clarabel"`` (at tight tolerances) solves each by
    Clarabel instead of ProxSuite: the levels' values agree with ProxSuite's stack and with the
    brute force."""
    from qpsolvers import Problem

    rng = np.random.default_rng(seed)
    levels = _stack(rng, n, list(rng.integers(1, 4, size=rng.integers(2, 4))))
    lower, upper = -rng.uniform(0.05, 1.0, size=n), rng.uniform(0.05, 1.0, size=n)
    C = rng.normal(size=(2, n))
    lo, hi = np.array([-0.3, -np.inf]), np.array([np.inf, 0.2])
    ours = Hierarchy(n, damping=1e-10, keep_problems=True)
    a = ours.solve(levels, lower, upper, C, lo, hi)
    assume(ours.problems)  # a row binds, so the stack needs its QPs (about 60 % of the draws)
    tight = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}
    other = Hierarchy(n, damping=1e-10, solver="clarabel", solver_options=tight)
    b = other.solve(levels, lower, upper, C, lo, hi)
    assert a.solved, a.statuses
    assume(b.solved)  # Clarabel itself stops short at these tolerances on about 3 % of draws
    reference = _held_reference(levels, n, lower, upper, C, lo, hi)
    for k, (lv, y_ref) in enumerate(zip(levels, reference)):
        np.testing.assert_allclose(lv.A @ b.x, y_ref, rtol=1e-5, atol=2e-5, err_msg=f"level {k}")
        np.testing.assert_allclose(lv.A @ b.x, lv.A @ a.x, rtol=1e-5, atol=2e-5)
    assert all(isinstance(p, Problem) for p in ours.problems)
    assert len(ours.problems) <= len(levels) and ours.problems[0].P.shape == (n, n)


def test_an_unknown_solver_is_refused():
    with pytest.raises(InputError, match="solver: 'nope' is not an installed qpsolvers solver"):
        Hierarchy(3, solver="nope")
