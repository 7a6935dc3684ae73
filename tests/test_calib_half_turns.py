"""AX=XB on minimal and half-turn motions (issue 9 items 2-3), against exact synthetic data.

The reference is the X the data were made from: poses ``T_i = X^-1 G_i^-1 Y`` satisfy ``A X = X B``
exactly, so every solver must return X to rounding, or refuse with an InputError where the
rotations do not determine it.
"""

from __future__ import annotations

import numpy as np
import pytest

from armhand.core.errors import InputError
from armhand.core.frames import (
    invert_transform,
    make_transform,
    random_rotation,
    rotation_about,
    so3_exp,
    so3_log,
)
from calib import AXXB_METHODS, AXYB_METHODS, calibrate_axxb, calibrate_axyb, transform_error
from calib.motions import rotation_gap

ALL_METHODS = [*AXXB_METHODS, *AXYB_METHODS]
AXES = {"x": [1.0, 0.0, 0.0], "y": [0.0, 1.0, 0.0], "z": [0.0, 0.0, 1.0], "random": None}


def _solve(G: list[np.ndarray], T: list[np.ndarray], method: str, pairing: str) -> np.ndarray:
    if method in AXXB_METHODS:
        return calibrate_axxb(G, T, method, pairing).X
    return calibrate_axyb(G, T, method).X


def _scene(
    rng: np.random.Generator, motions: list[np.ndarray]
) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray]:
    """Gripper poses ``G_{k+1} = G_k M_k`` (so the consecutive motion ``A_k = M_k^-1`` exactly)
    and exact target poses for a random X and Y."""
    X = make_transform(random_rotation(rng), rng.normal(scale=0.1, size=3))
    Y = make_transform(random_rotation(rng), rng.normal(size=3))
    G = [make_transform(random_rotation(rng), rng.normal(scale=0.3, size=3))]
    for M in motions:
        G.append(G[-1] @ make_transform(M, rng.normal(scale=0.1, size=3)))
    T = [invert_transform(X) @ invert_transform(g) @ Y for g in G]
    return G, T, X


# ---------------------------------------------------------------- item 2: two motions


@pytest.mark.parametrize("method", list(AXXB_METHODS))
def test_axxb_two_motions_determine_x(method: str) -> None:
    """Three poses, consecutive pairing: two motions about distinct axes determine X. Park's
    ``(M^T M)^(-1/2)`` of the rank-2 ``M^T M`` raised LinAlgError ("SVD did not converge") or
    lost digits before the fix."""
    worst = 0.0
    for seed in range(50):
        rng = np.random.default_rng(seed)
        G, T, X = _scene(rng, [random_rotation(rng), random_rotation(rng)])
        worst = max(worst, *transform_error(_solve(G, T, method, "consecutive"), X))
    assert worst < 1e-11, f"{method}: {worst:.2e}"


# ---------------------------------------------------------------- item 3: half turns


@pytest.mark.parametrize("eps", [0.0, 1e-12])
@pytest.mark.parametrize("axis", list(AXES))
@pytest.mark.parametrize("pairing", ["consecutive", "all"])
@pytest.mark.parametrize("method", ALL_METHODS)
def test_axxb_half_turn_motions(method: str, pairing: str, axis: str, eps: float) -> None:
    """Every motion rotates by pi - eps: half turns about the named gripper axis alternate with
    half turns about random axes (the rotations determine X). Before the fix the sign of a half
    turn's axis was left to rounding: Tsai (all pairs, z), Horaud (consecutive, z) and Daniilidis
    (every case at eps = 0) returned a wrong X here, with no warning."""
    worst = 0.0
    for seed in range(6):
        rng = np.random.default_rng(seed)
        fixed = AXES[axis]
        axes = [fixed if k % 2 == 0 and fixed is not None else rng.normal(size=3) for k in range(4)]
        G, T, X = _scene(rng, [rotation_about(a, np.pi - eps) for a in axes])
        assert (
            rotation_gap([invert_transform(G[k + 1]) @ G[k] for k in range(len(G) - 1)]) > 1e-3
        )  # not degenerate: the data determine R_X from the rotations
        worst = max(worst, *transform_error(_solve(G, T, method, pairing), X))
    assert worst < 1e-11, f"{method} {pairing} {axis} eps={eps}: {worst:.2e}"


