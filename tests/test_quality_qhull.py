import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armhand.core.errors import InputError
from quality.qhull import primitive_wrenches, qhull_quality
from quality.shapes import Box, Cylinder, random_force_closure_grasps
from quality.wrench_set import WrenchSet


def test_inscribed_primitives_are_support_points_outer_ones_are_outside() -> None:
    g = random_force_closure_grasps(Box(), 3, 1, np.random.default_rng(4), contact="soft")[0]
    inner = primitive_wrenches(g, 8)
    outer = primitive_wrenches(g, 8, circumscribed=True)
    assert inner.shape == (3, 16, 6)
    ws = WrenchSet(g)
    rng = np.random.default_rng(0)
    U = rng.normal(size=(500, 6))
    hc, _ = ws.contact_support(U)
    for i in range(3):
        assert np.all((U @ inner[i].T).max(axis=1) <= hc[:, i] + 1e-12)  # inside W_i
    # each circumscribed edge sticks out of the exact set in some direction
    assert np.any((U @ outer[0].T).max(axis=1) > hc[:, 0] + 1e-9)


def test_l1_values_ordered_by_m_and_variant() -> None:
    g = random_force_closure_grasps(Cylinder(), 4, 1, np.random.default_rng(5))[0]
    q8 = qhull_quality(g, 8, "l1")
    q16 = qhull_quality(g, 16, "l1")
    o8 = qhull_quality(g, 8, "l1", variant="outer")
    assert q8.q <= q16.q * (1 + 1e-9)  # the 16-gon contains the 8-gon
    assert q16.q <= o8.q
    both = qhull_quality(g, 8, "l1", variant="both")
    assert both.lower == pytest.approx(q8.q) and both.upper == pytest.approx(o8.q)
    assert q8.method == "qhull-8" and o8.method == "qhull-8-outer"


def test_not_force_closure_gives_zero() -> None:
    g = random_force_closure_grasps(Box(), 3, 1, np.random.default_rng(1))[0]
    g2 = g.with_(points=g.points[:2], normals=g.normals[:2])
    assert qhull_quality(g2, 6).q == 0.0


def test_bad_variant() -> None:
    g = random_force_closure_grasps(Box(), 3, 1, np.random.default_rng(1))[0]
    with pytest.raises(InputError, match="variant"):
        qhull_quality(g, 6, variant="middle")


def test_size_cap_raises_one_line_error() -> None:
    from armhand.core.errors import SolverError

    g = random_force_closure_grasps(Box(), 4, 1, np.random.default_rng(2), contact="soft")[0]
    with pytest.raises(SolverError, match="max_points"):
        qhull_quality(g, 8, max_points=10_000)


# Issue 10 item 3: the cost estimate used to refuse or budget a run (quality.qhull.qhull_cost_s)


@pytest.mark.parametrize("contact", ["hard", "soft"])
@pytest.mark.parametrize("n", [3, 4])
def test_point_count_is_that_of_the_polytope_built(contact: str, n: int) -> None:
    # independent count: every combination of one primitive wrench or zero per contact (L-inf),
    # the union of all primitive wrenches and the origin (L1), from the actual primitive wrenches
    import itertools

    from quality.qhull import qhull_points

    g = random_force_closure_grasps(Box(), n, 1, np.random.default_rng(n), contact=contact)[0]
    m = 3
    prims = primitive_wrenches(g, m)
    options = [[np.zeros(6), *p] for p in prims]
    combos = sum(1 for _ in itertools.product(*options))
    assert qhull_points(n, m, contact, "linf") == combos
    assert qhull_points(n, m, contact, "l1") == 1 + prims.shape[0] * prims.shape[1]


@settings(max_examples=60)
@given(
    n=st.integers(2, 7),
    m=st.integers(3, 30),
    contact=st.sampled_from(["hard", "soft"]),
    metric=st.sampled_from(["linf", "l1"]),
)
def test_cost_estimate_increases_with_m_and_contacts(
    n: int, m: int, contact: str, metric: str
) -> None:
    from quality.qhull import qhull_cost_s

    c = qhull_cost_s(n, m, contact, metric)
    assert 0 < c < qhull_cost_s(n, m + 1, contact, metric)
    assert c < qhull_cost_s(n + 1, m, contact, metric)
    assert qhull_cost_s(n, m, contact, metric, "both") == pytest.approx(2 * c)
    if metric == "linf":
        assert contact == "soft" or c < qhull_cost_s(n, m, "soft", metric)


def test_cost_estimate_is_linear_in_the_points_for_large_sums() -> None:
    # beyond the fitted range (P of about 6000 and up) every point costs at least as much as the
    # last: 5 and 6 hard contacts at m = 8 have 9^5 and 9^6 points, so 9 times the cost
    from quality.qhull import qhull_cost_s

    assert qhull_cost_s(6, 8) / qhull_cost_s(5, 8) == pytest.approx(9.0)
    assert qhull_cost_s(3, 8) / qhull_cost_s(2, 8) > 9.0  # small sums: superlinear (measured)
