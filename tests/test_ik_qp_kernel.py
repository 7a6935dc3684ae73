"""The compiled dual active-set QP (armhand.ik._qp_kernel) against independent references.

References: Clarabel (an interior-point solver, another algorithm and code), the KKT conditions
checked directly on the returned point and multipliers, brute-force enumeration of active faces
on small problems, and Clarabel's own infeasibility verdict.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armhand.ik._qp_kernel import active_set_qp
from armhand.ik.hierarchy import Hierarchy, Level, _clarabel_qp

TOL = 1e-12


def _random_qp(rng: np.random.Generator, n: int, m: int, kind: str = "plain"):  # type: ignore[no-untyped-def]
    """A strictly convex QP that has a feasible point ``ys`` (not necessarily 0)."""
    A = rng.normal(size=(n + 3, n))
    H = A.T @ A + 1e-6 * np.eye(n)
    g = 3 * rng.normal(size=n)
    ys = 0.3 * rng.normal(size=n)
    C = rng.normal(size=(m, n))
    if kind == "dependent" and m > 3:  # more rows than their span (the null-space levels' Z)
        r = max(1, min(m, n // 2))
        C = np.linalg.qr(rng.normal(size=(m, r)))[0] @ rng.normal(size=(r, n))
    if kind == "duplicate" and m > 2:
        C[1] = C[0]
        C[2] = -2.0 * C[0]
    c = C @ ys
    l, u = c - rng.uniform(0, 0.5, m), c + rng.uniform(0, 0.5, m)
    l[rng.random(m) < 0.3] = -np.inf
    u[rng.random(m) < 0.3] = np.inf
    eq = rng.random(m) < 0.05
    l[eq] = u[eq] = c[eq]
    lb, ub = ys - rng.uniform(0.1, 1, n), ys + rng.uniform(0.1, 1, n)
    return H, g, C, l, u, lb, ub


def _stacked(C, l, u, lb, ub):  # type: ignore[no-untyped-def]
    n = C.shape[1]
    return np.vstack([C, np.eye(n)]), np.r_[l, lb], np.r_[u, ub]


def _kkt(H, g, Cf, lf, uf, y, z):  # type: ignore[no-untyped-def]
    """Worst violation of each KKT condition (ProxSuite's signs: H y + g + C^T z = 0, z <= 0 at
    a lower side, >= 0 at an upper one, 0 off both)."""
    r = Cf @ y
    primal = max(0.0, float(np.max(r - uf, initial=0)), float(np.max(lf - r, initial=0)))
    stat = float(np.max(np.abs(H @ y + g + Cf.T @ z)))
    at_lo = np.abs(r - lf) <= 1e-9 * (1 + np.abs(np.where(np.isfinite(lf), lf, 0)))
    at_hi = np.abs(r - uf) <= 1e-9 * (1 + np.abs(np.where(np.isfinite(uf), uf, 0)))
    sign = float(np.max(np.where(at_lo & ~at_hi, z, 0), initial=0))
    sign = max(sign, float(np.max(np.where(at_hi & ~at_lo, -z, 0), initial=0)))
    comp = float(np.max(np.where(at_lo | at_hi, 0, np.abs(z)), initial=0))
    return primal, stat, sign, comp


@pytest.mark.parametrize("kind", ["plain", "dependent", "duplicate"])
def test_matches_clarabel_and_kkt(kind: str) -> None:
    rng = np.random.default_rng({"plain": 0, "dependent": 1, "duplicate": 2}[kind])
    worst = 0.0
    for _ in range(150):
        n, m = int(rng.integers(2, 16)), int(rng.integers(0, 30))
        H, g, C, l, u, lb, ub = _random_qp(rng, n, m, kind)  # noqa: E741
        Cf, lf, uf = _stacked(C, l, u, lb, ub)
        code, y, z, its = active_set_qp(H, g, Cf, lf, uf, 500, TOL)
        assert code == 0 and its >= 0
        ref = _clarabel_qp(H, g, C, l, u, lb, ub)
        assert ref is not None
        worst = max(worst, float(np.max(np.abs(y - ref[0]))))
        primal, stat, sign, comp = _kkt(H, g, Cf, lf, uf, y, z)
        scale = 1.0 + float(np.max(np.abs(g)))
        assert primal <= 1e-10 and stat <= 1e-9 * scale and sign <= 1e-9 * scale
        assert comp <= 1e-9 * scale
    assert worst <= 1e-6  # Clarabel's own accuracy at its tolerances


def test_brute_force_faces() -> None:
    """On small problems the optimum equals the best KKT point over every active face."""
    rng = np.random.default_rng(7)
    for _ in range(40):
        n, m = int(rng.integers(1, 4)), int(rng.integers(1, 5))
        H, g, C, l, u, lb, ub = _random_qp(rng, n, m)  # noqa: E741
        Cf, lf, uf = _stacked(C, l, u, lb, ub)
        code, y, _, _ = active_set_qp(H, g, Cf, lf, uf, 500, TOL)
        assert code == 0
        best, f_best = None, np.inf
        rows = range(Cf.shape[0])
        for k in range(0, n + 1):
            for face in itertools.combinations(rows, k):
                for sides in itertools.product((0, 1), repeat=k):
                    b = np.array([lf[i] if s == 0 else uf[i] for i, s in zip(face, sides)])
                    if not np.all(np.isfinite(b)):
                        continue
                    A = Cf[list(face)]
                    K = np.block([[H, A.T], [A, np.zeros((k, k))]])
                    try:
                        sol = np.linalg.solve(K, np.r_[-g, b])
                    except np.linalg.LinAlgError:
                        continue
                    x = sol[:n]
                    r = Cf @ x
                    if np.all(r >= lf - 1e-9) and np.all(r <= uf + 1e-9):
                        f = 0.5 * x @ H @ x + g @ x
                        if f < f_best:
                            best, f_best = x, f
        assert best is not None
        np.testing.assert_allclose(y, best, atol=1e-9)


def test_infeasible_rows_are_reported() -> None:
    """Contradicting rows (x0 >= 1 and x0 + 0 x1 <= 0.5) give status 3, as Clarabel finds no
    solution either; a feasible start is not needed (y = 0 breaks a row here)."""
    H, g = np.eye(2), np.zeros(2)
    C = np.array([[1.0, 0.0], [1.0, 0.0]])
    l, u = np.array([1.0, -np.inf]), np.array([np.inf, 0.5])
    code, _, _, _ = active_set_qp(H, g, C, l, u, 100, TOL)
    assert code == 3
    assert _clarabel_qp(H, g, C, l, u, None, None) is None
    code, y, _, _ = active_set_qp(H, g, C, l, np.array([np.inf, 1.0]), 100, TOL)
    assert code == 0
    np.testing.assert_allclose(y, [1.0, 0.0], atol=1e-14)


def test_not_positive_definite_and_cap() -> None:
    C = np.ones((1, 2))
    code = active_set_qp(-np.eye(2), np.zeros(2), C, np.ones(1), np.full(1, 2.0), 10, TOL)[0]
    assert code == 2
    rng = np.random.default_rng(3)
    H, g, C, l, u, lb, ub = _random_qp(rng, 8, 20)  # noqa: E741
    Cf, lf, uf = _stacked(C, l, u, lb, ub)
    full = active_set_qp(H, g, Cf, lf, uf, 500, TOL)
    assert full[0] == 0 and full[3] > 1
    assert active_set_qp(H, g, Cf, lf, uf, full[3] - 1, TOL)[0] == 1


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), scale=st.floats(0.01, 100.0))
def test_row_order_and_scaling_do_not_move_the_optimum(seed: int, scale: float) -> None:
    """Permuting the rows and scaling each by a positive factor (sides with it) is the same QP."""
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(2, 10)), int(rng.integers(1, 15))
    H, g, C, l, u, lb, ub = _random_qp(rng, n, m)  # noqa: E741
    Cf, lf, uf = _stacked(C, l, u, lb, ub)
    y = active_set_qp(H, g, Cf, lf, uf, 500, TOL)[1]
    perm = rng.permutation(Cf.shape[0])
    s = scale * rng.uniform(0.5, 2.0, Cf.shape[0])
    code, y2, _, _ = active_set_qp(H, g, Cf[perm] * s[perm, None], lf[perm] * s[perm],
                                   uf[perm] * s[perm], 500, TOL)  # fmt: skip
    assert code == 0
    np.testing.assert_allclose(y2, y, atol=1e-8 * (1 + np.max(np.abs(y))))


def test_hierarchy_backends_agree() -> None:
    """A stack whose rows bind: the default backend and ProxSuite's path give the same levels
    (to ProxSuite's polish), and the default repeats its bits."""
    rng = np.random.default_rng(11)
    n = 9
    levels = [Level(rng.normal(size=(3, n)), rng.normal(size=3)),
              Level(rng.normal(size=(4, n)), rng.normal(size=4))]  # fmt: skip
    C = rng.normal(size=(5, n))
    steps = {}
    for backend in ("active_set", "proxsuite"):
        h = Hierarchy(n, damping=1e-6, backend=backend)
        steps[backend] = h.solve(levels, -0.2, 0.2, C, -0.1 * np.ones(5), 0.1 * np.ones(5))
    a, p = steps["active_set"], steps["proxsuite"]
    assert a.statuses == p.statuses
    assert any(i > 0 for i in a.iterations)  # the QPs ran (the rows bind)
    np.testing.assert_allclose(a.x, p.x, atol=1e-7)
    again = Hierarchy(n, damping=1e-6).solve(levels, -0.2, 0.2, C, -0.1 * np.ones(5),
                                             0.1 * np.ones(5))  # fmt: skip
    assert again.x.tobytes() == a.x.tobytes()


def test_solve_ik_backend_option() -> None:
    """``options={"qp_backend": ...}`` reaches the hierarchy; a wrong name is refused by name."""
    import robots
    from armhand.core.errors import InputError
    from armhand.core.examples import example_path
    from armhand.ik import solve_ik
    from armhand.ik.files import load_targets

    kb = robots.load("kuka_barrett")
    target = load_targets(example_path("kuka_barrett_targets"))[0]
    with pytest.raises(InputError, match="qp_backend"):
        solve_ik(kb, target, options={"qp_backend": "osqp"})
    r = solve_ik(kb, target, options={"qp_backend": "proxsuite"})
    assert r.success
