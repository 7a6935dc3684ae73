"""The thesis' planner (Alg. 5.1-5.5, planning.thesis) and its brute-force baseline (Alg. 5.6,
planning.brute_force): results checked against closed forms (a sphere's surface and normals,
sphere-sphere distances of the fingertip pads), an independent forward kinematics, (5.3) by
hand, the rejection tallies' bookkeeping, caps and bad input."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from armhand.core.errors import InputError
from armhand.core.objects import Box, Sphere
from planning.brute_force import plan_brute_force
from planning.final_check import check_configuration
from planning.qualification import EPS_O_Q, EPS_P_Q, T_Q
from planning.thesis import ThesisSettings, plan_thesis
from robots.kuka_barrett import FINGERTIP_RADIUS

R_SPHERE = 0.05
CENTRE = np.array([0.6, 0.0, R_SPHERE])


@pytest.fixture(scope="module")
def kuka():
    return robots.load("kuka_barrett")


@pytest.fixture(scope="module")
def sphere_plan(kuka):
    obj = Sphere(R_SPHERE).placed(0.6, 0.0)
    return obj, plan_thesis(kuka, obj, time_budget_s=60)


def _fk_errors(robot, q, points, normals):
    fk = robot.forward_kinematics(q)
    pos = np.linalg.norm(fk.positions - points, axis=1)
    cos = np.sum(fk.normals * normals, axis=1) / np.linalg.norm(fk.normals, axis=1)
    return pos, np.arccos(np.clip(cos, -1, 1))


def test_thesis_plan_on_a_sphere_is_consistent(kuka, sphere_plan):
    """The grasp lies on the sphere with inward normals (closed form); the errors are the
    forward kinematics' at q; Q_scaled is (5.3) by hand; success means accepted by (5.3) and
    within 5 mm / 5 deg."""
    _, res = sphere_plan
    assert res.method == "thesis" and res.grasp is not None and res.q is not None
    P, N = res.grasp.points, res.grasp.normals
    np.testing.assert_allclose(np.linalg.norm(P - CENTRE, axis=1), R_SPHERE, atol=1e-9)
    np.testing.assert_allclose(N, (CENTRE - P) / R_SPHERE, atol=1e-9)
    pos, ang = _fk_errors(kuka, res.q, P, N)
    np.testing.assert_allclose(res.position_errors_m, pos, atol=1e-9)
    np.testing.assert_allclose(res.normal_errors_rad, ang, atol=1e-6)
    w = np.mean((1 - pos / 0.020) + (1 - ang / np.deg2rad(26.5))) / 2
    assert res.q_scaled == pytest.approx(w * res.q_unscaled, rel=1e-6, abs=1e-12)
    assert (EPS_P_Q, EPS_O_Q) == (0.020, pytest.approx(np.deg2rad(26.5)))
    precise = bool(np.all(pos <= 0.005) and np.all(ang <= np.deg2rad(5.0) + 1e-9))
    assert res.success == (res.q_scaled >= T_Q and precise)
    if res.success:
        assert res.status == "converged" and not res.reason
    else:
        assert res.status in ("local_minimum", "infeasible", "max_time") and res.reason
    assert res.phases["contact_analysis"] >= 0 and "thumb_reaching" in res.phases
    assert res.iterations >= 2 and res.time_s > 0


def test_thesis_acceptance_counts_as_success_without_the_tolerance(kuka, sphere_plan):
    """require_tolerance=False is the thesis' own success (Q_scaled >= t_Q); the same seed
    gives the same plan."""
    obj, first = sphere_plan
    res = plan_thesis(kuka, obj, time_budget_s=60, settings=ThesisSettings(require_tolerance=False))
    assert res.success == (res.q_scaled is not None and res.q_scaled >= T_Q)
    np.testing.assert_array_equal(res.q, first.q)
    np.testing.assert_array_equal(res.grasp.points, first.grasp.points)


def test_final_check_matches_the_pads_closed_form(kuka, sphere_plan):
    """The pads are spheres of radius r centred r behind each tip along its normal: their
    distance to the sphere (coal's exact sphere) is |centre - C| - r - R."""
    obj, res = sphere_plan
    md, free = check_configuration(kuka, res.q, obj)
    assert md == pytest.approx(res.min_distances)
    fk = kuka.forward_kinematics(res.q)
    centres = fk.positions - FINGERTIP_RADIUS * fk.normals
    closed = np.linalg.norm(centres - CENTRE, axis=1) - FINGERTIP_RADIUS - R_SPHERE
    assert md["pads"] == pytest.approx(float(closed.min()), abs=1e-6)
    assert free == (md["pads"] >= -1e-3 and md["object"] > 0 and md["table"] >= 0
                    and md["self"] > 0)  # fmt: skip


def test_unreachable_placement_fails_with_a_reason(kuka):
    """Out of reach (3 m away): every thumb contact is rejected by Thumb Reaching."""
    res = plan_thesis(kuka, Sphere(0.03).placed(3.0, 0.0), time_budget_s=60)
    assert not res.success and res.status == "infeasible" and "thumb contacts" in res.reason
    assert res.rejections == {"thumb_reaching": res.candidates["contacts"]}
    assert res.grasp is None and res.q is None


def test_time_caps_end_both_planners(kuka):
    obj = Box(0.03, 0.05, 0.08).placed(0.6, 0.0)
    res = plan_thesis(kuka, obj, time_budget_s=1e-3)
    assert not res.success and res.status == "max_time" and "time cap" in res.reason
    res = plan_brute_force(kuka, obj, time_budget_s=1e-3)
    assert not res.success and res.status == "max_time" and "time cap" in res.reason


@pytest.mark.slow
def test_brute_force_tallies_add_up(kuka):
    """Alg. 5.6 for 4 s on a box: every examined triple is rejected by exactly one step (or
    accepted), the counts chain (force closure -> Q >= t_Q -> IK), and the best IK's Q_scaled
    is (5.3) of its forward-kinematics errors."""
    res = plan_brute_force(kuka, Box(0.03, 0.05, 0.08).placed(0.6, 0.0), time_budget_s=4.0)
    c, r = res.candidates, res.rejections
    n = c["contacts"]
    assert c["triples"] == n * (n - 1) * (n - 2)
    assert c["examined"] == r.get("force_closure", 0) + c["force_closure"]
    assert c["force_closure"] == r.get("q_threshold", 0) + c["q_above_threshold"]
    assert c["q_above_threshold"] == c["ik_solves"] == res.iterations
    accepted = res.q_scaled is not None and res.q_scaled >= T_Q
    assert c["ik_solves"] == r.get("scaled_quality", 0) + int(accepted)
    if res.q is not None:
        pos, ang = _fk_errors(kuka, res.q, res.grasp.points, res.grasp.normals)
        w = np.mean((1 - pos / 0.020) + (1 - ang / np.deg2rad(26.5))) / 2
        assert res.q_scaled == pytest.approx(w * res.q_unscaled, rel=1e-6, abs=1e-12)


def test_other_robots_are_refused():
    pa = robots.load("panda_allegro")
    obj = Sphere(0.05).placed(0.6, 0.0)
    with pytest.raises(InputError, match="kuka_barrett"):
        plan_thesis(pa, obj)
    with pytest.raises(InputError, match="kuka_barrett"):
        plan_brute_force(pa, obj)
