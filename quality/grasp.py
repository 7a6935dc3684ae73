"""The :class:`Grasp`: contact points, inward normals, friction and the torque centre.

One definition, reused by every quality method here and by planning (Chapter 5). All checks happen
on construction, so a ``Grasp`` is always valid: finite ``(N, 3)`` points and unit normals of the
same count (``N >= 2``), ``mu > 0``, ``gamma >= 0``, a known contact model and a finite centre.

Friction may differ per contact (``contact_mu``, e.g. a cone shrunk by each normal's own
uncertainty): contact ``i``'s cone ``|f_t| <= mu_i f_n`` is the reference cone ``|f'_t| <= mu f'_n``
of the forces ``f' = (f_t mu / mu_i, f_n)``, so its tangent columns in the grasp matrix are scaled
by ``mu_i / mu`` (:attr:`Grasp.tangent_scales`, :func:`quality.grasp_matrix.grasp_matrices`) and
every method that reads the grasp matrix and ``mu`` (the exact Q, force closure, Qhull-m, the
thesis' CBF) sees each contact's own cone exactly; ``mu`` is then the largest ``mu_i``.

Conventions (thesis erratum 7): metres; normals point INTO the object (the direction the finger
pushes); torques are taken about ``center`` (default: the centroid of ``object_points`` when given,
else of the contact points), with no torque scaling (lambda = 1 in 3.2). Q values therefore have
units of newtons per unit normal force.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.validation import (
    as_nonnegative,
    as_points,
    as_positive,
    as_unit_vectors,
    as_vector,
)
from quality.contact import Contact, ContactModel, check_contact_model, contact_frames

__all__ = ["Grasp", "MIN_CONTACTS"]


#: Fewest contacts accepted (two hard fingers are never force closure, but are a valid input).
MIN_CONTACTS = 2


@dataclass(frozen=True)
class Grasp:
    """A fingertip grasp: ``N`` contacts on one object.

    Attributes:
        points: ``(N, 3)`` contact points ``p_i`` (metres).
        normals: ``(N, 3)`` INWARD unit normals ``n_i``.
        mu: tangential friction coefficient (> 0).
        gamma: torsional friction coefficient (soft finger; >= 0).
        contact: ``"hard"`` (3.3, 3.5) or ``"soft"`` (3.4, 3.6).
        center: torque reference point ``c`` (object centre of mass); ``None`` means the centroid
            of the contact points.
        contact_mu: ``(N,)`` per-contact friction coefficients ``mu_i > 0`` (``None``: ``mu`` at
            every contact); when given, ``mu`` becomes ``max_i mu_i`` (module docstring).
        frames: ``(N, 3, 3)`` contact frames ``R_i`` (third column ``n_i``; computed).
    """

    points: FloatArray
    normals: FloatArray
    mu: float = 0.5
    gamma: float = 0.2
    contact: ContactModel = "hard"
    center: FloatArray | None = None
    contact_mu: FloatArray | None = None
    frames: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        pts = as_points("points", self.points, min_count=MIN_CONTACTS)
        nrm = as_unit_vectors("normals", self.normals)
        if nrm.shape[0] != pts.shape[0]:
            raise InputError(
                "normals", f"expected {pts.shape[0]} normals (one per point), got {nrm.shape[0]}"
            )
        nrm = nrm / np.linalg.norm(nrm, axis=1, keepdims=True)
        c = pts.mean(axis=0) if self.center is None else as_vector("center", self.center, 3)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "normals", nrm)
        object.__setattr__(self, "mu", as_positive("mu", self.mu))
        if self.contact_mu is not None:
            mus = as_vector("contact_mu", self.contact_mu, pts.shape[0])
            if not (mus > 0.0).all():
                raise InputError("contact_mu", f"expected every coefficient > 0, got {mus.min():g}")
            object.__setattr__(self, "contact_mu", mus)
            object.__setattr__(self, "mu", float(mus.max()))
        object.__setattr__(self, "gamma", as_nonnegative("gamma", self.gamma))
        object.__setattr__(self, "contact", check_contact_model("contact", self.contact))
        object.__setattr__(self, "center", np.array(c, dtype=float))
        object.__setattr__(self, "frames", contact_frames(nrm))

    @classmethod
    def create(
        cls,
        points: ArrayLike,
        normals: ArrayLike,
        mu: float = 0.5,
        gamma: float = 0.2,
        contact: str = "hard",
        center: ArrayLike | None = None,
        object_points: ArrayLike | None = None,
        contact_mu: ArrayLike | None = None,
    ) -> Grasp:
        """Build a grasp; the centre defaults to the centroid of ``object_points`` when given.

        Args:
            points: ``(N, 3)`` contact points.
            normals: ``(N, 3)`` inward unit normals.
            mu: friction coefficient.
            gamma: torsional friction coefficient.
            contact: ``"hard"`` or ``"soft"``.
            center: explicit torque centre (wins over ``object_points``).
            object_points: the object's point cloud; its centroid is the default centre.
            contact_mu: one friction coefficient per contact (then ``mu`` is their largest).
        """
        if center is None and object_points is not None:
            center = as_points("object_points", object_points).mean(axis=0)
        return cls(
            points,  # type: ignore[arg-type]  # checked and converted in __post_init__
            normals,  # type: ignore[arg-type]
            mu=mu,
            gamma=gamma,
            contact=check_contact_model("contact", contact),
            center=center,  # type: ignore[arg-type]
            contact_mu=contact_mu,  # type: ignore[arg-type]
        )

    @classmethod
    def from_dict(
        cls, data: dict[str, Any], defaults: dict[str, Any] | None = None, where: str = "grasp"
    ) -> Grasp:
        """Build from ``{"points", "normals"[, "mu", "gamma", "contact", "center", "contact_mu"]}``.

        Keys missing from ``data`` are taken from ``defaults`` (the file-level values of the CLI's
        grasp file). Field names in errors are prefixed with ``where``.
        """
        if not isinstance(data, dict):
            raise InputError(where, f"expected a JSON object, got {type(data).__name__}")
        known = ("points", "normals", "mu", "gamma", "contact", "center", "contact_mu")
        unknown = sorted(set(data) - set(known))
        if unknown:
            raise InputError(where, f"unknown keys {unknown}; expected some of {list(known)}")
        merged = dict(defaults or {})
        merged.update(data)
        for key in ("points", "normals"):
            if key not in merged:
                raise InputError(f"{where}.{key}", "missing")
        try:
            return cls.create(
                merged["points"],
                merged["normals"],
                mu=merged.get("mu", 0.5),
                gamma=merged.get("gamma", 0.2),
                contact=merged.get("contact", "hard"),
                center=merged.get("center"),
                contact_mu=merged.get("contact_mu"),
            )
        except InputError as exc:
            raise InputError(f"{where}.{exc.field}", exc.problem) from None

    @property
    def c(self) -> FloatArray:
        """The torque centre ``c`` as an array (always set after construction)."""
        assert self.center is not None
        return self.center

    @property
    def arm(self) -> float:
        """Torque arm: the largest distance ``max_i |p_i - c|`` of a contact from the centre (m).

        The grasp's own length scale: scaling every point and the centre by ``s`` scales every
        torque, and this, by ``s``; tolerances on torques are taken relative to it.
        """
        return float(np.linalg.norm(self.points - self.c, axis=1).max())

    @property
    def n_contacts(self) -> int:
        """Number of contacts ``N``."""
        return int(self.points.shape[0])

    @property
    def contacts(self) -> list[Contact]:
        """The contacts as :class:`quality.contact.Contact` objects."""
        return [
            Contact(p, n, mu, self.gamma, self.contact)
            for p, n, mu in zip(self.points, self.normals, self.mu * self.tangent_scales)
        ]

    @property
    def tangent_scales(self) -> FloatArray:
        """``mu_i / mu`` per contact: the scale of contact ``i``'s tangent columns in the grasp
        matrix (ones unless ``contact_mu`` is given; module docstring)."""
        if self.contact_mu is None:
            return np.ones(self.n_contacts)
        return np.asarray(self.contact_mu / self.mu)

    def transformed(self, T: ArrayLike) -> Grasp:
        """The same grasp after the rigid motion ``T`` (4x4) of points, normals and centre."""
        M = np.asarray(T, dtype=float)
        R, t = M[:3, :3], M[:3, 3]
        c = self.c
        return Grasp(
            self.points @ R.T + t,
            self.normals @ R.T,
            self.mu,
            self.gamma,
            self.contact,
            c @ R.T + t,
            self.contact_mu,
        )

    def with_(self, **changes: Any) -> Grasp:
        """A copy with some fields replaced (``mu``, ``gamma``, ``contact``, ``center``, ...)."""
        kw: dict[str, Any] = {
            "points": self.points,
            "normals": self.normals,
            "mu": self.mu,
            "gamma": self.gamma,
            "contact": self.contact,
            "center": self.center,
            "contact_mu": self.contact_mu,
        }
        kw.update(changes)
        return Grasp(**kw)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form (the CLI's grasp-file format)."""
        c = self.c
        out: dict[str, Any] = {
            "points": self.points.tolist(),
            "normals": self.normals.tolist(),
            "mu": self.mu,
            "gamma": self.gamma,
            "contact": self.contact,
            "center": list(map(float, c)),
        }
        if self.contact_mu is not None:
            out["contact_mu"] = self.contact_mu.tolist()
        return out
