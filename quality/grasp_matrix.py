"""Grasp matrices (thesis 3.5, 3.6): contact forces to object wrenches.

For contact ``i`` with frame ``R_i`` and ``S_i = [p_i - c]x`` (torque about the centre ``c``)::

    G_i = [[R_i], [S_i R_i]]                  (hard finger, 6x3)   (3.5)
    G_i = [[R_i, 0], [S_i R_i, n_i]]          (soft finger, 6x4)   (3.6)

so that the wrench ``w_i = [force; torque] = G_i f_i`` for contact-frame forces ``f_i``. The grasp
matrix is ``G = [G_1, ..., G_N]`` (6 x 3N or 6 x 4N); its rank is QT.1 of Chapter 5. A grasp
with per-contact friction (:attr:`quality.grasp.Grasp.contact_mu`) has ``R_i``'s tangent columns
scaled by ``mu_i / mu``, so the cone ``|f_t| <= mu f_n`` of every contact's ``f_i`` is its own.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.frames import skew
from quality.contact import ContactModel, contact_frame
from quality.grasp import Grasp

__all__ = ["contact_grasp_matrix", "grasp_matrices", "grasp_matrix"]


def contact_grasp_matrix(
    point: ArrayLike,
    normal: ArrayLike,
    center: ArrayLike,
    model: ContactModel = "hard",
    frame: ArrayLike | None = None,
) -> FloatArray:
    """The contact grasp matrix ``G_i`` of (3.5) (hard, 6x3) or (3.6) (soft, 6x4).

    Args:
        point: contact point ``p_i``.
        normal: inward unit normal ``n_i``.
        center: torque centre ``c``.
        model: ``"hard"`` or ``"soft"``.
        frame: contact frame ``R_i`` (default :func:`quality.contact.contact_frame` of ``n_i``).
    """
    p = np.asarray(point, dtype=float)
    n = np.asarray(normal, dtype=float)
    R = contact_frame(n) if frame is None else np.asarray(frame, dtype=float)
    S = skew(p - np.asarray(center, dtype=float))
    top = np.hstack([R, np.zeros((3, 1))]) if model == "soft" else R
    bottom = np.hstack([S @ R, n.reshape(3, 1)]) if model == "soft" else S @ R
    return np.vstack([top, bottom])


def grasp_matrices(grasp: Grasp) -> FloatArray:
    """All contact grasp matrices as an ``(N, 6, k)`` array (``k`` = 3 hard, 4 soft).

    Vectorised form of (3.5)/(3.6): ``G[i] = G_i`` (tangent columns scaled by ``mu_i / mu``
    where the friction differs per contact, module docstring).
    """
    R = grasp.frames  # (N, 3, 3)
    if grasp.contact_mu is not None:
        R = R.copy()
        R[:, :, :2] *= grasp.tangent_scales[:, None, None]  # the tangent columns only
    r = grasp.points - grasp.c  # (N, 3)
    SR = np.cross(r[:, None, :], np.swapaxes(R, 1, 2)).swapaxes(1, 2)  # (p - c) x R[:, :, j]
    N = grasp.n_contacts
    if grasp.contact == "hard":
        return np.concatenate([R, SR], axis=1)
    top = np.concatenate([R, np.zeros((N, 3, 1))], axis=2)
    bottom = np.concatenate([SR, grasp.normals[:, :, None]], axis=2)
    return np.concatenate([top, bottom], axis=1)


def grasp_matrix(grasp: Grasp) -> FloatArray:
    """The full grasp matrix ``G = [G_1, ..., G_N]`` (6 x 3N hard, 6 x 4N soft)."""
    Gs = grasp_matrices(grasp)
    return np.concatenate(list(Gs), axis=1)
