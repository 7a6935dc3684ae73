r"""The Qualification Tests QT.1-QT.4 (Section 5.2.6) and the scaled quality (5.3).

A grasp (contact points, inward normals, the object's centre) passes, in order:

* **QT.1** rank test: ``rank G = 6`` (:func:`quality.force_closure.rank_test`);
* **QT.2** force closure: the SOCP feasibility problem (5.5): ``||G f|| <= eps_w``,
  ``||f_t|| <= mu f_n``, ``f_n >= eps_f`` (:func:`quality.force_closure.socp_force_closure`);
* **QT.3** upper bound: the thesis' Q of Chapter 3 (:func:`quality.cbf.cbf_quality`), which
  models each contact's wrench set as a product ``F_i x T_i`` and so is an UPPER bound on the
  true Q (THESIS_NOTES erratum 1; the thesis' (5.10) calls ``sqrt(2 d_1f)`` the bound), must
  reach ``t_Q``;
* **QT.4** Q-distance: the exact Ferrari-Canny Q (:func:`quality.exact.exact_quality`) must reach
  ``t_Q`` (it bounds the scaled quality from above, since (5.3)'s factor is at most 1).

The project's Q is the exact one (QT.4), so QT.3 is only a screen: :func:`qualify` can skip it
(``tests=("QT.1", "QT.2", "QT.4")``), as our planner does, where the exact Q costs less than
the bound.

**Scaled quality** (5.3): ``Q_scaled = sum_i (w_ip + w_io) / (2 n_c) * Q_unscaled`` with
``w_ip = 1 - e_ip / eps_p^Q`` and ``w_io = 1 - e_io / eps_o^Q`` (``eps_p^Q = 20 mm``, ``eps_o^Q =
26.5 deg``, Table 5.1). Weights become negative when an error exceeds its threshold, so
``Q_scaled`` can be negative: kept, as the thesis penalises infeasible contacts that way
(erratum 5).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.validation import as_positive, as_vector
from quality.cbf import cbf_quality
from quality.exact import exact_quality
from quality.force_closure import rank_test, socp_force_closure
from quality.grasp import Grasp
from quality.result import QualityResult

__all__ = [
    "QUALIFICATION_TESTS",
    "Qualification",
    "Rejections",
    "qualify",
    "scaled_quality",
    "MU",
    "T_Q",
    "EPS_P_Q",
    "EPS_O_Q",
    "effective_mu",
    "cone_friction",
    "SHARED_CONE",
]

#: The four tests, in the order they run.
QUALIFICATION_TESTS = ("QT.1", "QT.2", "QT.3", "QT.4")
#: Table 5.1: friction coefficient, quality threshold t_Q, and the error thresholds of (5.3b).
MU = 0.5
T_Q = 2.5e-4
EPS_P_Q = 0.020
EPS_O_Q = float(np.deg2rad(26.5))


@dataclass(frozen=True)
class Qualification:
    """The outcome of :func:`qualify`.

    Attributes:
        passed: every requested test passed.
        failed: the first test that failed (``None`` when passed).
        upper_bound: the thesis' Q (QT.3's bound; ``None`` when not computed).
        quality: the exact Q's result (QT.4; ``None`` when not reached).
        time_s: wall time of the tests run.
    """

    passed: bool
    failed: str | None
    upper_bound: float | None = None
    quality: QualityResult | None = None
    time_s: float = 0.0

    @property
    def q_unscaled(self) -> float:
        """The exact Q (0 when QT.4 was not reached)."""
        return 0.0 if self.quality is None else float(self.quality.q)


@dataclass
class Rejections:
    """How many candidates each test rejected (a name -> count tally, in first-seen order)."""

    counts: dict[str, int] = field(default_factory=dict)

    def add(self, name: str, n: int = 1) -> None:
        """Count ``n`` more rejections by ``name``."""
        self.counts[name] = self.counts.get(name, 0) + int(n)

    def merge(self, other: Rejections | dict[str, int]) -> None:
        """Add another tally into this one."""
        for k, v in (other.counts if isinstance(other, Rejections) else other).items():
            self.add(k, v)

    def to_json(self) -> dict[str, int]:
        """The tally as a plain dict."""
        return dict(self.counts)


#: The qualification and the verdict give every contact the smallest of the shrunk cones
#: (:func:`effective_mu`), not each contact its own (exact:
#: :attr:`quality.grasp.Grasp.contact_mu`): with its own, a grasp's seen contacts carry the
#: friction its inferred ones (a completion's copy, whose cones the extra uncertainty has all
#: but closed) lack, and where the copy is wrong that grasp fails on the true object
#: (docs/benchmark_notes.md, "Per-contact cones").
SHARED_CONE = True


def effective_mu(mu: float, sigma: ArrayLike) -> FloatArray:
    r"""The friction coefficient each uncertain normal leaves (issue 19 item 2).

    A contact normal known only within ``sigma_i`` (rad) of its estimate keeps a true push
    inside the friction cone of half-angle ``atan(mu)`` about the TRUE normal only if it lies
    within ``atan(mu) - sigma_i`` of the estimate, so contact ``i``'s cone shrinks to
    ``mu_i = tan(max(0, atan(mu) - sigma_i))``, one per contact
    (:attr:`quality.grasp.Grasp.contact_mu`: each contact keeps its own cone, exactly). A
    ``0``: that normal is too uncertain for any friction.
    """
    s = np.atleast_1d(np.asarray(sigma, dtype=float))
    return np.asarray(np.tan(np.maximum(0.0, np.arctan(mu) - s)))


def cone_friction(mu: float, sigma: ArrayLike) -> tuple[float, FloatArray | None] | None:
    """The ``(mu, contact_mu)`` that :func:`qualify` takes for contacts whose normals are
    uncertain by ``sigma`` (rad): the smallest of the shrunk cones (:func:`effective_mu`) at
    every contact, or each its own unless :data:`SHARED_CONE`; ``None`` when some normal is too
    uncertain for any friction."""
    mus = effective_mu(mu, sigma)
    if not (mus > 0.0).all():
        return None
    return (float(mus.min()), None) if SHARED_CONE else (float(mu), mus)


def qualify(
    points: ArrayLike,
    normals: ArrayLike,
    center: ArrayLike,
    mu: float = MU,
    t_q: float = T_Q,
    tests: tuple[str, ...] = QUALIFICATION_TESTS,
    rejections: Rejections | None = None,
    time_budget_s: float = 1.0,
    contact_mu: ArrayLike | None = None,
    **grasp_options: Any,
) -> Qualification:
    """Run the qualification tests in order, stopping at the first failure (module docs).

    Args:
        points: ``(F, 3)`` contact points (m).
        normals: ``(F, 3)`` inward unit normals.
        center: torque reference (the object's centre of mass estimate, erratum 7).
        mu: friction coefficient (0.5, Table 5.1).
        t_q: quality threshold ``t_Q`` (2.5e-4, Table 5.1).
        tests: which of :data:`QUALIFICATION_TESTS` to run (their order is always QT.1..QT.4).
        rejections: a tally to count the failing test in.
        time_budget_s: time cap of each solver call (s).
        contact_mu: one friction coefficient per contact (:func:`effective_mu`; ``None``: ``mu``
            at every contact).
        grasp_options: passed to :class:`quality.grasp.Grasp` (``contact``, ``gamma``).
    """
    import time

    unknown = [t for t in tests if t not in QUALIFICATION_TESTS]
    if unknown:
        raise InputError("tests", f"unknown {unknown}; expected some of {QUALIFICATION_TESTS}")
    t_q = as_positive("t_q", t_q)
    t0 = time.perf_counter()
    grasp = Grasp.create(points, normals, mu=mu, center=center, contact_mu=contact_mu,
                         **grasp_options)  # fmt: skip
    upper: float | None = None
    result: QualityResult | None = None

    def fail(name: str) -> Qualification:
        if rejections is not None:
            rejections.add(name)
        return Qualification(False, name, upper, result, time.perf_counter() - t0)

    if "QT.1" in tests and not rank_test(grasp):
        return fail("QT.1")
    if "QT.2" in tests and not socp_force_closure(grasp, time_budget_s=time_budget_s).force_closure:
        return fail("QT.2")
    if "QT.3" in tests:
        upper = float(cbf_quality(grasp).q)
        if upper < t_q:
            return fail("QT.3")
    if "QT.4" in tests:
        result = exact_quality(grasp, time_budget_s=time_budget_s)
        if result.q < t_q:
            return fail("QT.4")
    return Qualification(True, None, upper, result, time.perf_counter() - t0)


def scaled_quality(
    q_unscaled: float,
    position_errors: ArrayLike,
    normal_errors: ArrayLike,
    eps_p: float = EPS_P_Q,
    eps_o: float = EPS_O_Q,
) -> float:
    """(5.3): ``Q_unscaled`` times the mean of ``1 - e_ip/eps_p`` and ``1 - e_io/eps_o`` over the
    contacts (may be negative, erratum 5).

    Args:
        q_unscaled: the grasp's Q.
        position_errors: ``(n_c,)`` the IK's position error per contact (m).
        normal_errors: ``(n_c,)`` the IK's normal error per contact (rad).
        eps_p: ``eps_p^Q`` (m; 20 mm, Table 5.1).
        eps_o: ``eps_o^Q`` (rad; 26.5 deg, Table 5.1).
    """
    ep = as_vector("position_errors", position_errors)
    if len(ep) == 0:
        raise InputError("position_errors", "expected one error per contact, got none")
    eo = as_vector("normal_errors", normal_errors, len(ep))
    if not np.isfinite(q_unscaled):
        raise InputError("q_unscaled", f"expected a finite quality, got {q_unscaled}")
    if (ep < 0).any() or (eo < 0).any():
        raise InputError("position_errors", "errors must be non-negative")
    eps_p, eps_o = as_positive("eps_p", eps_p), as_positive("eps_o", eps_o)
    w = (1.0 - ep / eps_p) + (1.0 - eo / eps_o)
    return float(np.sum(w) / (2 * len(ep)) * float(q_unscaled))