@pytest.mark.parametrize("method", list(AXXB_METHODS))
def test_axxb_half_turns_among_generic_motions_with_noise(method: str) -> None:
    """Six half turns with 1 mrad / 1 mm pose noise: every method stays at the noise level (before
    the fix Tsai, Park, Horaud and Daniilidis failed this, Andreff passed)."""
    worst = 0.0
    for seed in range(10):
        rng = np.random.default_rng(seed)
        G, T, X = _scene(rng, [rotation_about(rng.normal(size=3), np.pi) for _ in range(6)])
        T = [
            make_transform(
                so3_exp(rng.normal(scale=1e-3, size=3)) @ t[:3, :3],
                t[:3, 3] + rng.normal(scale=1e-3, size=3),
            )
            for t in T
        ]
        worst = max(worst, transform_error(calibrate_axxb(G, T, method, "consecutive").X, X)[0])
    assert worst < 5e-3, f"{method}: {worst:.2e}"


@pytest.mark.parametrize("eps", [0.0, 1e-12])
@pytest.mark.parametrize("pairing", ["consecutive", "all"])
def test_half_turns_about_x_y_z_leave_the_rotation_undetermined(pairing: str, eps: float) -> None:
    """Half turns about x, y, z commute with each other: ``Q R_X`` with ``Q`` a half turn about x,
    y or z solves every rotation equation as well as ``R_X``. The methods that solve the rotation
    from the rotations refuse (they returned 2.6-3.1 rad errors); Andreff and Li, which also use
    the translations, still recover X exactly."""
    rng = np.random.default_rng(7)
    G, T, X = _scene(rng, [rotation_about(a, np.pi - eps) for a in np.eye(3)])
    # the ambiguity is real: Q X satisfies the rotation part of A X = X B for every motion
    Q = rotation_about([1.0, 0.0, 0.0], np.pi)
    A = [invert_transform(G[k + 1]) @ G[k] for k in range(3)]
    B = [T[k + 1] @ invert_transform(T[k]) for k in range(3)]
    RX = Q @ X[:3, :3]
    assert max(np.abs(a[:3, :3] @ RX - RX @ b[:3, :3]).max() for a, b in zip(A, B)) < 1e-11
    for method in ("tsai", "park", "horaud", "daniilidis", "shah"):
        with pytest.raises(InputError, match="^gripper_in_base: .*half turn"):
            _solve(G, T, method, pairing)
    for method in ("andreff", "li"):
        assert max(transform_error(_solve(G, T, method, pairing), X)) < 1e-11


@pytest.mark.parametrize("eps", [0.0, 1e-12, 1e-9, 1e-7, 5e-7])
def test_so3_log_near_pi_takes_the_axis_from_the_symmetric_part(eps: float) -> None:
    """``log`` of a rotation by ``pi - eps`` about ``a`` is ``(pi - eps) a`` (up to sign at exactly
    pi). The axis was taken from ``R + I``, whose skew part ``sin(eps) [a]x`` put an error of
    order eps in it (1e-6 at eps = 5e-7)."""
    rng = np.random.default_rng(0)
    for k in range(100):
        a = np.eye(3)[k] if k < 3 else rng.normal(size=3)
        a = a / np.linalg.norm(a)
        w = so3_log(so3_exp((np.pi - eps) * a))
        err = min(np.linalg.norm(w - (np.pi - eps) * a), np.linalg.norm(w + (np.pi - eps) * a))
        if eps > 0:
            err = np.linalg.norm(w - (np.pi - eps) * a)
        assert err < 1e-13, (k, err)
