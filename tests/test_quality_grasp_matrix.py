import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from quality.grasp import Grasp
from quality.grasp_matrix import contact_grasp_matrix, grasp_matrices, grasp_matrix


def _grasp(seed: int, contact: str) -> Grasp:
    rng = np.random.default_rng(seed)
    n = rng.normal(size=(4, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return Grasp.create(rng.normal(size=(4, 3)) * 0.1, n, 0.4, 0.2, contact, rng.normal(size=3))


@given(st.integers(0, 10_000))
def test_wrench_is_force_and_moment_about_center(seed: int) -> None:
    g = _grasp(seed, "soft")
    rng = np.random.default_rng(seed + 1)
    Gs = grasp_matrices(g)
    for i in range(g.n_contacts):
        f_local = rng.normal(size=4)
        w = Gs[i] @ f_local
        force = g.frames[i] @ f_local[:3]  # world force from the contact-frame components
        moment = np.cross(g.points[i] - g.c, force) + f_local[3] * g.normals[i]
        np.testing.assert_allclose(w, np.concatenate([force, moment]), atol=1e-12)


def test_hard_is_soft_without_torsion_column_and_matches_per_contact_form() -> None:
    gs, gh = _grasp(3, "soft"), _grasp(3, "hard")
    Gs, Gh = grasp_matrices(gs), grasp_matrices(gh)
    np.testing.assert_allclose(Gs[:, :, :3], Gh)
    for i in range(4):
        Gi = contact_grasp_matrix(gs.points[i], gs.normals[i], gs.c, "soft")
        np.testing.assert_allclose(Gi, Gs[i], atol=1e-12)
    assert grasp_matrix(gh).shape == (6, 12)
    assert grasp_matrix(gs).shape == (6, 16)
