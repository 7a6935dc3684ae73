import numpy as np
import pytest

from quality.force_closure import (
    is_force_closure,
    rank_test,
    separating_direction,
    socp_force_closure,
)
from quality.grasp import Grasp
from quality.shapes import Box, Cylinder, Sphere, random_grasp
from quality.wrench_set import WrenchSet


def _tripod(mu: float = 0.3, contact: str = "hard") -> Grasp:
    a = np.deg2rad([0.0, 120.0, 240.0])
    p = 0.05 * np.column_stack([np.cos(a), np.sin(a), np.zeros(3)])
    return Grasp.create(p, -p / 0.05, mu=mu, contact=contact, center=np.zeros(3))


def test_tripod_on_sphere_is_force_closure() -> None:
    g = _tripod()
    assert rank_test(g)
    assert socp_force_closure(g).force_closure
    assert separating_direction(g) is None
    assert is_force_closure(g)


def test_internal_forces_of_socp_are_feasible() -> None:
    r = socp_force_closure(_tripod(contact="soft"))
    assert r.force_closure and r.forces is not None
    f = r.forces
    assert np.all(f[:, 2] >= 1e-3 - 1e-7)
    assert np.all(np.hypot(f[:, 0], f[:, 1]) <= 0.3 * f[:, 2] + 1e-7)


def test_two_hard_fingers_are_never_force_closure() -> None:
    rng = np.random.default_rng(0)
    for shape in (Sphere(), Box(), Cylinder()):
        for _ in range(5):
            g = random_grasp(shape, 2, rng, mu=0.8)
            u = separating_direction(g)
            assert u is not None
            assert WrenchSet(g).value(u[None])[0] <= 1e-7


def test_separating_direction_certifies_zero_support() -> None:
    # three parallel pushes along +-y on a box: no contact can make a negative moment about x
    p = [[0.013, 0.03, 0.029], [-0.011, -0.03, -0.025], [0.001, 0.03, 0.044]]
    n = [[0, -1.0, 0], [0, 1.0, 0], [0, -1.0, 0]]
    g = Grasp.create(p, n, mu=0.3, center=[0, 0, 0])
    u = separating_direction(g)
    assert u is not None
    hs, _ = WrenchSet(g).contact_support(u[None])
    assert np.all(hs <= 1e-7)
    assert not socp_force_closure(g).force_closure


def test_rank_deficient_grasp() -> None:
    p = [[0.05, 0, 0], [-0.05, 0, 0], [0.0, 0, 0.0]]  # third contact at the centre
    n = [[-1.0, 0, 0], [1.0, 0, 0], [-1.0, 0, 0]]
    g = Grasp.create(p, n, mu=0.3, center=[0, 0, 0])
    assert not rank_test(g)
    assert socp_force_closure(g).status == "rank_deficient"


@pytest.mark.parametrize("contact", ["hard", "soft"])
def test_primal_socp_and_dual_certificate_agree(contact: str) -> None:
    """(5.5) (a primal with thresholds) and the dual separation SOCP are independent."""
    rng = np.random.default_rng(11)
    agree = 0
    total = 0
    for shape in (Box(), Sphere(), Cylinder()):
        for _ in range(15):
            g = random_grasp(shape, 3, rng, mu=0.3, gamma=0.2, contact=contact)
            primal = socp_force_closure(g).force_closure
            dual = separating_direction(g) is None and rank_test(g)
            total += 1
            agree += primal == dual
    # (5.5) accepts boundary cases (internal forces on the cone surface) the dual rejects: rare
    assert agree >= total - 2
