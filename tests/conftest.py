"""Shared test fixtures: the real data in ../shared (skipped when absent), hypothesis profiles."""

from __future__ import annotations

import os
from pathlib import Path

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


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """Path to ``../shared/data``; the test is skipped when it is absent (a user's clone)."""
    if not DATA.is_dir():
        pytest.skip("../shared/data is absent (only the project's own fixtures run)")
    return DATA
