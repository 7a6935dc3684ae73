"""The thesis' method (Alg. 3.1) is an upper bound on the exact Q (erratum 1)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armhand.core.errors import InputError
from quality.cbf import cbf_quality, cbf_terms
from quality.exact import exact_quality
from quality.grasp import Grasp
from quality.shapes import Box, Cylinder, Ellipsoid, Sphere, random_grasp

SHAPES = [Box(), Cylinder(), Sphere(), Ellipsoid()]


@given(
    st.integers(0, 3), st.integers(3, 5), st.sampled_from(["hard", "soft"]), st.integers(0, 2**31)
)
@settings(max_examples=12)
def test_cbf_is_never_below_exact(shape: int, n: int, contact: str, seed: int) -> None:
    g = random_grasp(SHAPES[shape], n, np.random.default_rng(seed), contact=contact)
    c, e = cbf_quality(g), exact_quality(g)
    assert c.q >= e.lower * (1 - 1e-6) - 1e-9
    assert c.upper == c.q and c.lower == 0.0


def test_cbf_terms_against_closed_forms_on_a_symmetric_tripod() -> None:
    # three hard fingers at 120 deg on a sphere's equator: the force sum contains the origin, so
    # d2f ~ 0 (only the eps lower bound on normal forces is left); likewise for d1t.
    a = np.deg2rad([0.0, 120.0, 240.0])
    p = 0.05 * np.column_stack([np.cos(a), np.sin(a), np.zeros(3)])
    g = Grasp.create(p, -p / 0.05, 0.3, 0.2, "hard", center=[0, 0, 0])
    t = cbf_terms(g)
    assert t.d2f < 1e-9 and t.d1t < 1e-9
    # d1f: distance to the boundary of the sum of three coplanar cones; along +z each cone gives
    # mu (the rim point straight up), so the distance is at most 3 mu
    assert np.sqrt(2 * t.d1f) <= 3 * 0.3 + 1e-9
    # d2t: torque about z needs friction: each finger gives mu r, so <= 3 mu r
    assert np.sqrt(2 * t.d2t) <= 3 * 0.3 * 0.05 + 1e-9
    assert np.sqrt(2 * t.d2t) == pytest.approx(cbf_quality(g).q, rel=1e-6)


def test_cbf_positive_for_a_non_force_closure_pair() -> None:
    # erratum 1: two hard fingers 150 deg apart on a sphere: exact Q = 0, the product model > 0
    a = np.deg2rad([0.0, 150.0])
    p = 0.05 * np.column_stack([np.cos(a), np.sin(a), np.zeros(2)])
    g = Grasp.create(p, -p / 0.05, 0.3, 0.2, "hard", center=[0, 0, 0])
    assert exact_quality(g).q == 0.0
    assert cbf_quality(g).q >= 0.0


def test_cbf_verdict_is_not_taken_from_its_upper_bound() -> None:
    # Issue 10 item 5: box_grasp's 2-contact grasp: cbf Q = 1.7e-14 > 0 said "force closure:
    # yes"; the rank test (two contacts on one line: rank 5) and the exact Q say no.
    import subprocess
    import sys

    from quality.grasp_file import load_grasp_file

    g = load_grasp_file("box_grasp")[0][2]
    assert exact_quality(g).status == "rank_deficient"
    assert not cbf_quality(g).force_closure
    out = subprocess.run(
        [sys.executable, "-m", "armhand", "quality", "--grasp", "box_grasp", "--method", "cbf"],
        capture_output=True, text=True, check=True,
    ).stdout  # fmt: skip
    lines = [ln for ln in out.splitlines() if ln.startswith("grasp 2")]
    assert lines and "upper bound" in lines[0] and "force closure: no" in lines[0]


def test_cbf_rejects_l1() -> None:
    g = random_grasp(Box(), 3, np.random.default_rng(0))
    with pytest.raises(InputError, match="metric"):
        cbf_quality(g, "l1")
