"""One IK problem as every method sees it (:class:`IKProblem`), the method registry, and the
helpers that every method shares: the reach test and the result builder.

A method is a function ``method(problem: IKProblem) -> IKResult`` registered under a name with
:func:`register_method`; :func:`armhand.ik.solve.solve_ik` validates the input, builds the
problem and calls the method by name. The thesis' solvers (HIK-ArmHand, IK-TFCC, DLS, EDLM)
register themselves the same way.
"""

from __future__ import annotations

import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.status import CONVERGED, LOCAL_MINIMUM
from armhand.ik.result import IKResult, PhaseTrace
from armhand.ik.targets import GraspTarget

if TYPE_CHECKING:
    from armhand.ik.contact import PadContact
    from robots.arm_hand import ArmHand
    from robots.configuration import Configuration
    from robots.environment import Environment

__all__ = ["IKProblem", "IKMethod", "METHODS", "PREPARE", "register_method", "reach_bounds"]


IKMethod = Callable[["IKProblem"], IKResult]

#: name -> method; filled by :func:`register_method`
METHODS: dict[str, IKMethod] = {}


#: name -> a one-off preparation run before a method's first solve's clock starts (e.g.
#: loading compiled kernels); filled by :func:`register_method`'s ``prepare``
PREPARE: dict[str, Callable[[], None]] = {}

#: name -> the method's own caps ``(max_iterations, time_budget_s)``, used where
#: :func:`armhand.ik.solve.solve_ik` is given none; filled by :func:`register_method`
CAPS: dict[str, tuple[int, float]] = {}


def register_method(
    name: str,
    prepare: Callable[[], None] | None = None,
    max_iterations: int = 200,
    time_budget_s: float = 1.0,
) -> Callable[[IKMethod], IKMethod]:
    """Decorator: register ``method`` under ``name`` for :func:`armhand.ik.solve.solve_ik`.

    ``prepare`` (optional) runs before every solve's time budget starts; it should return at
    once after its first call (a one-off load, such as a compiled kernel's).
    ``max_iterations`` and ``time_budget_s`` are the method's own caps (the thesis' solvers:
    10,000 iterations, Section 4.7), used when the caller gives none.
    """

    def deco(fn: IKMethod) -> IKMethod:
        METHODS[name] = fn
        CAPS[name] = (int(max_iterations), float(time_budget_s))
        if prepare is not None:
            PREPARE[name] = prepare
        return fn

    return deco


