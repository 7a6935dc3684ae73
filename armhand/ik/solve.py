"""The one entry point of the arm-hand IK: :func:`solve_ik` (methods by name, see
:data:`armhand.ik.problem.METHODS`)."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import fields
from typing import TYPE_CHECKING, Any

from numpy.typing import ArrayLike

from armhand.core.errors import InputError
from armhand.core.validation import (
    as_choice,
    as_count,
    as_int,
    as_nonnegative,
    as_positive,
    as_seed,
)
from armhand.ik.problem import CAPS, METHODS, PREPARE, IKProblem
from armhand.ik.result import IKResult
from armhand.ik.settings import IKSettings
from armhand.ik.targets import GraspTarget, as_target

if TYPE_CHECKING:
    from armhand.ik.contact import PadContact
    from robots.arm_hand import ArmHand
    from robots.configuration import Configuration
    from robots.environment import Environment

__all__ = ["solve_ik", "available_methods", "IKSettings"]

_DEFAULT = IKSettings()


def available_methods() -> list[str]:
    """The registered method names (``qp`` and whatever else has been imported)."""
    import armhand.ik.thumb_first  # noqa: F401  (registers "qp")
    from armhand.ik import dls, edlm, hik_armhand, tfcc  # noqa: F401  (the thesis' solvers)

    return sorted(METHODS)


def solve_ik(
    robot: ArmHand,
    targets: GraspTarget | dict[str, Any],
    method: str = _DEFAULT.method,
    q0: ArrayLike | None = None,
    environment: Environment | None = None,
    tol_position: float = _DEFAULT.tol_position,
    tol_normal: float = _DEFAULT.tol_normal,
    seed: int = _DEFAULT.seed,
    time_budget_s: float | None = _DEFAULT.time_budget_s,
    max_iterations: int | None = _DEFAULT.max_iterations,
    max_restarts: int = _DEFAULT.max_restarts,
    d_min: float = _DEFAULT.d_min,
    self_d_min: float = _DEFAULT.self_d_min,
    trace: bool = _DEFAULT.trace,
    options: dict[str, Any] | None = _DEFAULT.options,
    callback: Callable[[Configuration, str], None] | None = None,
    pad_cone: float | None = _DEFAULT.pad_cone,
    settings: IKSettings | None = None,
) -> IKResult:
    """Find a configuration that puts every fingertip on its point with its normal aligned.

    Args:
        robot: the arm-hand system (:func:`robots.load`).
        targets: a :class:`GraspTarget` (or its dict form ``{"points", "normals"}``): one contact
            point (m, base frame) and push direction (unit, the inward object normal) per
            finger, thumb first.
        method: a registered method (:func:`available_methods`); ``"qp"``, the default, is the
            Thumb-First / closed-chain hierarchy of QPs (:mod:`armhand.ik.thumb_first`).
        q0: start configuration (physical model; default ``robot.q_home``, the thesis' fixed
            start of Fig. 4.4(a) for KUKA-Barrett).
        environment: table and objects as distance constraints (``None``: none).
        tol_position: success tolerance per finger (m; the thesis' 5 mm).
        tol_normal: success tolerance on each normal's angle (rad; the thesis' 0.0524 = 3 deg).
        seed: seed of the random restarts (fixed default: deterministic results).
        time_budget_s: wall-time budget, restarts included (s; ``None``: the method's own,
            :data:`armhand.ik.problem.CAPS`: 1 s for ``qp``, 30 s for the thesis' solvers).
        max_iterations: iteration cap of one attempt (``None``: the method's own: 200 for
            ``qp``, 10,000 for the thesis' solvers, Section 4.7).
        max_restarts: random restarts after the first attempt (0: the start ``q0`` only).
        d_min: smallest allowed distance between a checked robot geometry and an obstacle (m;
            the fingertip pads are not checked against objects, see
            :class:`robots.environment.Environment`).
        self_d_min: smallest allowed distance between the two objects of an active
            self-collision pair (m; checked with an environment: the robot's own geometry is
            known exactly, so it needs no safety distance like ``d_min``'s).
        trace: record the phases' configurations in :attr:`IKResult.trace`.
        options: method-specific settings (``qp``: :class:`armhand.ik.thumb_first.QPSettings`).
        callback: watch a solve as it runs (method ``qp``; the other methods ignore it):
            called as ``callback(configuration, phase)`` at the start of each phase and after
            each of its iterations, with the solver's own :class:`robots.Configuration` (read
            it, copy what you keep, never update it; a virtual-model configuration in phase 2,
            whose ``physical_q`` is the physical joint vector) and the phase's name
            (``"thumb_first"`` or ``"closed_chain"``). Its time counts against the budget; a
            :class:`armhand.viewer.Scene` is such a callback (it streams the robot to a live
            meshcat server, throttled).
        settings: every argument above but ``q0``, ``environment`` and ``callback`` in one
            :class:`armhand.ik.settings.IKSettings` (whose defaults these are); given, those
            arguments must keep their defaults.
        pad_cone: ``None`` (default): the thesis' point contacts, each fingertip on its
            point with its normal along the push direction. An angle ``alpha`` (rad, in
            ``[0, pi/2)``; method ``qp``): rolling contacts on the fingertip pads
            (:class:`armhand.ik.contact.PadContact`): each pad sphere touches its point with
            the push direction as its own normal there, its axis within ``alpha`` of it;
            ``tol_position`` is then on the pad centre and ``tol_normal`` on the angle beyond
            the cone.

    Returns:
        An :class:`IKResult` (``success``, ``status``, ``q`` in the thesis' joint order, ...).

    Raises:
        InputError: a bad input, naming the field (the wrong number of fingers, NaN, a zero or
            non-unit normal, an unknown method, a ``q0`` of the wrong shape, ...).
    """
    if settings is None:
        settings = _keywords_as_settings(locals())
    else:
        _check_no_keywords(locals())
    return _solve(robot, targets, q0, environment, callback, settings)


def _solve(
    robot: ArmHand,
    targets: GraspTarget | dict[str, Any],
    q0: ArrayLike | None,
    environment: Environment | None,
    callback: Callable[[Configuration, str], None] | None,
    settings: IKSettings,
) -> IKResult:
    """:func:`solve_ik` with its settings in one :class:`IKSettings`: check every input (in the
    order the errors are reported), build the :class:`IKProblem` and run the method on it."""
    s = settings
    name = as_choice("method", s.method, available_methods())
    if name in PREPARE:  # one-off loads (compiled kernels) are not charged to the budget
        PREPARE[name]()
    t0 = time.perf_counter()
    target = as_target(robot, targets)
    start = robot.start_configuration(q0)
    own_iterations, own_budget = CAPS.get(name, (200, 1.0))
    max_iterations = own_iterations if s.max_iterations is None else s.max_iterations
    time_budget_s = own_budget if s.time_budget_s is None else s.time_budget_s
    max_iterations = as_count("max_iterations", max_iterations)
    max_restarts = as_int("max_restarts", s.max_restarts, 0)
    seed = as_seed("seed", s.seed)
    pad = _pad_contact(robot, name, s.pad_cone)
    problem = IKProblem(
        robot=robot,
        targets=target,
        q0=start,
        environment=environment,
        tol_position=as_positive("tol_position", s.tol_position),
        tol_normal=as_positive("tol_normal", s.tol_normal),
        seed=int(seed),
        time_budget_s=as_positive("time_budget_s", time_budget_s),
        max_iterations=int(max_iterations),
        max_restarts=int(max_restarts),
        d_min=as_nonnegative("d_min", s.d_min),
        self_d_min=as_nonnegative("self_d_min", s.self_d_min),
        trace=bool(s.trace),
        options=s.options,
        t0=t0,
        callback=callback,
        pad=pad,
    )
    return METHODS[name](problem)


def _pad_contact(robot: ArmHand, name: str, pad_cone: float | None) -> PadContact | None:
    """The rolling pad contact of ``pad_cone`` (``None``: the thesis' point contacts); method
    ``qp``'s alone."""
    if pad_cone is None:
        return None
    if name != "qp":
        raise InputError(
            "pad_cone", f"rolling pad contacts need method 'qp'; method '{name}' has "
            "point contacts only (leave pad_cone None)",
        )  # fmt: skip
    from armhand.ik.contact import PadContact

    return PadContact.of(robot, pad_cone)


def _keywords_as_settings(arguments: dict[str, Any]) -> IKSettings:
    """The :class:`IKSettings` of a call's keywords (``arguments``: its locals)."""
    return IKSettings(**{f.name: arguments[f.name] for f in fields(IKSettings)})


def _check_no_keywords(arguments: dict[str, Any]) -> None:
    """Refuse a call that gives ``settings`` and changes a keyword of it too."""
    given = _changed_keywords(arguments)
    if given:
        raise InputError("settings", "give the settings either as an IKSettings or as "
                         f"keywords, not both (also given: {', '.join(given)})")  # fmt: skip


def _changed_keywords(arguments: dict[str, Any]) -> list[str]:
    """The :class:`IKSettings` fields among ``arguments`` (a call's locals) that differ from
    their defaults."""
    return [f.name for f in fields(IKSettings) if arguments[f.name] != getattr(_DEFAULT, f.name)]
