"""The closed-form support function against brute force over sampled contact forces."""

import numpy as np
import pytest

from quality.contact import in_friction_cone
from quality.grasp_matrix import grasp_matrices
from quality.shapes import Box, Ellipsoid, random_grasp
from quality.wrench_set import WrenchSet


def _forces_in_cone(
    rng: np.random.Generator, n: int, mu: float, gamma: float, k: int
) -> np.ndarray:
    fn = rng.uniform(0, 1, size=n)
    fn[: n // 4] = 1.0  # many on the top disc, where the maxima are
    ang = rng.uniform(0, 2 * np.pi, size=n)
    rad = mu * fn * np.sqrt(rng.uniform(0, 1, size=n))
    rad[: n // 2] = mu * fn[: n // 2]  # and on the rim
    cols = [rad * np.cos(ang), rad * np.sin(ang), fn]
    if k == 4:
        cols.append(gamma * fn * rng.choice([-1.0, 1.0, 0.3], size=n))
    return np.column_stack(cols)


@pytest.mark.parametrize("contact", ["hard", "soft"])
@pytest.mark.parametrize("metric", ["linf", "l1"])
def test_support_dominates_every_sampled_wrench_and_is_attained(contact: str, metric: str) -> None:
    rng = np.random.default_rng(5)
    g = random_grasp(Box(), 3, rng, mu=0.4, gamma=0.1, contact=contact)
    ws = WrenchSet(g, metric)  # type: ignore[arg-type]
    Gs = grasp_matrices(g)
    k = Gs.shape[2]
    U = rng.normal(size=(40, 6))
    h, S = ws.support(U)
    # support points attain h and are made of feasible contact forces
    np.testing.assert_allclose(np.sum(U * S, axis=1), h, rtol=1e-12, atol=1e-15)
    _, F = ws.contact_support(U)
    assert np.all(in_friction_cone(F, g.mu, g.gamma if k == 4 else 0.0))
    assert np.all(F[..., 2] <= 1.0 + 1e-12)
    # brute force: random feasible forces per contact; L-inf sums them, L1 mixes with weights
    n = 4000
    Fs = [_forces_in_cone(rng, n, g.mu, g.gamma, k) for _ in range(g.n_contacts)]
    Wc = np.stack([Fs[i] @ Gs[i].T for i in range(g.n_contacts)])  # (N, n, 6)
    if metric == "linf":
        Wb = Wc.sum(axis=0)
    else:
        lam = rng.dirichlet(np.ones(g.n_contacts), size=n).T  # sum of normal forces <= 1
        Wb = (lam[:, :, None] * Wc).sum(axis=0)
    brute = (U @ Wb.T).max(axis=1)
    assert np.all(brute <= h + 1e-12)
    # and the brute force comes close to the closed form (it is a max over samples)
    per_contact_brute = np.stack([(U @ Wc[i].T).max(axis=1) for i in range(g.n_contacts)], axis=1)
    approx = per_contact_brute.clip(min=0).sum(1) if metric == "linf" else per_contact_brute.max(1)
    assert np.all(approx <= h + 1e-12)
    np.testing.assert_allclose(approx, h, rtol=0.05, atol=1e-3 * np.abs(h).max())


def test_value_matches_support_and_homogeneity() -> None:
    rng = np.random.default_rng(2)
    g = random_grasp(Ellipsoid(), 4, rng, contact="soft")
    ws = WrenchSet(g)
    U = rng.normal(size=(30, 6))
    np.testing.assert_allclose(ws.value(U), ws.support(U)[0])
    np.testing.assert_allclose(ws.value(3.0 * U), 3.0 * ws.value(U))
    assert np.all(WrenchSet(g, "l1").value(U) <= ws.value(U) + 1e-15)
