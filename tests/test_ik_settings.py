"""``solve_ik(robot, target, settings=IKSettings(...))``: the same solve as the keywords, and
the one home of their defaults."""

from __future__ import annotations

import inspect
from dataclasses import fields, replace

import numpy as np
import pytest

from armhand.core.errors import InputError
from armhand.ik import IKSettings, solve_ik
from armhand.ik.targets import GraspTarget


def _target(kb) -> GraspTarget:  # type: ignore[no-untyped-def]
    q = kb.q_home.copy()
    q[1] += 0.3
    fk = kb.forward_kinematics(q)
    return GraspTarget(fk.positions, fk.normals)


def test_the_settings_are_the_keywords_defaults() -> None:
    params = inspect.signature(solve_ik).parameters
    for f in fields(IKSettings):
        assert params[f.name].default == getattr(IKSettings(), f.name), f.name


def test_settings_give_the_same_solve_as_keywords_bit_for_bit(kb) -> None:  # type: ignore[no-untyped-def]
    t = _target(kb)
    s = replace(IKSettings(), tol_position=0.003, max_restarts=2, seed=4)
    a = solve_ik(kb, t, settings=s)
    b = solve_ik(kb, t, tol_position=0.003, max_restarts=2, seed=4)
    assert a.success and b.success and np.array_equal(a.q, b.q)
    assert a.iterations == b.iterations and a.status == b.status


def test_settings_and_keywords_together_are_refused(kb) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InputError, match="settings: .*also given: tol_position"):
        solve_ik(kb, _target(kb), tol_position=0.003, settings=IKSettings())
    with pytest.raises(InputError, match="tol_position"):  # the settings are checked as keywords
        solve_ik(kb, _target(kb), settings=IKSettings(tol_position=-1.0))
