"""Table 4.2's protocol (Section 4.7 steps 1-4, armhand.ik.thesis.thesis_protocol_targets):
seeded and reproducible, arms uniform within their limits, every hand configuration a
force-closure fingertip grasp by the primal SOCP (5.5) (the generator accepts by the dual
certificate), and the palm estimate (4.13)-(4.14) equal to the true palm on its targets."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import robots
from armhand.core.errors import InputError
from armhand.ik.problem import IKProblem
from armhand.ik.thesis import (
    palm_task,
    thesis_hand_configurations,
    thesis_protocol_configurations,
    thesis_protocol_targets,
)
from quality.force_closure import socp_force_closure
from quality.grasp import Grasp
from robots.configuration import Configuration


@pytest.fixture(scope="module")
def kuka():
    return robots.load("kuka_barrett")


def test_protocol_is_seeded_and_shaped_hand_by_hand(kuka):
    qs = thesis_protocol_configurations(kuka, n_hands=4, n_arms=5, seed=3)
    assert qs.shape == (20, 14)
    np.testing.assert_array_equal(qs, thesis_protocol_configurations(kuka, 4, 5, seed=3))
    assert not np.allclose(qs, thesis_protocol_configurations(kuka, 4, 5, seed=4))
    hands = qs[:, 7:].reshape(4, 5, 7)
    assert np.all(hands == hands[:, :1])  # one hand configuration per block of arms
    assert len({tuple(h) for h in hands[:, 0]}) == 4
    arms = qs[:, :7]
    assert np.all(arms >= kuka.lower[:7]) and np.all(arms <= kuka.upper[:7])
    assert np.all(qs[:, 7:] >= kuka.lower[7:]) and np.all(qs[:, 7:] <= kuka.upper[7:])
    targets = thesis_protocol_targets(kuka, 4, 5, seed=3)
    for q, t in zip(qs, targets):
        fk = kuka.forward_kinematics(q)
        np.testing.assert_allclose(t.points, fk.positions, atol=1e-12)


def test_hands_are_force_closure_grasps_in_front_of_the_palm(kuka):
    for h in thesis_hand_configurations(kuka, 12, seed=0):
        q = np.concatenate([kuka.q_home[:7], h])
        fk = kuka.forward_kinematics(q)
        local = (fk.positions - fk.palm[:3, 3]) @ fk.palm[:3, :3]
        assert np.all(local[:, 2] > 0)
        g = Grasp(fk.positions, fk.normals, mu=0.5, contact="hard")
        assert socp_force_closure(g).force_closure


def test_palm_estimate_is_exact_on_the_protocol_targets(kuka):
    """The premise of the Thumb-Reaching phase (Section 4.4.1) holds on these grasps: the
    desired palm estimated from the contacts is the palm of the configuration that made them."""
    qs = thesis_protocol_configurations(kuka, 12, 1, seed=0)
    for q, t in zip(qs, thesis_protocol_targets(kuka, 12, 1, seed=0)):
        problem = IKProblem(robot=kuka, targets=t, q0=kuka.q_home.copy())
        task = palm_task(problem, Configuration(kuka, kuka.q_home))
        assert task is not None
        R = kuka.forward_kinematics(q).palm[:3, :3]
        assert np.linalg.norm(scipy.linalg.logm(task.target.T @ R)) < 1e-6


def test_protocol_rejects_bad_input(kuka):
    with pytest.raises(InputError, match="n_hands"):
        thesis_hand_configurations(kuka, 0)
    with pytest.raises(InputError, match="n_arms"):
        thesis_protocol_configurations(kuka, 2, 0)
    with pytest.raises(InputError, match="kuka_barrett"):
        thesis_hand_configurations(robots.load("panda_allegro"), 2)
