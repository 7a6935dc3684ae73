"""One configuration of an arm-hand system, with its kinematics computed in one Pinocchio pass.

A :class:`Configuration` holds a robot, a joint vector ``q`` of either its physical model or its
virtual model (the model with the revolute joint at the thumb tip, Section 4.5), and its own
Pinocchio ``Data``. :meth:`Configuration.update` runs the forward kinematics and
``updateFramePlacements`` once, and ``computeJointJacobians`` once on the first request for any
Jacobian of that pass; every quantity below is then read from that data without recomputing the
kinematics (the shape of pink's ``Configuration``). What the configurations of one model share
(frame ids, column maps) is read from the model once per robot.

All quantities are in the robot base (world) frame, metres, and every Jacobian is taken in
Pinocchio's ``LOCAL_WORLD_ALIGNED`` convention (linear rows = velocity of the frame origin, angular
rows = angular velocity, both in world axes):

* fingertip position ``p_i(q)``, rotation ``R_i(q)``, contact normal ``n_i = R_i n_i^0``;
* position Jacobian ``J_p,i = dp_i/dq`` and angular Jacobian ``J_w,i``;
* normal Jacobian ``J_n,i = dn_i/dq = -[n_i]x J_w,i`` (since ``dn/dt = w x n``);
* palm pose ``T_hp`` and its 6 x nv Jacobian; the pose and Jacobian of any frame;
* the Jacobian of any point fixed to a joint's body: ``J_p(x) = J_v,j - [x - o_j]x J_w,j``
  (``o_j`` the joint origin), which the distance constraints of
  :class:`robots.environment.Environment` use at the witness points.

Column maps name which columns of a Jacobian (entries of ``dq``) belong to each finger, to the arm
and, in the virtual model, to the virtual joint (read from the model, never assumed).
"""

from __future__ import annotations

import threading
import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.frames import skew
from armhand.core.validation import as_array

if TYPE_CHECKING:
    from robots.arm_hand import ArmHand

__all__ = ["Configuration", "scratch", "warm_up"]


def _joint_columns(model: Any, name: str) -> tuple[int, ...]:
    """The velocity columns that joint ``name`` moves (a mimic joint: its primary's column)."""
    if not model.existJointName(name):
        raise InputError("joint", f"the model has no joint '{name}'")
    joint = model.joints[int(model.getJointId(name))]
    if joint.nv > 0:
        return tuple(range(joint.idx_v, joint.idx_v + joint.nv))
    return (int(joint.idx_v),)


@njit(cache=True)
def _normal_jacobians(N, J6):  # type: ignore[no-untyped-def]
    """``J_n,i = -[n_i]x J_w,i``: column ``c`` is ``J_w,i[:, c] x n_i`` (``J6`` the tips'
    6 x nv Jacobians, angular rows last)."""
    F, _, nv = J6.shape
    Jn = np.empty((F, 3, nv))
    for f in range(F):
        n0, n1, n2 = N[f, 0], N[f, 1], N[f, 2]
        for c in range(nv):
            w0, w1, w2 = J6[f, 3, c], J6[f, 4, c], J6[f, 5, c]
            Jn[f, 0, c] = w1 * n2 - w2 * n1
            Jn[f, 1, c] = w2 * n0 - w0 * n2
            Jn[f, 2, c] = w0 * n1 - w1 * n0
    return Jn


def kernel_calls() -> list[tuple[Any, tuple[Any, ...]]]:
    """The compiled helper with arguments of the types a pass gives it (numba compiles per
    type: the normals are read-only)."""
    N = np.zeros((1, 3))
    N.setflags(write=False)
    return [(_normal_jacobians, (N, np.zeros((1, 6, 1))))]


def warm_up() -> None:
    """Load the compiled helper (:func:`kernel_calls`), so that no solve's clock pays for it."""
    for kernel, args in kernel_calls():
        kernel(*args)


@dataclass(frozen=True)
class _Layout:
    """What a model's configurations share: frame ids, column maps, sizes (read once)."""

    nq: int
    tip_ids: tuple[int, ...]
    normals0: FloatArray
    palm_id: int
    finger_columns: tuple[tuple[int, ...], ...]
    arm_columns: tuple[int, ...]
    virtual_column: int | None
    virtual_q_index: int
    frame_ids: dict[str, int]


#: (id(robot), virtual) -> (a weak reference to the robot, its layout)
_LAYOUTS: dict[tuple[int, bool], tuple[weakref.ref[Any], _Layout]] = {}