@dataclass(frozen=True)
class IKProblem:
    """Everything a method needs (already validated by :func:`armhand.ik.solve.solve_ik`).

    Attributes:
        robot: the arm-hand system.
        targets: one contact point and push direction per finger, thumb first.
        q0: the start configuration (physical model).
        environment: table and objects (``None``: no distance constraints).
        tol_position: success tolerance on every finger's position error (m).
        tol_normal: success tolerance on every finger's normal angle (rad).
        seed: seed of the random restarts (the same seed, the same result).
        time_budget_s: wall-time budget of the whole solve, restarts included (s).
        max_iterations: iteration cap of one attempt (all phases together).
        max_restarts: random restarts allowed after the first attempt (0: none).
        d_min: smallest allowed robot-obstacle distance (m; with an environment).
        self_d_min: smallest allowed distance of an active self-collision pair (m; with an
            environment).
        trace: record each phase's configurations.
        callback: called as ``callback(configuration, phase)`` at the start of each phase and
            after each of its iterations (method ``qp``; see :func:`armhand.ik.solve.solve_ik`).
        options: method-specific settings (e.g. the thesis' damping factors).
        pad: rolling contacts on the fingertip pads (:class:`armhand.ik.contact.PadContact`;
            method ``qp``); ``None``: the thesis' point contacts.
        t0: ``time.perf_counter()`` at the start of the solve.
    """

    robot: ArmHand
    targets: GraspTarget
    q0: FloatArray
    environment: Environment | None = None
    tol_position: float = 0.005
    tol_normal: float = float(np.deg2rad(3.0))
    seed: int = 0
    time_budget_s: float = 1.0
    max_iterations: int = 200
    max_restarts: int = 50
    d_min: float = 0.005
    self_d_min: float = 0.001
    trace: bool = False
    options: dict[str, Any] | None = None
    t0: float = 0.0
    callback: Callable[[Configuration, str], None] | None = None
    pad: PadContact | None = None

    def contact_errors(
        self, positions: FloatArray, normals: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Per finger: the position error (m) and the normal error (rad) that the tolerances
        are on, and the angle between the fingertip normal and its push direction (rad).
        Point contacts: ``||p_i - p_id||`` and the angle twice; pad contacts:
        :meth:`armhand.ik.contact.PadContact.errors`."""
        if self.pad is not None:
            return self.pad.errors(self.targets, positions, normals)
        pos, ang = self.targets.errors(positions, normals)
        return pos, ang, ang

    @property
    def deadline(self) -> float:
        """``time.perf_counter()`` value at which the budget runs out."""
        return self.t0 + self.time_budget_s

    def out_of_time(self) -> bool:
        """True once the time budget is spent."""
        return time.perf_counter() >= self.deadline

    @cached_property
    def unreachable(self) -> str:
        """Why some target point is beyond its finger's reach (empty when none is)."""
        roots, bounds = reach_bounds(self.robot)
        for i, (p, o, b) in enumerate(zip(self.targets.points, roots, bounds)):
            dist = float(np.linalg.norm(p - o))
            if dist > b:
                name = self.robot.fingers[i].name
                return (
                    f"{name}'s target is {dist:.3f} m from the arm's first joint, beyond its "
                    f"reach of at most {b:.3f} m"
                )
        return ""

    def result(
        self,
        method: str,
        q: FloatArray,
        virtual_angle: float,
        status: str,
        iterations: int,
        restarts: int,
        trace: tuple[PhaseTrace, ...] = (),
        reason: str = "",
        require_limits: bool = True,
        configuration: Configuration | None = None,
    ) -> IKResult:
        """The :class:`IKResult` at physical ``q``: errors and distances measured here.

        ``success`` is true when every finger is within tolerance and (``require_limits``)
        ``q`` lies within the joint limits and, with an environment, every robot-obstacle pair
        is ``>= d_min`` apart (a fingertip's contact pairs, the pads among them with pad
        contacts: ``>= contact_d_min``, :class:`armhand.ik.limits.DistanceLimits`) and every
        active self-collision pair ``>= self_d_min`` (``min_distances["self"]``);
        a ``"converged"`` status that fails this check becomes ``"local_minimum"``.
        ``configuration``: a physical :class:`Configuration` of the robot that may be reused
        for the measurement (it is moved to ``q``); default a new one.
        """
        from robots.configuration import Configuration

        if configuration is None:
            c = Configuration(self.robot, q)
        else:  # a physical configuration of the method's to reuse (moved to q)
            c = configuration
            c.update(q)
        pos, ang, raw = self.contact_errors(c.positions, c.normals)
        ok = bool(np.all(pos <= self.tol_position) and np.all(ang <= self.tol_normal))
        min_d: dict[str, float] = {}
        clear = True
        if self.environment is not None:
            from armhand.ik.limits import DistanceLimits
            from robots.self_distance import self_distances

            # each pair against its own bound (d_min; a fingertip's contact pairs theirs, the
            # pads among them with pad contacts), from one pass over the pairs
            limits = DistanceLimits(
                self.environment, self.d_min, self_d_min=self.self_d_min,
                include_pads=self.pad is not None,
            )  # fmt: skip
            pads = set(self.robot.fingertip_geometries)
            for d in limits.distances(c):
                clear = clear and d.distance >= limits.bound(d) - 1e-9
                if not (d.contact_link and d.geometry in pads):  # a pad on an object: a contact
                    min_d[d.obstacle] = min(min_d.get(d.obstacle, np.inf), d.distance)
            own = self_distances(c, tolerance=self.environment.tolerance)
            min_d["self"] = min((e.distance for e in own), default=np.inf)
            clear = clear and min_d["self"] >= self.self_d_min - 1e-9
        inside = self.robot.within_limits(q, 1e-9)
        if require_limits:
            ok = ok and inside and clear
        if status == CONVERGED and not ok:
            status = LOCAL_MINIMUM
        return IKResult(
            success=ok and status == CONVERGED,
            status=status,
            q=np.asarray(q, dtype=float).copy(),
            virtual_angle=float(virtual_angle),
            position_errors_m=pos,
            normal_errors_rad=ang,
            contact_angles_rad=raw,
            pad_cone_rad=None if self.pad is None else self.pad.cone,
            iterations=int(iterations),
            restarts=int(restarts),
            time_s=time.perf_counter() - self.t0,
            method=method,
            min_distances=min_d,
            trace=trace,
            reason=reason,
            within_limits=inside,
        )


#: id(robot) -> (a weak reference to the robot, its reach bounds)
_REACH: dict[int, tuple[weakref.ref[Any], tuple[FloatArray, FloatArray]]] = {}


def reach_bounds(robot: ArmHand) -> tuple[FloatArray, FloatArray]:
    """:func:`_reach_bounds`, computed once per robot (an immutable description; read-only
    arrays)."""
    entry = _REACH.get(id(robot))
    if entry is not None and entry[0]() is robot:
        return entry[1]
    roots, bounds = _reach_bounds(robot)
    roots.setflags(write=False)
    bounds.setflags(write=False)
    _REACH[id(robot)] = (weakref.ref(robot), (roots, bounds))
    return roots, bounds


def _reach_bounds(robot: ArmHand) -> tuple[FloatArray, FloatArray]:
    """Per finger: the fixed origin of its chain's first joint and an upper bound on the
    distance from it to the contact point over **all** configurations.

    Each joint's origin is fixed in its parent's body, so ``|o_j - o_parent(j)|`` is the
    constant ``|jointPlacement_j.translation|``; by the triangle inequality the contact point is
    never farther from the first joint's origin than the sum of these lengths along the chain
    plus the tip frame's offset from its joint.
    """
    import pinocchio as pin

    m = robot.model
    data = m.createData()
    pin.forwardKinematics(m, data, pin.neutral(m))
    roots, bounds = [], []
    for f in robot.fingers:
        frame = m.frames[m.getFrameId(f.tip_frame)]
        total = float(np.linalg.norm(frame.placement.translation))
        j = int(frame.parentJoint)
        while m.parents[j] != 0:
            total += float(np.linalg.norm(m.jointPlacements[j].translation))
            j = int(m.parents[j])
        roots.append(np.array(data.oMi[j].translation))
        bounds.append(total)
    return np.array(roots), np.array(bounds)
