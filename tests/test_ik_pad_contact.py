"""Rolling pad contacts (armhand.ik.contact, armhand.ik.tasks.pad, solve_ik(pad_cone=...)).

Independent references: the pad geometry rebuilt here from forward kinematics alone (a sphere of
radius r centred r behind the tip point along the tip normal), central differences for the
tasks' Jacobians, rigid frame changes for the errors, and targets built from a known
configuration (so a solution exists) that point contacts cannot reach.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robots
from armhand.core.differences import central_jacobian
from armhand.core.errors import InputError
from armhand.core.frames import random_rotation, rotation_about
from armhand.ik.contact import PAD_CONE, PadContact
from armhand.ik.solve import solve_ik
from armhand.ik.targets import GraspTarget
from armhand.ik.tasks import PadCentreTask, PadConeTask
from robots.configuration import Configuration

H = 1e-6


def _fd(task, robot, q):  # type: ignore[no-untyped-def]
    return central_jacobian(lambda y: task.error(Configuration(robot, y)), q, H)


def _pad_targets(robot, q, rng, max_deg):  # type: ignore[no-untyped-def]
    """Contacts that the pads at ``q`` touch exactly: each push direction the tip normal turned
    by up to ``max_deg`` about a random axis, the point where the pad sphere has it as normal."""
    fk = robot.forward_kinematics(q)
    P, N = fk.positions, fk.normals
    r = np.array([f.pad_radius for f in robot.fingers])
    U = []
    for n in N:
        axis = np.cross(n, rng.normal(size=3))
        U.append(
            rotation_about(axis / np.linalg.norm(axis), np.radians(rng.uniform(0, max_deg))) @ n
        )
    U = np.array(U)
    return GraspTarget(P - r[:, None] * N + r[:, None] * U, U / np.linalg.norm(U, axis=1)[:, None])


def test_robots_carry_their_pad_radii() -> None:
    for name, r in (("kuka_barrett", 0.010), ("panda_allegro", 0.012)):
        assert [f.pad_radius for f in robots.load(name).fingers] == pytest.approx([r] * len(
            robots.load(name).fingers))  # fmt: skip


@settings(max_examples=5, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_pad_task_jacobians_are_the_derivatives_of_their_errors(kb, seed) -> None:  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    q = kb.lower + rng.uniform(0.1, 0.9, kb.nq) * (kb.upper - kb.lower)
    c = Configuration(kb, q)
    for i in range(3):
        centre = c.positions[i] + rng.normal(scale=0.05, size=3)
        task = PadCentreTask(i, centre, 0.01)
        np.testing.assert_allclose(task.error(c), c.positions[i] - 0.01 * c.normals[i] - centre)
        np.testing.assert_allclose(task.jacobian(c), _fd(task, kb, q), atol=2e-6, rtol=1e-5)
        # a push direction 50 degrees off the tip normal: the cone row is active (20 deg out)
        axis = np.cross(c.normals[i], rng.normal(size=3))
        u = rotation_about(axis / np.linalg.norm(axis), np.radians(50.0)) @ c.normals[i]
        cone = PadConeTask(i, u / np.linalg.norm(u), np.radians(30.0))
        assert cone.error(c)[0] == pytest.approx(np.radians(20.0), abs=1e-9)
        np.testing.assert_allclose(cone.jacobian(c), _fd(cone, kb, q), atol=2e-6, rtol=1e-5)
        A, b = cone.rows(c)
        np.testing.assert_allclose(A, cone.jacobian(c))
        np.testing.assert_allclose(b, -cone.error(c))


def test_the_cone_row_is_free_inside_the_cone(kb) -> None:  # type: ignore[no-untyped-def]
    c = Configuration(kb, kb.q_home)
    n = c.normals[1]
    u = rotation_about(np.cross(n, [0.0, 0.0, 1.0]), np.radians(10.0)) @ n
    task = PadConeTask(1, u / np.linalg.norm(u), np.radians(30.0))
    A, b = task.rows(c)
    assert A.shape == (1, kb.nq) and not A.any() and not b.any()


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_pad_errors_are_frame_invariant_and_zero_on_an_exact_touch(kb, seed) -> None:  # type: ignore[no-untyped-def]
    """A rigid motion of tips and targets together changes no error; a pad built to touch its
    contact has zero position error and its true angle, ``max(angle - cone, 0)`` beyond it."""
    rng = np.random.default_rng(seed)
    pad = PadContact.of(kb, PAD_CONE)
    q = kb.random_configuration(rng)
    targets = _pad_targets(kb, q, rng, 60.0)
    fk = kb.forward_kinematics(q)
    pos, excess, ang = pad.errors(targets, fk.positions, fk.normals)
    assert np.all(pos < 1e-12)
    cos = np.sum(fk.normals * targets.normals, axis=1)
    np.testing.assert_allclose(ang, np.arccos(np.clip(cos, -1, 1)), atol=1e-7)
    np.testing.assert_allclose(excess, np.maximum(ang - PAD_CONE, 0.0), atol=1e-7)
    R, t = random_rotation(rng), rng.normal(size=3)
    moved = GraspTarget(targets.points @ R.T + t, targets.normals @ R.T)
    out = pad.errors(moved, fk.positions @ R.T + t, fk.normals @ R.T)
    for a, b in zip(out, (pos, excess, ang)):
        np.testing.assert_allclose(a, b, atol=1e-9)


@pytest.mark.slow
def test_pad_contacts_reach_what_point_contacts_cannot(kb) -> None:  # type: ignore[no-untyped-def]
    """Targets that the pads of a random configuration touch with push directions up to 25 deg
    off the tip normals (so a solution exists): the qp IK with 30 deg pad cones reaches most of
    them, every success confirmed by forward kinematics (the pad sphere's point along the push
    direction within 5 mm of the contact, the tip normal within 30 + 5 deg), where point
    contacts (which ask for the normals themselves) reach few."""
    rng = np.random.default_rng(1)
    r = np.array([f.pad_radius for f in kb.fingers])
    pad_ok = point_ok = 0
    for _ in range(20):
        targets = _pad_targets(kb, kb.random_configuration(rng), rng, 25.0)
        res = solve_ik(kb, targets, pad_cone=np.radians(30.0), tol_normal=np.radians(5.0))
        assert res.pad_cone_rad == pytest.approx(np.radians(30.0))
        if res.success:
            pad_ok += 1
            fk = kb.forward_kinematics(res.q)
            touch = fk.positions - r[:, None] * fk.normals + r[:, None] * targets.normals
            assert np.all(np.linalg.norm(touch - targets.points, axis=1) <= 0.005 + 1e-9)
            cos = np.sum(fk.normals * targets.normals, axis=1)
            assert np.all(np.degrees(np.arccos(np.clip(cos, -1, 1))) <= 35.0 + 1e-6)
            assert kb.within_limits(res.q)
        point_ok += solve_ik(kb, targets, tol_normal=np.radians(5.0)).success
    assert pad_ok >= 15, pad_ok  # measured 17 of 20 (seed 1); point contacts 1
    assert point_ok <= pad_ok - 8, (point_ok, pad_ok)


def test_bad_pad_cones_name_the_field(kb) -> None:  # type: ignore[no-untyped-def]
    t = GraspTarget.from_configuration(kb, kb.q_home)
    for bad in (-0.1, np.pi / 2, float("nan"), "wide"):
        with pytest.raises(InputError, match="pad_cone"):
            solve_ik(kb, t, pad_cone=bad)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="pad_cone"):
        solve_ik(kb, t, method="tfcc", pad_cone=0.3)
