"""Per-contact friction (``Grasp.contact_mu``) against references built without it.

The reference builds each contact's friction pyramid from scratch with its own ``mu_i``
(orthonormal tangents, no scaled columns), takes the Minkowski sum of the contact sets
``conv{0, w_i1..w_im}`` in 6-D with scipy's Qhull and its facet distances: inscribed pyramids
give a lower bound on Q, circumscribed ones (``mu_i / cos(pi/m)``) an upper bound.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from armhand.core.errors import InputError
from quality import Grasp, exact_quality, socp_force_closure
from quality.grasp_matrix import grasp_matrices


def _pyramid_wrenches(p, n, mu: float, c, m: int) -> np.ndarray:
    """The ``m`` edge wrenches of one contact's friction pyramid, at unit normal force."""
    n = np.asarray(n, float)
    a = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    th = 2 * np.pi * np.arange(m) / m
    f = n + mu * (np.cos(th)[:, None] * t1 + np.sin(th)[:, None] * t2)
    return np.hstack([f, np.cross(np.asarray(p, float) - c, f)])


def _qhull_linf(points, normals, mus, c, m: int, circumscribed: bool) -> float:
    scale = 1.0 / np.cos(np.pi / m) if circumscribed else 1.0
    sets = [np.vstack([np.zeros(6), _pyramid_wrenches(p, n, mu * scale, c, m)])
            for p, n, mu in zip(points, normals, mus)]  # fmt: skip
    W = np.array([sum(ws) for ws in itertools.product(*sets)])
    hull = ConvexHull(W)
    return float(max(0.0, (-hull.equations[:, 6]).min()))


POINTS = np.array([[0.05, 0.0, 0.0], [-0.05, 0.01, 0.0], [-0.05, -0.01, 0.02]])
NORMALS = np.array([[-1.0, 0, 0], [1.0, 0, 0], [1.0, 0, 0]])
CENTER = np.zeros(3)


@pytest.mark.parametrize("mus", [(0.5, 0.3, 0.2), (0.2, 0.6, 0.4), (0.7, 0.7, 0.15)])
def test_exact_q_with_per_contact_mu_inside_independent_qhull_brackets(mus) -> None:
    g = Grasp.create(POINTS, NORMALS, contact_mu=mus, center=CENTER)
    r = exact_quality(g, metric="linf")
    assert r.status == "converged"
    lo = _qhull_linf(POINTS, NORMALS, mus, CENTER, 12, circumscribed=False)
    hi = _qhull_linf(POINTS, NORMALS, mus, CENTER, 12, circumscribed=True)
    assert lo > 0.0
    assert lo - 1e-9 <= r.lower <= r.upper <= hi + 1e-9
    # the bracket sits strictly between the two uniform-mu grasps' values
    q_min = exact_quality(g.with_(contact_mu=None, mu=min(mus))).q
    q_max = exact_quality(g.with_(contact_mu=None, mu=max(mus))).q
    assert q_min < r.q < q_max


@settings(max_examples=25, deadline=None)
@given(st.floats(0.05, 1.5), st.integers(2, 5), st.integers(0, 10_000))
def test_equal_per_contact_mu_is_the_uniform_grasp_bit_for_bit(mu: float, n: int, seed: int):
    rng = np.random.default_rng(seed)
    P = rng.normal(size=(n, 3)) * 0.05
    Nn = rng.normal(size=(n, 3))
    Nn /= np.linalg.norm(Nn, axis=1, keepdims=True)
    g = Grasp.create(P, Nn, mu=mu)
    h = Grasp.create(P, Nn, mu=0.1, contact_mu=np.full(n, mu))
    assert h.mu == g.mu
    np.testing.assert_array_equal(grasp_matrices(h), grasp_matrices(g))


@pytest.mark.parametrize(("mus", "closed"), [((0.9, 0.85), True), ((0.9, 0.8), False),
                                             ((0.8, 0.9), False), ((1.0, 0.6), False)])  # fmt: skip
def test_two_soft_fingers_close_iff_the_line_between_them_is_inside_both_cones(mus, closed):
    # Nguyen's condition: two soft fingers 40 deg off the line joining them are force closure
    # iff mu_i > tan(40 deg) = 0.839 at BOTH contacts
    b = np.deg2rad(40.0)
    P = np.array([[0.03, 0, 0], [-0.03, 0, 0]])
    Nn = np.array([[-np.cos(b), np.sin(b), 0], [np.cos(b), -np.sin(b), 0]])
    g = Grasp.create(P, Nn, contact_mu=mus, contact="soft", gamma=0.2, center=np.zeros(3))
    assert socp_force_closure(g).force_closure is closed
    assert (exact_quality(g).q > 0.0) is closed


def test_contact_mu_survives_the_grasp_file_and_rigid_motions() -> None:
    g = Grasp.create(POINTS, NORMALS, contact_mu=[0.5, 0.3, 0.2], center=CENTER)
    back = Grasp.from_dict(g.to_dict())
    np.testing.assert_array_equal(back.contact_mu, g.contact_mu)
    assert [c.mu for c in g.contacts] == pytest.approx([0.5, 0.3, 0.2])
    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])
    T[:3, 3] = [0.2, -0.1, 0.3]
    assert exact_quality(g.transformed(T)).q == pytest.approx(exact_quality(g).q, rel=1e-6)


@pytest.mark.parametrize("bad", [[0.5, 0.3], [0.5, 0.0, 0.2], [0.5, np.nan, 0.2]])
def test_bad_contact_mu_is_refused_by_name(bad) -> None:
    with pytest.raises(InputError, match="contact_mu"):
        Grasp.create(POINTS, NORMALS, contact_mu=bad)
