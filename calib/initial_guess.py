r"""Initial guesses ``(R_0, p_0)`` for the iterative solvers (Table 2.1, Table 2.4, Fig. 2.10).

Besides the single starts of :data:`INITS`, the correspondence-free methods (ICP with nearest
neighbours, CPD) start by default from several: :func:`multistart` returns the four proper
principal-axes alignments and ``restarts`` seeded random rotations, and the solver keeps the best
end point. Principal axes: with the centred scatter matrices :math:`S_C = E_C \Lambda_C E_C^\top`
and :math:`S_B = E_B \Lambda_B E_B^\top` (eigenvalues ascending), a rigid motion :math:`b = R c +
p` maps :math:`E_C` to :math:`E_B` up to the sign of each axis, so :math:`R = E_B D E_C^\top` with
:math:`D = \operatorname{diag}(\pm1, \pm1, \pm1)`, :math:`\det R = 1` (four choices), and
:math:`p = \bar b - R \bar c`. On noise-free data with distinct eigenvalues one of the four is the
truth itself; the random starts cover point sets whose scatter has repeated eigenvalues (a square
board), where the principal axes are arbitrary.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.frames import random_rotation
from armhand.core.validation import as_choice, as_rotation, as_vector
from calib.kabsch import kabsch_rt
from calib.point_pairs import PointPairs

__all__ = [
    "INITS",
    "MULTISTART",
    "initial_guess",
    "multistart",
    "principal_axes_starts",
    "solver_starts",
]


#: Named initialisations: ``"random"`` (R_0 uniform on SO(3), p_0 = 0, Table 2.1), ``"svd"`` (the
#: closed form, Table 2.4) and ``"identity"`` (R_0 = I, p_0 = 0).
INITS = ("random", "svd", "identity")
#: The default ``init`` of ICP and CPD: the best of :func:`multistart`'s starts.
MULTISTART = "principal_axes"
#: Default number of seeded random starts added to the principal-axes ones.
RESTARTS = 4


def initial_guess(
    pairs: PointPairs,
    init: str = "random",
    R0: Any = None,
    p0: Any = None,
    rng: np.random.Generator | int | None = 0,
) -> tuple[FloatArray, FloatArray]:
    """Return ``(R_0, p_0)``: explicit ``R0``/``p0`` override the named ``init`` part by part.

    Args:
        pairs: the validated point pairs (used by ``"svd"``).
        init: one of :data:`INITS`.
        R0: explicit initial rotation (3x3), or ``None``.
        p0: explicit initial translation (3,), or ``None``.
        rng: seed (default 0) or generator for ``"random"``.

    Raises:
        InputError: unknown ``init`` or a malformed ``R0``/``p0``.
    """
    init = as_choice("init", init, list(INITS))
    if init == "svd":
        R, p = kabsch_rt(pairs.camera, pairs.base, pairs.weights)
    elif init == "random":
        R, p = random_rotation(np.random.default_rng(rng)), np.zeros(3)
    else:
        R, p = np.eye(3), np.zeros(3)
    if R0 is not None:
        R = as_rotation("R0", R0)
    if p0 is not None:
        p = as_vector("p0", p0, 3)
    return np.array(R, dtype=float), np.array(p, dtype=float)


def principal_axes_starts(
    camera: FloatArray, base: FloatArray
) -> list[tuple[FloatArray, FloatArray]]:
    """The four proper rotations ``E_B D E_C^T`` aligning the principal axes (module docstring),
    each with the translation that aligns the centroids."""
    mc, mb = camera.mean(axis=0), base.mean(axis=0)
    _, Ec = np.linalg.eigh((camera - mc).T @ (camera - mc))
    _, Eb = np.linalg.eigh((base - mb).T @ (base - mb))
    out = []
    for s1 in (1.0, -1.0):
        for s2 in (1.0, -1.0):
            D = np.diag([s1, s2, 1.0])
            R = Eb @ D @ Ec.T
            if np.linalg.det(R) < 0:
                R = Eb @ np.diag([s1, s2, -1.0]) @ Ec.T
            out.append((R, mb - R @ mc))
    return out


def multistart(
    camera: FloatArray,
    base: FloatArray,
    rng: np.random.Generator | int | None = 0,
    restarts: int = RESTARTS,
) -> list[tuple[FloatArray, FloatArray]]:
    """:func:`principal_axes_starts` then ``restarts`` random rotations (uniform on SO(3), drawn
    from ``rng``, each with the centroid-aligning translation)."""
    gen = np.random.default_rng(rng)
    mc, mb = camera.mean(axis=0), base.mean(axis=0)
    starts = principal_axes_starts(camera, base)
    for _ in range(int(restarts)):
        R = random_rotation(gen)
        starts.append((R, mb - R @ mc))
    return starts


def solver_starts(
    pairs: PointPairs,
    init: str,
    R0: Any,
    p0: Any,
    rng: np.random.Generator | int | None,
    restarts: int,
) -> list[tuple[FloatArray, FloatArray]]:
    """The starts of ICP and CPD: for ``init == MULTISTART`` without an explicit ``R0``/``p0``,
    every start of :func:`multistart`; otherwise the single :func:`initial_guess` (``"identity"``
    standing in for ``MULTISTART``)."""
    if init == MULTISTART and R0 is None and p0 is None:
        return multistart(pairs.camera, pairs.base, rng, restarts)
    return [initial_guess(pairs, "identity" if init == MULTISTART else init, R0, p0, rng)]
