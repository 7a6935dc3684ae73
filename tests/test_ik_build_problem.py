"""armhand.ik.build_problem: every hierarchy level's QP of one IK step as a
``qpsolvers.Problem``; solved by an independent solver (Clarabel through qpsolvers, at tight
tolerances) level by level, they give the hierarchy's own step."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

import robots
from armhand.ik import GraspTarget, LevelQP, build_problem
from armhand.ik.thumb_first import _first_step, _levels
from robots.environment import Environment, Table

# qpsolvers hands Clarabel sparse copies of the dense matrices (a performance note, not an error)
pytestmark = pytest.mark.filterwarnings("ignore::qpsolvers.warnings.SparseConversionWarning")

TIGHT = {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12}


@pytest.fixture(scope="module")
def kuka():
    return robots.load("kuka_barrett")


def _solved_elsewhere(levels: list[LevelQP]) -> list[np.ndarray]:
    """Each level's step ``x_k`` from Clarabel's answer to its QP."""
    out = []
    for lv in levels:
        sol = qpsolvers.solve_problem(lv.problem, solver="clarabel", **TIGHT)
        assert sol.found, f"level {lv.level}"
        out.append(lv.x(sol.x))
    return out


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_the_step_s_qps_solved_by_clarabel_give_the_hierarchy_s_step(kuka, seed):
    rng = np.random.default_rng(seed)
    target = GraspTarget.from_configuration(kuka, kuka.random_configuration(rng))
    q = kuka.random_configuration(rng)
    levels = build_problem(kuka, target, q)
    assert [lv.level for lv in levels] == list(range(len(levels))) and len(levels) >= 3
    assert all(isinstance(lv.problem, qpsolvers.Problem) for lv in levels)
    assert levels[0].problem.P.shape == (kuka.model.nv, kuka.model.nv)
    xs = _solved_elsewhere(levels)
    for k in range(len(levels) - 1):  # each level posed at the one above's own solution
        np.testing.assert_allclose(xs[k], levels[k + 1].x0, atol=1e-6, err_msg=f"level {k}")
    stepper, c, tasks, radius = _first_step(kuka, target, q, None, None)
    own, _ = stepper.direction(c, tasks, radius)
    np.testing.assert_allclose(xs[-1], own, atol=1e-6)


def test_with_a_table_the_distance_rows_are_in_the_qps(kuka):
    q = kuka.q_home
    env = Environment(Table(height=0.05))  # an arm link 3.5 cm above it at q_home
    rng = np.random.default_rng(5)
    target = GraspTarget.from_configuration(kuka, kuka.random_configuration(rng))
    stepper, c, tasks, radius = _first_step(kuka, target, q, env, None)
    rows = stepper.active_rows(c)
    assert rows is not None  # the table is within reach of a row
    levels = build_problem(kuka, target, q, environment=env)
    assert levels[0].problem.G is not None  # the distance rows, as G y <= h
    xs = _solved_elsewhere(levels)
    A, b, starts, lower, upper = stepper.stack(c, tasks, radius)
    own = stepper.hierarchy.solve(_levels(A, b, starts), lower, upper, *rows).x
    np.testing.assert_allclose(xs[-1], own, atol=1e-6)


def test_a_bad_target_is_refused(kuka):
    from armhand.core.errors import InputError

    with pytest.raises(InputError, match="targets.points"):
        build_problem(kuka, {"points": [[0, 0, 0]], "normals": [[0, 0, 1]]})
