"""pink as a peer IK for fingertip grasps (optional: ``pin-pink``, measured beside ``qp``).

pink solves a *weighted* (not strict) differential IK as one QP per iteration: minimise
``sum_i ||W_i (J_i dq + e_i)||^2 + damping ||dq||^2`` under pink's configuration and velocity
limits. Here every finger is one :class:`pink.tasks.FrameTask` on its tip frame:

* position cost 1 per metre on the three axes (error ``p_id - p_i``);
* orientation cost ``ORIENTATION_COST`` per radian on the two tip-frame axes orthogonal to the
  contact normal, none about the normal (the thumb's functional redundancy stays free, as in
  (4.16)-(4.17)). The target orientation is re-set every iteration to the current tip rotation
  turned by the smallest rotation taking the current normal onto the desired one, so the
  task's log-map error is that swing rotation, of angle (4.17), about an axis orthogonal to the
  normal.

Success is decided by :meth:`armhand.ik.problem.IKProblem.result` (our own forward kinematics,
the same test as every method); random restarts within the limits follow the first attempt from
``q0`` until ``max_restarts`` or the time budget runs out, like ``qp``. Nothing of pink's is
copied: this module only calls its public API. It is registered as no method of
:func:`armhand.ik.solve_ik` (pink is an optional peer); :func:`solve_pink` is called by
:mod:`armhand.ik.bench`.
"""

from __future__ import annotations

import time
import warnings
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.status import CONVERGED, LOCAL_MINIMUM, MAX_ITERATIONS, MAX_TIME
from armhand.ik.problem import IKProblem
from armhand.ik.result import IKResult
from armhand.ik.targets import GraspTarget

if TYPE_CHECKING:
    from robots.arm_hand import ArmHand
    from robots.configuration import Configuration

__all__ = ["available", "solve_pink", "ORIENTATION_COST", "DT", "QP_SOLVER"]


#: orientation cost per radian relative to position cost per metre (5 mm ~ 3 deg / 10)
ORIENTATION_COST = 0.1
#: pink's integration step: velocity limits (2 rad/s in the models) cap each step at 0.2 rad
DT = 0.1
#: qpsolvers backend (ProxQP through qpsolvers reported spurious "no solution" inside the box)
QP_SOLVER = "clarabel"
#: Tikhonov damping of pink's QP and Levenberg-Marquardt damping of each frame task
DAMPING = 1e-6
LM_DAMPING = 1e-3


def available() -> bool:
    """Whether pink (``pin-pink``) can be imported."""
    try:
        import pink  # noqa: F401
    except ImportError:
        return False
    return True


def _swing(a: FloatArray, b: FloatArray) -> FloatArray:
    """The smallest rotation taking unit vector ``a`` onto unit vector ``b`` (Rodrigues)."""
    from armhand.core.frames import skew

    v = np.cross(a, b)
    s = float(np.linalg.norm(v))
    if s < 1e-12:
        return np.eye(3)  # aligned, or opposite (any axis would do; the error is then pi)
    K = skew(v / s)
    angle = float(np.arctan2(s, float(a @ b)))
    return np.asarray(np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K))


def solve_pink(
    robot: ArmHand,
    targets: GraspTarget,
    q0: ArrayLike | None = None,
    tol_position: float = 0.005,
    tol_normal: float = float(np.deg2rad(3.0)),
    seed: int = 0,
    time_budget_s: float = 1.0,
    max_iterations: int = 200,
    max_restarts: int = 50,
) -> IKResult:
    """Solve ``targets`` with pink (module docstring); the same caps as ``qp``'s defaults.

    Returns an :class:`IKResult` with method ``"pink"`` (``virtual_angle`` 0: no virtual joint).
    """
    import pink  # noqa: F401  (the optional pin-pink: missing, fail before any work)
    import pinocchio as pin

    from robots.configuration import Configuration

    t0 = time.perf_counter()
    targets.check_robot(robot)
    start = robot.start_configuration(q0)
    problem = IKProblem(
        robot=robot,
        targets=targets,
        q0=start,
        tol_position=tol_position,
        tol_normal=tol_normal,
        seed=seed,
        time_budget_s=time_budget_s,
        max_iterations=max_iterations,
        max_restarts=max_restarts,
        t0=t0,
    )
    model = robot.model
    tasks = _frame_tasks(robot)
    rng = np.random.default_rng(seed)
    best: tuple[float, FloatArray] = (np.inf, start)
    total_iterations, attempt, status = 0, 0, MAX_ITERATIONS
    while True:
        q = start if attempt == 0 else robot.random_configuration(rng)
        data = model.createData()
        status = MAX_ITERATIONS
        for _ in range(int(max_iterations)):
            fk = Configuration(robot, q)
            pos, ang = targets.errors(fk.positions, fk.normals)
            score = float(pos.max() / tol_position + ang.max() / tol_normal)
            if score < best[0]:
                best = (score, q.copy())
            if np.all(pos <= tol_position) and np.all(ang <= tol_normal):
                status = CONVERGED
                break
            if problem.out_of_time():
                status = MAX_TIME
                break
            total_iterations += 1
            v = _velocity(model, data, q, tasks, fk, targets)
            if v is None:
                status = LOCAL_MINIMUM
                break
            q = np.clip(pin.integrate(model, q, v * DT), robot.lower, robot.upper)
        if status in (CONVERGED, MAX_TIME) or attempt >= max_restarts or problem.out_of_time():
            break
        attempt += 1
    if status != CONVERGED and problem.out_of_time():
        status = MAX_TIME
    return problem.result("pink", best[1], 0.0, status, total_iterations, attempt)


def _frame_tasks(robot: ArmHand) -> list[Any]:
    """One :class:`pink.tasks.FrameTask` per finger on its tip frame: position cost 1 per metre,
    orientation cost ``ORIENTATION_COST`` per radian on the two axes orthogonal to the contact
    normal (none about it, where the normal is a frame axis; module docstring)."""
    from pink.tasks import FrameTask

    tasks = []
    for f in robot.fingers:
        axis = np.abs(np.asarray(f.normal_axis, dtype=float))
        cost = ORIENTATION_COST * (1.0 - axis) if np.isclose(axis.max(), 1.0) else ORIENTATION_COST
        tasks.append(FrameTask(f.tip_frame, 1.0, list(np.broadcast_to(cost, 3)), LM_DAMPING))
    return tasks


def _velocity(
    model: Any, data: Any, q: FloatArray, tasks: list[Any], fk: Configuration,
    targets: GraspTarget,
) -> FloatArray | None:  # fmt: skip
    """One iteration's joint velocity: each task's target re-set (the target point; the current
    tip rotation turned by the swing of its normal onto the target's, (4.17)), then pink's QP
    at ``q``; ``None`` where pink finds no solution."""
    import pink
    import pinocchio as pin

    for k, task in enumerate(tasks):
        R = _swing(fk.normals[k], targets.normals[k]) @ fk.rotations[k]
        task.set_target(pin.SE3(R, targets.points[k]))
    cfg = pink.Configuration(model, data, q, copy_data=False)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # qpsolvers' dense-to-sparse notices
            v: FloatArray = pink.solve_ik(cfg, tasks, DT, solver=QP_SOLVER, damping=DAMPING,
                                          safety_break=False)  # fmt: skip
    except pink.exceptions.NoSolutionFound:
        return None
    return v