def _layout(robot: ArmHand, virtual: bool) -> _Layout:
    """The layout of ``robot``'s physical or virtual model, built on first use (``ArmHand``
    is an immutable description, so it stays valid while the robot lives)."""
    key = (id(robot), virtual)
    entry = _LAYOUTS.get(key)
    if entry is not None and entry[0]() is robot:
        return entry[1]
    model = robot.virtual_model if virtual else robot.model

    def fid(name: str) -> int:
        if not model.existFrame(name):
            raise InputError("frame", f"the model has no frame '{name}'")
        return int(model.getFrameId(name))

    virtual_column: int | None = None
    virtual_q_index = -1
    if virtual:
        (virtual_column,) = _joint_columns(model, robot.virtual_joint)
        virtual_q_index = int(model.joints[int(model.getJointId(robot.virtual_joint))].idx_q)
    normals0 = np.array([f.normal_axis for f in robot.fingers], dtype=float)
    normals0.setflags(write=False)
    lay = _Layout(
        nq=int(model.nq),
        tip_ids=tuple(fid(f.tip_frame) for f in robot.fingers),
        normals0=normals0,
        palm_id=fid(robot.palm_frame),
        finger_columns=tuple(
            tuple(sorted({c for j in f.joints for c in _joint_columns(model, j)}))
            for f in robot.fingers
        ),
        arm_columns=tuple(c for j in robot.arm_joints for c in _joint_columns(model, j)),
        virtual_column=virtual_column,
        virtual_q_index=virtual_q_index,
        frame_ids={},
    )
    _LAYOUTS[key] = (weakref.ref(robot), lay)
    return lay


