"""One model type for every arm-hand system: :class:`ArmHand`.

An :class:`ArmHand` holds a Pinocchio model of the physical system (virtual joint locked), the
same model with the **virtual revolute joint at the thumb tip** unlocked (``virtual_model``, for
the arm-thumb closed chain of IK-TFCC, Section 4.5), collision and visual geometry, the fingers
(thumb first), the palm frame, the home configuration and the joint limits.

Kinematic quantities, all in the robot base (world) frame, metres:

* fingertip position ``p_i(q)`` and contact normal ``n_i(q) = R_i(q) n_i^0`` (``n_i^0`` the
  normal in the tip frame; for the Barrett hand the tip frame's y-axis, Appendix B);
* position Jacobian ``J_p,i = dp_i/dq``: the linear rows of the tip frame Jacobian in
  ``LOCAL_WORLD_ALIGNED`` (Pinocchio);
* normal Jacobian ``J_n,i = dn_i/dq``: since ``dn/dt = omega x n``, ``J_n,i = -[n_i]x J_omega,i``
  with ``J_omega,i`` the angular rows of the same frame Jacobian;
* palm pose ``T_hp(q)`` and its 6 x nv Jacobian (linear rows first).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.validation import as_array

if TYPE_CHECKING:
    from robots.configuration import Configuration

__all__ = [
    "Finger",
    "ArmHand",
    "ForwardKinematics",
    "LimitViolation",
    "ObjectDistance",
    "object_distances",
]


@dataclass(frozen=True)
class Finger:
    """A finger of an arm-hand system.

    Attributes:
        name: e.g. ``"thumb"``, ``"finger2"``.
        tip_frame: the Pinocchio frame at the fingertip contact point.
        normal_axis: the contact normal (unit, pointing the way the finger pushes) in the tip frame.
        joints: the finger's own joints, base to tip (names in the physical model).
        pad_radius: radius of the fingertip pad's sphere (m), whose surface passes through the
            contact point with the contact normal as its outward normal there: its centre is
            ``p_i - pad_radius n_i``. A rolling pad contact (:class:`armhand.ik.contact.
            PadContact`) may touch an object anywhere on that sphere within a cone about
            ``n_i``; 0: a point contact only.
    """

    name: str
    tip_frame: str
    normal_axis: tuple[float, float, float]
    joints: tuple[str, ...]
    pad_radius: float = 0.0


@dataclass(frozen=True)
class LimitViolation:
    """A joint value outside its limits (radians)."""

    joint: str
    value: float
    lower: float
    upper: float

    def __str__(self) -> str:
        return f"{self.joint} = {self.value:.4g} is outside [{self.lower:.4g}, {self.upper:.4g}]"


@dataclass
class ForwardKinematics:
    """Palm pose and fingertip positions / normals at one configuration (base frame, metres)."""

    q: FloatArray
    palm: FloatArray
    positions: FloatArray
    normals: FloatArray
    finger_names: tuple[str, ...]

    def to_dict(self, robot: str, joint_names: Sequence[str]) -> dict[str, Any]:
        """The JSON form printed by ``armhand fk --json``."""
        return {
            "robot": robot,
            "joint_names": list(joint_names),
            "q": self.q.tolist(),
            "palm": {"position": self.palm[:3, 3].tolist(), "rotation": self.palm[:3, :3].tolist()},
            "fingertips": [
                {"finger": n, "position": p.tolist(), "normal": v.tolist()}
                for n, p, v in zip(self.finger_names, self.positions, self.normals)
            ],
        }


@dataclass(frozen=True, eq=False)
class ArmHand:
    """An integrated arm-hand system (see the module docstring for the maths).

    Build one with :func:`robots.load`; the constructor takes already-built Pinocchio objects.

    An ``ArmHand`` is an **immutable description**: its fields cannot be reassigned, it holds
    no Pinocchio ``Data`` (nor any other state that a computation changes), and its
    self-collision pairs are configured once, at construction. Every kinematic accessor is a
    thin wrapper over :class:`robots.configuration.Configuration` (a thread's own reusable
    one, :func:`robots.configuration.scratch`), whose values it returns as fresh arrays, so
    threads may share one ``ArmHand``. For several quantities at one ``q`` use a
    ``Configuration`` directly (one pass for all of them). Two ``ArmHand`` objects are equal
    only when they are the same object.

    Attributes:
        name: registry name, e.g. ``"kuka_barrett"``.
        virtual_model: the model with the virtual thumb joint (nq = physical nq + 1).
        virtual_collision_model: collision geometry of ``virtual_model``.
        virtual_visual_model: visual geometry of ``virtual_model``.
        fingers: thumb first.
        palm_frame: frame name of the palm.
        arm_joints: the arm's joints, base to flange.
        virtual_joint: name of the virtual revolute joint at the thumb tip.
        contact_frame: the frame beyond the virtual joint (the thumb contact in the closed chain).
        q_home: home configuration of the physical model (read-only).
        fingertip_geometries: names of collision objects at the fingertips (the contact pads),
            which hand-object collision checks exclude.
        description: one line for ``armhand robots``.
        urdf: the URDF text this system was built from, if it came from one.
        disabled_collision_pairs: the self-collision pairs not checked, ``(a, b, reason)``
            (``None``: found at construction by :func:`robots.collision.configure_self_collision`;
            the virtual model then gets the physical model's active pairs).
        collision_exclusions: self-collision pairs this robot never checks, ``(a, b, reason)``
            (its collision primitives overlap where the real mechanism cannot touch; passed to
            :func:`robots.collision.configure_self_collision`, listed again in
            ``disabled_collision_pairs``).
        ik_self_rows: which of its own pairs a planner's IK keeps apart as distance rows by
            default (the ``qp`` method's ``self_collision`` option: ``False``, ``True``,
            ``"arm"``, ``"wrist"`` or ``"fingers"``; :class:`armhand.ik.limits.
            DistanceLimits`): a robot whose joint limits let the arm fold onto the hand needs
            the wrist's.
        pad_cone: the pad cone (rad) its planner uses by default
            (:meth:`planning.planner.PlannerSettings.for_robot`), where the pads' own links
            leave less free than the planner's default (:func:`robots.pad_cone.free_pad_cone`);
            ``None``: the planner's default, :data:`armhand.ik.contact.PAD_CONE`.
        model, collision_model, visual_model: the physical model (virtual joint locked at 0)
            and its geometry, built at construction.
        virtual_joint_id: the virtual joint's id in ``virtual_model``.
    """

    name: str
    virtual_model: Any
    virtual_collision_model: Any
    virtual_visual_model: Any
    fingers: tuple[Finger, ...]
    palm_frame: str
    arm_joints: tuple[str, ...]
    virtual_joint: str
    contact_frame: str
    q_home: FloatArray
    fingertip_geometries: tuple[str, ...] = ()
    description: str = ""
    urdf: str | None = None
    disabled_collision_pairs: tuple[tuple[str, str, str], ...] | None = None
    collision_exclusions: tuple[tuple[str, str, str], ...] = ()
    ik_self_rows: bool | str = False
    pad_cone: float | None = None
    model: Any = field(init=False, repr=False)
    collision_model: Any = field(init=False, repr=False)
    visual_model: Any = field(init=False, repr=False)
    virtual_joint_id: int = field(init=False, repr=False)

    def __post_init__(self) -> None:
        import pinocchio as pin

        def put(name: str, value: Any) -> None:  # frozen: set once, here
            object.__setattr__(self, name, value)

        vm = self.virtual_model
        put("virtual_joint_id", int(vm.getJointId(self.virtual_joint)))
        if self.virtual_joint_id >= vm.njoints:
            raise InputError("virtual_joint", f"no joint named '{self.virtual_joint}'")
        model, (collision_model, visual_model) = pin.buildReducedModel(
            vm,
            [self.virtual_collision_model, self.virtual_visual_model],
            [self.virtual_joint_id],
            pin.neutral(vm),
        )
        put("model", model)
        put("collision_model", collision_model)
        put("visual_model", visual_model)
        # Self-collision pairs are part of the description: configured here, once, on the
        # physical model, and the virtual model checks exactly the same pairs (by name).
        from robots.collision import configure_self_collision, copy_collision_pairs

        disabled: Sequence[tuple[str, str, str]] = (
            configure_self_collision(model, collision_model, exclude=self.collision_exclusions)
            if self.disabled_collision_pairs is None
            else self.disabled_collision_pairs
        )
        put("disabled_collision_pairs", tuple((str(a), str(b), str(r)) for a, b, r in disabled))
        copy_collision_pairs(collision_model, self.virtual_collision_model)
        q_home = self.check_q(self.q_home, "q_home").copy()
        q_home.setflags(write=False)
        put("q_home", q_home)
        for f in self.fingers:
            self._frame_id(model, f.tip_frame)
        self._frame_id(model, self.palm_frame)

    # ------------------------------------------------------------------------------ basics
    @staticmethod
    def _frame_id(model: Any, name: str) -> int:
        if not model.existFrame(name):
            raise InputError("frame", f"the model has no frame '{name}'")
        return int(model.getFrameId(name))

    @property
    def nq(self) -> int:
        """Number of configuration variables of the physical system."""
        return int(self.model.nq)

    @property
    def joint_names(self) -> list[str]:
        """Names of the actuated joints in configuration order (mimic joints excluded)."""
        m = self.model
        named = [
            (m.joints[j].idx_q, m.names[j])
            for j in range(1, m.njoints)
            if m.joints[j].nq > 0 and "Mimic" not in m.joints[j].shortname()
        ]
        return [n for _, n in sorted(named)]

    @property
    def lower(self) -> FloatArray:
        """Lower joint limits (rad)."""
        return np.array(self.model.lowerPositionLimit, dtype=float)

    @property
    def upper(self) -> FloatArray:
        """Upper joint limits (rad)."""
        return np.array(self.model.upperPositionLimit, dtype=float)

    @property
    def thumb(self) -> Finger:
        """The thumb (the first finger)."""
        return self.fingers[0]

    @property
    def virtual_joint_names(self) -> list[str]:
        """Names of the actuated joints of ``virtual_model`` in its configuration order."""
        m = self.virtual_model
        named = [
            (m.joints[j].idx_q, m.names[j])
            for j in range(1, m.njoints)
            if m.joints[j].nq > 0 and "Mimic" not in m.joints[j].shortname()
        ]
        return [n for _, n in sorted(named)]

    def start_configuration(self, q0: ArrayLike | None, field_name: str = "q0") -> FloatArray:
        """A solver's own copy of its start: ``q0`` checked (:meth:`check_q`, naming
        ``field_name``), or :attr:`q_home` when ``q0`` is ``None``."""
        return self.q_home.copy() if q0 is None else self.check_q(q0, field_name).copy()

    def check_q(self, q: ArrayLike, field_name: str = "q", virtual: bool = False) -> FloatArray:
        """``q`` as a finite vector of shape ``(nq,)`` (``virtual``: of ``virtual_model``, nq + 1).

        The one configuration check of every accessor: a wrong shape, a value that is not a
        number, NaN or infinity raises an :class:`InputError` naming ``field_name``, the expected
        and the given shape and the joints in order.
        """
        n = int(self.virtual_model.nq if virtual else self.model.nq)
        arr = as_array(field_name, q)  # numbers only (names the field otherwise)
        if arr.shape != (n,):
            names = self.virtual_joint_names if virtual else self.joint_names
            model = f"{self.name}'s virtual-joint model" if virtual else self.name
            raise InputError(
                field_name,
                f"expected shape ({n},), the {n} joint values of {model} ({', '.join(names)}), "
                f"got shape {tuple(arr.shape)}",
            )
        return arr

    def limit_violations(self, q: ArrayLike, tol: float = 1e-9) -> list[LimitViolation]:
        """The joints of ``q`` outside their limits (by more than ``tol``), in joint order."""
        qv = self.check_q(q)
        lo, hi = self.lower, self.upper
        outside = np.flatnonzero((qv < lo - tol) | (qv > hi + tol))
        if outside.size == 0:
            return []
        names = self.joint_names
        return [LimitViolation(names[k], float(qv[k]), float(lo[k]), float(hi[k])) for k in outside]

    def within_limits(self, q: ArrayLike, tol: float = 1e-9) -> bool:
        """True when every joint value lies within its limits (inclusive, up to ``tol``)."""
        return not self.limit_violations(q, tol)

    def random_configuration(self, rng: np.random.Generator) -> FloatArray:
        """A configuration drawn uniformly within the joint limits."""
        return rng.uniform(self.lower, self.upper)

    # -------------------------------------------------------------------------- kinematics
    def _at(self, q: ArrayLike, field_name: str = "q", virtual: bool = False) -> Configuration:
        """The calling thread's accessor :class:`Configuration`, moved to ``q`` (checked
        first, so that a bad ``q`` names the joints)."""
        from robots.configuration import scratch

        c = scratch(self, virtual, "accessors")
        c.update(self.check_q(q, field_name, virtual))
        return c

    def forward_kinematics(self, q: ArrayLike) -> ForwardKinematics:
        """Palm pose, fingertip positions and contact normals at ``q``."""
        c = self._at(q)
        return ForwardKinematics(
            q=np.array(c.q),
            palm=np.array(c.palm_pose),
            positions=np.array(c.positions),
            normals=np.array(c.normals),
            finger_names=tuple(f.name for f in self.fingers),
        )

    def fingertip_positions(self, q: ArrayLike) -> FloatArray:
        """``(F, 3)`` fingertip positions, thumb first."""
        return np.array(self._at(q).positions)

    def fingertip_normals(self, q: ArrayLike) -> FloatArray:
        """``(F, 3)`` unit contact normals (the push directions), thumb first."""
        return np.array(self._at(q).normals)

    def palm_pose(self, q: ArrayLike) -> FloatArray:
        """4x4 palm pose in the base frame."""
        return np.array(self._at(q).palm_pose)

    def frame_pose(self, q: ArrayLike, frame: str) -> FloatArray:
        """4x4 pose of any frame of the physical model."""
        return np.array(self._at(q).frame_pose(frame))

    def frame_jacobian(self, q: ArrayLike, frame: str) -> FloatArray:
        """6 x nv Jacobian (linear rows, then angular) of ``frame`` in LOCAL_WORLD_ALIGNED."""
        return np.array(self._at(q).frame_jacobian(frame))

    def fingertip_jacobians(self, q: ArrayLike) -> FloatArray:
        """``(F, 3, nv)`` position Jacobians ``dp_i/dq`` of the fingertips."""
        return np.array(self._at(q).position_jacobians)

    def normal_jacobians(self, q: ArrayLike) -> FloatArray:
        """``(F, 3, nv)`` normal Jacobians ``dn_i/dq = -[n_i]x J_omega,i``."""
        return np.array(self._at(q).normal_jacobians)

    def palm_jacobian(self, q: ArrayLike) -> FloatArray:
        """6 x nv palm Jacobian (LOCAL_WORLD_ALIGNED: linear velocity of the palm origin first)."""
        return np.array(self._at(q).palm_jacobian)

    # ------------------------------------------------------------------- virtual-joint model
    def to_virtual(self, q: ArrayLike, virtual_angle: float = 0.0) -> FloatArray:
        """The configuration of ``virtual_model`` for physical ``q`` and a virtual-joint angle."""
        qv = self.check_q(q)
        vm = self.virtual_model
        k = vm.joints[self.virtual_joint_id].idx_q
        return np.concatenate([qv[:k], [float(virtual_angle)], qv[k:]])

    def from_virtual(self, qv: ArrayLike) -> tuple[FloatArray, float]:
        """Split a ``virtual_model`` configuration into (physical q, virtual-joint angle)."""
        x = self.check_q(qv, "q_virtual", virtual=True)
        k = self.virtual_model.joints[self.virtual_joint_id].idx_q
        return np.concatenate([x[:k], x[k + 1 :]]), float(x[k])

    def virtual_frame_pose(self, q_virtual: ArrayLike, frame: str) -> FloatArray:
        """4x4 pose of ``frame`` in ``virtual_model`` at ``q_virtual`` (nq + 1 values)."""
        return np.array(self._at(q_virtual, "q_virtual", virtual=True).frame_pose(frame))

    def virtual_frame_jacobian(self, q_virtual: ArrayLike, frame: str) -> FloatArray:
        """6 x (nv + 1) LOCAL_WORLD_ALIGNED Jacobian of ``frame`` in ``virtual_model``.

        For the closed arm-thumb chain (IK-TFCC, (4.22)-(4.24)) use ``frame =
        self.contact_frame``: its column of the virtual joint is the rotation about the thumb's
        contact normal.
        """
        return np.array(self._at(q_virtual, "q_virtual", virtual=True).frame_jacobian(frame))

    # ---------------------------------------------------------------------------- collisions
    def _placed_geometry(self, q: ArrayLike) -> Any:
        """A new ``GeometryData`` with every collision object placed at ``q``."""
        import pinocchio as pin

        c = self._at(q)
        gdata = pin.GeometryData(self.collision_model)
        pin.updateGeometryPlacements(c.model, c.data, self.collision_model, gdata)
        return gdata

    def self_collisions(self, q: ArrayLike) -> list[tuple[str, str]]:
        """Pairs of collision objects in contact at ``q`` (after the disabled pairs)."""
        import pinocchio as pin

        gm = self.collision_model
        gdata = self._placed_geometry(q)
        pin.computeCollisions(gm, gdata, False)
        hits = []
        for k, cp in enumerate(gm.collisionPairs):
            if gdata.collisionResults[k].isCollision():
                a = gm.geometryObjects[cp.first].name
                b = gm.geometryObjects[cp.second].name
                hits.append((a, b))
        return hits

    def min_self_distance(self, q: ArrayLike) -> float:
        """Smallest distance (m) between any active collision pair at ``q`` (< 0: penetration)."""
        import pinocchio as pin

        gdata = self._placed_geometry(q)
        pin.computeDistances(self.collision_model, gdata)
        return float(min(r.min_distance for r in gdata.distanceResults))

    def object_distances(
        self,
        q: ArrayLike,
        geometry: Any,
        T_object: ArrayLike | None = None,
        exclude_fingertips: bool = True,
    ) -> list[ObjectDistance]:
        """Hand/arm-object distances at ``q`` (see :func:`object_distances`)."""
        return object_distances(self, q, geometry, T_object, exclude_fingertips)

    def geometry_placements(self, q: ArrayLike) -> list[FloatArray]:
        """World poses (4x4) of every collision object at ``q``."""
        return [M.homogeneous.copy() for M in self._placed_geometry(q).oMg]


@dataclass
class ObjectDistance:
    """Distance from one robot collision object to an object (negative: penetration depth)."""

    geometry: str
    distance: float
    point_robot: FloatArray
    point_object: FloatArray


def object_distances(
    robot: ArmHand,
    q: ArrayLike,
    geometry: Any,
    T_object: ArrayLike | None = None,
    exclude_fingertips: bool = True,
) -> list[ObjectDistance]:
    """Distances (coal) from every robot collision object to ``geometry`` at ``T_object``.

    Args:
        robot: the arm-hand system.
        q: its configuration.
        geometry: a coal collision geometry (e.g. from
            :meth:`armhand.core.objects.ObjectModel.to_coal`).
        T_object: 4x4 pose of the object in the base frame (identity: the geometry is in base
            coordinates already).
        exclude_fingertips: skip the fingertip pads (the intended contacts).

    Returns:
        One :class:`ObjectDistance` per robot geometry, in the collision model's order.
    """
    import coal

    placements = robot.geometry_placements(q)
    To = np.eye(4) if T_object is None else as_array("T_object", T_object, (4, 4))
    tf_o = coal.Transform3s(To[:3, :3], To[:3, 3])
    skip = set(robot.fingertip_geometries) if exclude_fingertips else set()
    req = coal.DistanceRequest()
    out = []
    for obj, M in zip(robot.collision_model.geometryObjects, placements):
        if obj.name in skip:
            continue
        res = coal.DistanceResult()
        d = coal.distance(obj.geometry, coal.Transform3s(M[:3, :3], M[:3, 3]), geometry, tf_o,
                          req, res)  # fmt: skip
        out.append(ObjectDistance(str(obj.name), float(d), np.array(res.getNearestPoint1()),
                                  np.array(res.getNearestPoint2())))  # fmt: skip
    return out
