import numpy as np
import pytest

from armhand.errors import InputError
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
    from armhand.errors import SolverError

    g = random_force_closure_grasps(Box(), 4, 1, np.random.default_rng(2), contact="soft")[0]
    with pytest.raises(SolverError, match="max_points"):
        qhull_quality(g, 8, max_points=10_000)