class Configuration:
    """An arm-hand system at one joint vector (see the module docstring for the maths).

    Args:
        robot: the arm-hand system.
        q: joint vector of the physical model (``robot.nq`` values) or, with ``virtual=True``, of
            ``robot.virtual_model`` (one more value: the virtual joint's angle).
        virtual: which model ``q`` belongs to.

    Attributes:
        robot: the system.
        virtual: whether this is a configuration of the virtual model.
        model: the Pinocchio model in use (``robot.model`` or ``robot.virtual_model``).
        data: this configuration's own Pinocchio data (never shared with ``robot``).
    """

    def __init__(self, robot: ArmHand, q: ArrayLike, virtual: bool = False) -> None:
        self.robot = robot
        self.virtual = bool(virtual)
        self.model = robot.virtual_model if self.virtual else robot.model
        self.data = self.model.createData()
        lay = _layout(robot, self.virtual)
        self._layout = lay
        self._frame_ids = lay.frame_ids
        self._tip_ids = lay.tip_ids
        self._normals0 = lay.normals0
        self._palm_id = lay.palm_id
        self._finger_columns = lay.finger_columns
        self._arm_columns = lay.arm_columns
        self._virtual_column = lay.virtual_column
        self._virtual_q_index = lay.virtual_q_index
        self._gdata: Any = None
        self._gdata_fresh = False
        self._gtf: FloatArray | None = None
        self.update(q)

    # ---------------------------------------------------------------------------- the pass
    def update(self, q: ArrayLike) -> None:
        """Set ``q`` and recompute the pass (raises on a bad ``q``).

        The forward kinematics and the frame placements run at once (positions, rotations,
        normals, poses); the joint Jacobians (``computeJointJacobians``) on the first access
        to any Jacobian of this pass, so that a configuration whose Jacobians are never asked
        for (a line-search trial) does not pay for them. The values are the same either way.

        Every array this configuration hands out is a **read-only** array of the current
        pass (no copy): an update builds new arrays, so one taken before stays as it was.
        """
        import pinocchio as pin

        lay = self._layout
        if (
            type(q) is np.ndarray
            and q.dtype == np.float64
            and q.shape == (lay.nq,)
            and np.isfinite(q).all()
        ):
            qv = q.copy()
        else:
            field = "q_virtual" if self.virtual else "q"
            qv = as_array(field, q, (lay.nq,)).copy()
        qv.setflags(write=False)
        pin.forwardKinematics(self.model, self.data, qv)
        pin.updateFramePlacements(self.model, self.data)
        self._q = qv
        oMf = self.data.oMf
        F = len(lay.tip_ids)
        P = np.empty((F, 3))
        R = np.empty((F, 3, 3))
        for k, i in enumerate(lay.tip_ids):
            M = oMf[i]
            P[k] = M.translation
            R[k] = M.rotation
        N = R @ lay.normals0[:, :, None]
        N = N.reshape(F, 3)
        for a in (P, R, N):
            a.setflags(write=False)
        self._positions, self._rotations, self._normals = P, R, N
        self._jacobians_done = False
        self._frames: dict[int, tuple[FloatArray, FloatArray | None]] = {}
        self._gdata_fresh = False  # the placements follow on the next geometry access
        self._gtf = None

    def _jacobians(self) -> None:
        """The joint Jacobians of this pass and the fingertips' (once per pass)."""
        import pinocchio as pin

        if self._jacobians_done:
            return
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, self._q)
        F = len(self._tip_ids)
        J6 = np.empty((F, 6, model.nv))
        lwa = pin.LOCAL_WORLD_ALIGNED
        for k, i in enumerate(self._tip_ids):
            J6[k] = pin.getFrameJacobian(model, data, i, lwa)
        Jw = J6[:, 3:, :]
        Jn = _normal_jacobians(self._normals, J6)
        self._jp, self._jw, self._jn = J6[:, :3, :], Jw, Jn
        for a in (J6, Jn, self._jp, self._jw):
            a.setflags(write=False)
        self._jacobians_done = True

    # ----------------------------------------------------------------------------- basics
    @property
    def q(self) -> FloatArray:
        """The joint vector (read-only)."""
        return self._q

    @property
    def nv(self) -> int:
        """Number of velocity variables (columns of every Jacobian)."""
        return int(self.model.nv)

    @property
    def physical_q(self) -> FloatArray:
        """The physical joint vector (the virtual joint's entry removed, if any; a copy)."""
        if not self.virtual:
            return self._q.copy()
        return self.robot.from_virtual(self._q)[0]

    @property
    def virtual_angle(self) -> float:
        """The virtual joint's angle (0 for a physical configuration: the joint is locked)."""
        if not self.virtual:
            return 0.0
        return float(self._q[self._virtual_q_index])

    def frame_id(self, name: str) -> int:
        """Id of frame ``name`` in this configuration's model."""
        fid = self._frame_ids.get(name)
        if fid is None:
            if not self.model.existFrame(name):
                raise InputError("frame", f"the model has no frame '{name}'")
            fid = self._frame_ids[name] = int(self.model.getFrameId(name))
        return fid

    # ---------------------------------------------------------------------- column maps
    def finger_columns(self, finger: int) -> tuple[int, ...]:
        """Columns of finger ``finger``'s own joints (KUKA-Barrett: ``ab`` in fingers 2 and 3)."""
        return self._finger_columns[finger]

    @property
    def arm_columns(self) -> tuple[int, ...]:
        """Columns of the arm's joints, base to flange."""
        return self._arm_columns

    @property
    def hand_columns(self) -> tuple[int, ...]:
        """Columns of every finger's joints, sorted (a joint shared by fingers once)."""
        return tuple(sorted({k for cols in self._finger_columns for k in cols}))

    @property
    def virtual_column(self) -> int | None:
        """Column of the virtual thumb joint (``None`` in a physical configuration)."""
        return self._virtual_column

    # ----------------------------------------------------------------------- fingertips
    @property
    def positions(self) -> FloatArray:
        """``(F, 3)`` fingertip contact points, thumb first (read-only)."""
        return self._positions

    @property
    def rotations(self) -> FloatArray:
        """``(F, 3, 3)`` fingertip frame rotations (read-only)."""
        return self._rotations

    @property
    def normals(self) -> FloatArray:
        """``(F, 3)`` unit contact normals (the push directions), thumb first (read-only)."""
        return self._normals

    @property
    def position_jacobians(self) -> FloatArray:
        """``(F, 3, nv)`` ``J_p,i = dp_i/dq`` (read-only)."""
        self._jacobians()
        return self._jp

    @property
    def angular_jacobians(self) -> FloatArray:
        """``(F, 3, nv)`` angular-velocity Jacobians ``J_w,i`` of the tip frames (read-only)."""
        self._jacobians()
        return self._jw

    @property
    def normal_jacobians(self) -> FloatArray:
        """``(F, 3, nv)`` ``J_n,i = dn_i/dq = -[n_i]x J_w,i`` (read-only)."""
        self._jacobians()
        return self._jn

    # ------------------------------------------------------------------ palm and frames
    @property
    def palm_pose(self) -> FloatArray:
        """4x4 palm pose (read-only)."""
        return self._frame(self._palm_id, False)[0]

    @property
    def palm_jacobian(self) -> FloatArray:
        """6 x nv palm Jacobian (linear rows first; read-only)."""
        return self._frame_jacobian(self._palm_id)

    def frame_pose(self, name: str) -> FloatArray:
        """4x4 pose of frame ``name`` (read-only)."""
        return self._frame(self.frame_id(name), False)[0]

    def frame_jacobian(self, name: str) -> FloatArray:
        """6 x nv Jacobian of frame ``name`` (linear rows first; read-only)."""
        return self._frame_jacobian(self.frame_id(name))

    def _frame(self, fid: int, jacobian: bool) -> tuple[FloatArray, FloatArray | None]:
        """The frame's pose (and Jacobian when asked), computed once per pass."""
        import pinocchio as pin

        entry = self._frames.get(fid)
        if entry is None or (jacobian and entry[1] is None):
            T = entry[0] if entry is not None else np.array(self.data.oMf[fid].homogeneous)
            T.setflags(write=False)
            J = None
            if jacobian:
                self._jacobians()
                J = np.array(
                    pin.getFrameJacobian(self.model, self.data, fid, pin.LOCAL_WORLD_ALIGNED)
                )
                J.setflags(write=False)
            entry = self._frames[fid] = (T, J)
        return entry

    def _frame_jacobian(self, fid: int) -> FloatArray:
        J = self._frame(fid, True)[1]
        assert J is not None
        return J

    def point_jacobian(self, joint_id: int, point: ArrayLike) -> FloatArray:
        """3 x nv Jacobian of the world point ``point`` fixed to joint ``joint_id``'s body.

        ``J_p(x) = J_v,j - [x - o_j]x J_w,j`` with ``J_v,j, J_w,j`` the joint's
        ``LOCAL_WORLD_ALIGNED`` Jacobian (origin ``o_j``); zero for the world (joint 0).
        """
        import pinocchio as pin

        x = np.asarray(point, dtype=float)
        if joint_id == 0:
            return np.zeros((3, self.nv))
        self._jacobians()
        J = pin.getJointJacobian(self.model, self.data, joint_id, pin.LOCAL_WORLD_ALIGNED)
        origin = self.data.oMi[joint_id].translation
        return np.asarray(J[:3] - skew(x - origin) @ J[3:])

    # -------------------------------------------------------------------------- geometry
    @property
    def collision_model(self) -> Any:
        """The collision geometry of this configuration's model."""
        return self.robot.virtual_collision_model if self.virtual else self.robot.collision_model

    @property
    def geometry_data(self) -> Any:
        """Pinocchio ``GeometryData`` with every collision object placed at ``q``: one object
        for the configuration's life, its placements brought up to date on the first access
        after each :meth:`update` (allocating a new one each pass cost 50 us, a third of an
        approach planner's state check); read it before the next update."""
        import pinocchio as pin

        if self._gdata is None:
            self._gdata = pin.GeometryData(self.collision_model)
        if not self._gdata_fresh:
            pin.updateGeometryPlacements(self.model, self.data, self.collision_model, self._gdata)
            self._gdata_fresh = True
        return self._gdata

    @property
    def geometry_transforms(self) -> FloatArray:
        """``(G, 4, 4)`` read-only poses of the collision objects at ``q`` (those of
        :attr:`geometry_data`, as one array made once per pass: the broad phases of the
        obstacle and the self distances both read it)."""
        if self._gtf is None:
            T = np.array([M.homogeneous for M in self.geometry_data.oMg]).reshape(-1, 4, 4)
            T.setflags(write=False)
            self._gtf = T
        return self._gtf

    # ------------------------------------------------------------------------ integration
    def integrate(self, dq: ArrayLike) -> FloatArray:
        """``q (+) dq`` on the model's configuration space (a new joint vector; self unchanged)."""
        import pinocchio as pin

        step = as_array("dq", dq, (self.nv,))
        return np.asarray(pin.integrate(self.model, self._q, step))

    def integrate_inplace(self, dq: ArrayLike) -> None:
        """``update(integrate(dq))``."""
        self.update(self.integrate(dq))


