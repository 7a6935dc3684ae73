"""Contact models: hard and soft finger, circular Coulomb friction cones, contact frames.

A contact at point ``p`` with INWARD unit normal ``n`` (the direction in which the finger pushes on
the object) has the contact frame ``R = [t1, t2, n]``
(:func:`armhand.core.frames.orthonormal_frame`).
A contact force is written in that frame as ``f = [f1, f2, fn]`` (hard finger, HF) or
``f = [f1, f2, fn, ft]`` (soft finger, SF, ``ft`` the torsional moment about ``n``), and must lie in
the Coulomb friction cone (thesis 3.3, 3.4)::

    FC_HF = {[f1, f2, fn] | fn >= 0, sqrt(f1^2 + f2^2) <= mu fn}                          (3.3)
    FC_SF = {[f1, f2, fn, ft] | fn >= 0, sqrt(f1^2 + f2^2) <= mu fn, |ft| <= gamma fn}   (3.4)

The cones are circular (nonlinear); :func:`friction_cone_edges` gives the m-sided inscribed or
circumscribed pyramids used only by the Qhull-m baseline (:mod:`quality.qhull`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.frames import orthonormal_frame
from armhand.core.validation import as_choice, as_nonnegative, as_positive, as_vector

__all__ = [
    "ContactModel",
    "CONTACT_MODELS",
    "Contact",
    "contact_frame",
    "contact_frames",
    "force_dim",
    "friction_cone_edges",
    "in_friction_cone",
    "check_contact_model",
]


#: ``"hard"``: point contact with friction (3 force components); ``"soft"``: soft finger (4).
ContactModel = Literal["hard", "soft"]
CONTACT_MODELS: tuple[str, ...] = ("hard", "soft")


def check_contact_model(name: str, value: object) -> ContactModel:
    """Return ``value`` if it is ``"hard"`` or ``"soft"``, else raise :class:`InputError`."""
    return cast(ContactModel, as_choice(name, value, CONTACT_MODELS))


def force_dim(model: ContactModel) -> int:
    """Number of contact force components: 3 (hard finger) or 4 (soft finger)."""
    return 3 if model == "hard" else 4


def contact_frame(normal: ArrayLike) -> FloatArray:
    """Contact frame ``R_i = [t1, t2, n]`` of an inward unit normal (third column = ``n``)."""
    return orthonormal_frame(normal)


def contact_frames(normals: ArrayLike) -> FloatArray:
    """Contact frames of ``(N, 3)`` inward unit normals, as an ``(N, 3, 3)`` array."""
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    return np.stack([orthonormal_frame(v) for v in n]) if len(n) else np.zeros((0, 3, 3))


@dataclass(frozen=True)
class Contact:
    """One fingertip contact.

    Attributes:
        point: contact point ``p_i`` (metres, object/world frame).
        normal: INWARD unit normal ``n_i`` (the direction the finger pushes).
        mu: tangential Coulomb friction coefficient (> 0).
        gamma: torsional friction coefficient (soft finger, >= 0; ``|ft| <= gamma fn``).
        model: ``"hard"`` (3.3) or ``"soft"`` (3.4).
        frame: contact frame ``R_i`` with ``n_i`` as third column (computed).
    """

    point: FloatArray
    normal: FloatArray
    mu: float = 0.5
    gamma: float = 0.0
    model: ContactModel = "hard"
    frame: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        p = as_vector("point", self.point, 3)
        n = as_vector("normal", self.normal, 3)
        norm = float(np.linalg.norm(n))
        if norm < 1e-12:
            raise InputError("normal", "is a zero vector; expected a unit vector")
        if abs(norm - 1.0) > 1e-6:
            raise InputError("normal", f"has norm {norm:.6g}; expected a unit vector")
        object.__setattr__(self, "point", p)
        object.__setattr__(self, "normal", n / norm)
        object.__setattr__(self, "mu", as_positive("mu", self.mu))
        object.__setattr__(self, "gamma", as_nonnegative("gamma", self.gamma))
        object.__setattr__(self, "model", check_contact_model("contact", self.model))
        object.__setattr__(self, "frame", contact_frame(n / norm))


def friction_cone_edges(
    mu: float, m: int, circumscribed: bool = False, gamma: float | None = None
) -> FloatArray:
    """Edges of an m-sided pyramid approximating the friction cone, at unit normal force.

    Inscribed: ``[mu cos(2 pi k/m), mu sin(2 pi k/m), 1]`` lie on the cone (the pyramid is inside
    it). Circumscribed: the radius is ``mu / cos(pi/m)`` so that every face of the pyramid touches
    the cone (the pyramid contains it). With ``gamma`` given (soft finger), each edge is doubled
    with torsion ``+gamma`` and ``-gamma`` (exact, as the torsion constraint is already linear),
    giving ``(2m, 4)``.

    Args:
        mu: friction coefficient (> 0).
        m: number of sides (>= 3).
        circumscribed: outer instead of inner pyramid.
        gamma: torsional coefficient for the soft finger model; ``None`` for hard finger.

    Returns:
        ``(m, 3)`` (hard) or ``(2m, 4)`` (soft) array of contact-frame force vectors.
    """
    mu = as_positive("mu", mu)
    if int(m) != m or m < 3:
        raise InputError("edges", f"expected an integer >= 3, got {m}")
    m = int(m)
    ang = 2.0 * np.pi * np.arange(m) / m
    r = mu / np.cos(np.pi / m) if circumscribed else mu
    edges = np.column_stack([r * np.cos(ang), r * np.sin(ang), np.ones(m)])
    if gamma is None:
        return edges
    g = as_nonnegative("gamma", gamma)
    return np.vstack(
        [np.column_stack([edges, np.full(m, g)]), np.column_stack([edges, np.full(m, -g)])]
    )


def in_friction_cone(
    f: ArrayLike, mu: float, gamma: float = 0.0, tol: float = 1e-9
) -> NDArray[np.bool_]:
    """Whether contact-frame forces ``f`` (``(..., 3)`` or ``(..., 4)``) satisfy (3.3)/(3.4)."""
    a = np.asarray(f, dtype=float)
    ok = (a[..., 2] >= -tol) & (np.hypot(a[..., 0], a[..., 1]) <= mu * a[..., 2] + tol)
    if a.shape[-1] == 4:
        ok &= np.abs(a[..., 3]) <= gamma * a[..., 2] + tol
    return np.asarray(ok)
