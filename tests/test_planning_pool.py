"""Batches of candidates on a process pool (planning.pool, ``plan_ours(workers=...)``).

The invariant: a pool changes where the thumb contacts are judged, never the plan. The apple at
(0.55, 0.15) succeeds only after several thumbs fail (20 solves), so its batches of two hold
thumbs judged after the winner whose tallies must be dropped; the far can fails on every
thumb. Both are compared field by field with the plan judged in this process.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from armhand.core.errors import InputError
from armhand.core.objects.catalogue import builtin_object
from armhand.core.validation import as_count
from planning.planner import PlannerSettings, plan_grasp, plan_ours


def _same(a, b) -> None:  # type: ignore[no-untyped-def]
    assert a.success == b.success
    assert a.status == b.status
    assert a.reason == b.reason
    assert a.rejections == b.rejections
    assert a.candidates == b.candidates
    assert a.iterations == b.iterations
    if a.success:
        np.testing.assert_array_equal(a.q, b.q)
        np.testing.assert_array_equal(a.grasp.points, b.grasp.points)
        np.testing.assert_array_equal(a.grasp.normals, b.grasp.normals)
        assert a.q_unscaled == b.q_unscaled


def test_a_pool_gives_the_plan_of_one_process(kb) -> None:  # type: ignore[no-untyped-def]
    apple = builtin_object("apple").placed(0.55, 0.15, 0.0)
    one = plan_ours(kb, apple, seed=0, time_budget_s=60.0, approach=False)
    two = plan_ours(kb, apple, seed=0, time_budget_s=60.0, approach=False, workers=2)
    assert one.success and one.iterations > 2  # several thumbs judged: batches matter
    _same(one, two)


def test_a_pool_gives_the_failure_of_one_process(kb) -> None:  # type: ignore[no-untyped-def]
    far = builtin_object("can").placed(1.6, 0.0, 0.0)
    s = PlannerSettings(thumbs=4)
    one = plan_ours(kb, far, time_budget_s=60.0, approach=False, settings=s)
    three = plan_ours(kb, far, time_budget_s=60.0, approach=False, settings=s, workers=3)
    assert not one.success and one.rejections.get("thumb_unreachable", 0) >= 1
    _same(one, three)


def test_workers_are_checked(kb) -> None:  # type: ignore[no-untyped-def]
    can = builtin_object("can").placed(0.6, 0.0, 0.0)
    for bad in (0, -2, 1.5, True, "two"):
        with pytest.raises(InputError, match="workers"):
            plan_ours(kb, can, workers=bad)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="workers.*ours"):
        plan_grasp(kb, can, method="thesis", workers=2)


def test_as_count() -> None:
    assert as_count("n", 3) == 3 and as_count("n", " 4 ") == 4 and as_count("n", np.int64(2)) == 2
    for bad in (0, -1, 2.0, "2.5", "", None, False):
        with pytest.raises(InputError, match="^n: expected a positive integer"):
            as_count("n", bad)


def test_an_object_pickles_without_its_derived_data() -> None:
    can = builtin_object("can").placed(0.6, 0.1, 0.3)
    can.area  # fill the cache  # noqa: B018
    assert can._cache
    copy = pickle.loads(pickle.dumps(can))
    assert copy._cache == {}
    np.testing.assert_array_equal(copy.points, can.points)
    np.testing.assert_array_equal(copy.faces, can.faces)
    np.testing.assert_array_equal(copy.object_in_base, can.object_in_base)
    assert copy.area == pytest.approx(can.area, rel=1e-12)
