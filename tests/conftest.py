"""Shared test fixtures: the real data in ../shared (skipped when absent), hypothesis profiles."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, settings

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("ARMHAND_SHARED", ROOT.parent / "shared"))
DATA = SHARED / "data"

settings.register_profile(
    "default", deadline=None, max_examples=30, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "thorough", deadline=None, max_examples=300, suppress_health_check=[HealthCheck.too_slow]
)
# CI runs a fixed set of examples (derandomized) so that a submission's result is reproducible;
# local runs draw new examples each time (set HYPOTHESIS_PROFILE=thorough for more).
settings.register_profile(
    "ci",
    deadline=None,
    max_examples=30,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(
    os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "default")
)


def pytest_collection_modifyitems(config: Any, items: list[Any]) -> None:
    """The notebooks (nbmake) and the browser checks belong to the slow lane: the fast lane,
    ``python -m pytest -m "not slow"``, leaves them out; ``python -m pytest`` runs all."""
    for item in items:
        if str(item.path).endswith(".ipynb") or item.get_closest_marker("browser"):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """Path to ``../shared/data``; the test is skipped when it is absent (a user's clone)."""
    if not DATA.is_dir():
        pytest.skip("../shared/data is absent (only the project's own fixtures run)")
    return DATA


@pytest.fixture(scope="session")
def kb() -> Any:
    """The KUKA-Barrett (``robots.load("kuka_barrett")``), shared by the tests that use it."""
    import robots

    return robots.load("kuka_barrett")


@pytest.fixture(scope="session")
def box_grasp(kb: Any) -> tuple[Any, Any]:
    """Our planner's grasp of the built-in box at (0.6, 0) by the KUKA-Barrett, ``(box, q)``:
    the thumb on the +y face, fingers 2 and 3 on the -y face (the fingers along the box's axis,
    ``hand_row=False``), the pads' cone the default. Shared by the verdict's and the closing's
    tests (closed forms on the box's faces)."""
    import numpy as np

    from armhand.core.objects.catalogue import builtin_object
    from armhand.ik.contact import PAD_CONE
    from planning.planner import PlannerSettings, plan_ours

    box = builtin_object("box").placed(0.6, 0.0)
    plan = plan_ours(kb, box, approach=False, settings=PlannerSettings(hand_row=False))
    assert plan.success and plan.pad_cone_rad == PAD_CONE
    assert plan.grasp is not None and plan.grasp.normals[0][1] < -0.99  # pushing -y from +y
    return box, np.asarray(plan.q)
