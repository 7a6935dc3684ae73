import numpy as np
import pytest

from armhand.core.errors import InputError
from quality.batch import batch_quality
from quality.exact import exact_quality
from quality.shapes import Box, random_grasp


def test_pool_keeps_input_order_and_values() -> None:
    rng = np.random.default_rng(3)
    grasps = [random_grasp(Box(), n, rng, contact="soft") for n in (3, 4, 2, 5, 3, 4)]
    pooled = batch_quality(grasps, "exact", workers=2)
    assert len(pooled) == len(grasps)
    for g, r in zip(grasps, pooled):
        assert r.lower == pytest.approx(exact_quality(g).lower, rel=1e-12, abs=1e-15)
    assert pooled[2].q == 0.0  # the two-contact grasp, in its place
    q = batch_quality(grasps[:2], "qhull", metric="l1", workers=0, m=6)
    assert [r.method for r in q] == ["qhull-6", "qhull-6"]


def test_unknown_method() -> None:
    with pytest.raises(InputError, match="method"):
        batch_quality([], "magic")