#: per thread: (slot, id(robot), virtual) -> (robot, its configuration), at most _SCRATCH_SIZE
_SCRATCH = threading.local()
_SCRATCH_SIZE = 16


def scratch(robot: ArmHand, virtual: bool = False, slot: str = "") -> Configuration:
    """A :class:`Configuration` of ``robot``'s physical (or virtual) model that this thread
    reuses from call to call, for a caller that :meth:`~Configuration.update` s it and reads
    what it needs before handing control to anyone else (creating Pinocchio's ``Data`` costs
    ~45-55 us, a pass ~12-16 us).

    Each thread has its own, so two threads never share one; ``slot`` separates callers of the
    same thread whose uses may interleave (:class:`robots.arm_hand.ArmHand`'s accessors use
    ``"accessors"``, the ``qp`` solver ``"qp"``: an accessor called during a solve, e.g. from
    a callback, cannot move the solve's configuration). Its ``q`` is whatever its last user
    left (``robot.q_home`` at first): update it before reading.
    """
    cache: dict[tuple[str, int, bool], tuple[ArmHand, Configuration]] = (
        _SCRATCH.__dict__.setdefault("entries", {})
    )
    key = (slot, id(robot), bool(virtual))
    entry = cache.get(key)
    if entry is not None and entry[0] is robot:
        return entry[1]
    if len(cache) >= _SCRATCH_SIZE:  # a bound on the robots kept alive by this cache
        cache.pop(next(iter(cache)))
    q = robot.to_virtual(robot.q_home, 0.0) if virtual else robot.q_home
    c = Configuration(robot, q, virtual=bool(virtual))
    cache[key] = (robot, c)
    return c
