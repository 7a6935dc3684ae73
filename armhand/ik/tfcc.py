r"""IK-TFCC (Sections 4.4 and 4.6): Alg. 4.1 with IK-TFCC's priorities, then Alg. 4.4, the
Hand-Alignment phase with the arm-thumb closed chain.

**Phase 1**, :func:`armhand.ik.thumb_reaching.thumb_reaching` with Table 4.1's IK-TFCC order:
palm orientation > thumb position > thumb orientation, ``dq = dq_hpo + N_hpo dq_tp +
N_hpo N_tp dq_to`` (Alg. 4.1 line 12), until the thumb is within tolerance.

**Phase 2, Alg. 4.4** on the virtual model (the revolute joint ``q_v`` at the thumb tip about its
contact normal; it starts at 0), each iteration, with the success test after every step:

*Step 1, the other fingers' IK (4.20)-(4.21)* (:func:`other_fingers_ik`), the palm fixed. For a
finger with a spread joint and two parallel flexion joints (Barrett) the normal depends only on
the spread ``theta_1`` and the flexion sum ``theta_23`` (4.20); both are solved from the desired
normal, then the flexion split from the position:

    min_{theta_2, theta_3} ||p_d - p(theta)||^2   s.t.  theta_1 = theta_1d,
        theta_2 + theta_3 = theta_23d,  theta_2, theta_3 within their limits         (4.21)

Solved in closed form here (the thesis used MATLAB's fmincon): with the spread and the sum
fixed the distal link keeps its direction and the tip runs on a circle as ``theta_2`` varies,
``p(x) = o_2 + R_w(dphi)(p - o_3) + R_w(x)(o_3 - o_2)`` (product of exponentials about the
current joint axes, ``x = theta_2 - theta_2c``), whose nearest point to ``p_d`` over the
feasible interval of ``x`` is the projected angle or an end of the interval. The spread
``theta_1d`` makes the flexion axis' angle to the desired normal equal the (fixed) angle between
the flexion axis and the fingertip normal (then one flexion turn aligns them exactly), and
``theta_23d`` is that turn. *Deviations:* the Barrett spread is one joint shared by fingers 2
and 3 (Section 4.3) while (4.20) gives each finger its own ``theta_1d``: the shared value
minimises the sum of both fingers' squared residual angles (a 1-D search), each finger's
``theta_23d`` then aligns it best; ``theta_23d`` is clipped to the sum of the flexion joints'
ranges so that (4.21)'s constraint set is never empty.

*Step 2, the arm-thumb closed chain (4.22)-(4.30)* (:func:`closed_chain_jacobian`,
:func:`palm_motion`, :func:`closed_chain_step`). The loop closes at the thumb contact, fixed to
the object: in physical joint coordinates the closure (4.22) is that the contact frame (beyond
the virtual joint) does not move, ``J_c dq = 0`` (6 rows). With the active joints
``q_a = [q_v, q_t2, q_arm7, q_arm6]`` and the passive ``q_p = [q_t1, q_arm1..5]``:

    H_a dq_a + H_p dq_p = 0   =>   dq_p = -H_p^-1 H_a dq_a = H dq_a                      (4.23)

and the palm's body twist ``V = [omega; v_o]`` (palm frame, (4.6)'s order) through the arm leg

    J_cc = J_arm M,   M = the rows of dq_arm1..7 in terms of dq_a (H's rows, unit rows)   (4.24)

*Deviation:* (4.24) as printed multiplies the arm's Jacobian **without** the 7th joint, which is
the twist of the link before ``q_arm7``: the palm turns by ``q_arm7`` about its own z-axis on top
of it. The default here includes it (the palm's twist, the thesis' "palm as the end effector",
checked against finite differences of the closed-chain kinematics in the tests); option
``jcc_as_printed=True`` gives the printed form. Writing the loop in physical coordinates builds
in the thesis' note that the reversed thumb's joint motions "take the opposite values".

The palm's desired motion from the other fingers' errors (palm frame; fingers ``i = 2, 3``):
``R_Fi`` (4.27) turns finger ``i``'s current normal onto its desired one (written in the
finger's frame, as (4.25)-(4.28) conjugate it by ``hpR_Fi``), the rotation is the least-squares
solution of (4.28), ``(A^T A)^-1 A^T B`` (the mean of ``hpR_Fi R_Fi hpR_Fi^T``), projected onto
SO(3) by SVD, ``eps_hpo = log(R)``; (4.30) takes the SE(3) log of finger ``i``'s desired motion
in its own frame, ``[R_Fi, hpR_Fi^T (p_id - p_ic)]``, rotated back to the palm frame, and (4.29)
``eps_hpp = mean_i (eps_Fip - eps_Fio x t_Fi)`` (``t_Fi`` palm to fingertip).

The step (Section 4.6.6), weighted DLS [4] with ``lambda = 150`` and joint weights
``W = diag(10, 1, 1, 1)`` (the virtual joint weighted 10; Section 4.7), position and
orientation solved separately and combined by null-space projection:

    dq_ap = argmin ||J_ccp dq - eps_hpp||^2 + lambda^2 dq^T W dq   (and dq_ao for eps_hpo),
    dq_a = dq_ap + N_hpp dq_ao,   N_hpp = I - J_ccp^+ J_ccp,   dq_p = H dq_a.

*Step 3*, Alg. 4.1 without the palm task (``dq = dq_tp + N_tp dq_to``) until the thumb is back
within tolerance.

Lengths in millimetres (:data:`armhand.ik.thesis.THESIS_LENGTH_SCALE`; the damping 150 is sized
for them). Joint limits are ignored except (4.21)'s flexion bounds, as in the thesis; no
restarts.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.frames import project_to_rotation, rotation_about, se3_log, so3_log
from armhand.core.status import CONVERGED
from armhand.ik.dls_step import damped_step, edlm_step, null_space_projector
from armhand.ik.problem import IKProblem, register_method
from armhand.ik.result import IKResult
from armhand.ik.tasks import normal_angle
from armhand.ik.thesis import (
    THESIS_LENGTH_SCALE,
    THESIS_TIME_BUDGET_S,
    Budget,
    Tracer,
    finish,
    palm_task,
    parse_settings,
    within_tolerance,
)
from armhand.ik.thumb_reaching import TaskStep, thumb_reaching, thumb_reaching_phase

if TYPE_CHECKING:
    from robots.configuration import Configuration

__all__ = [
    "TFCCSettings",
    "ClosedChain",
    "closed_chain_jacobian",
    "palm_motion",
    "closed_chain_step",
    "palm_motion_from",
    "other_fingers_ik",
    "axis_line",
    "hand_alignment",
    "solve_tfcc",
]


@dataclass(frozen=True)
class TFCCSettings:
    """Section 4.7's parameters of IK-TFCC.

    Attributes:
        damping: the DLS ``lambda`` of the serial arm-thumb chain (Alg. 4.1; 1).
        closed_chain_damping: the weighted DLS ``lambda`` of the closed chain (150).
        virtual_weight: the joint weight of ``q_v`` (10; the other active joints 1).
        max_iterations: cap on every step of both phases together (10,000; the problem's cap
            applies too).
        length_scale: errors in millimetres (:data:`armhand.ik.thesis.THESIS_LENGTH_SCALE`).
        palm_estimate: how the desired palm of phase 1 is estimated
            (:func:`armhand.ik.thesis.palm_task`; the thesis: ``"base_points"``).
        jcc_as_printed: (4.24) without the 7th arm joint (module docstring).
        finger_limits: keep (4.21)'s flexion bounds (the thesis does).
        closed_chain_bias: ``None``: the closed chain's weighted DLS (Section 4.7); a number
            ``b``: EDLM on it instead, ``W_N = (E + b) W`` (Chapter 5, Table 5.1: ``2e5``;
            :func:`armhand.ik.dls_step.edlm_step`), ``closed_chain_damping`` then unused.
        serial_bias: ``None``: the serial arm-thumb chain's DLS with ``damping``; a number:
            EDLM with that bias on each of its tasks (Chapter 5's Thumb Reaching, ``1e-6``).
    """

    damping: float = 1.0
    closed_chain_damping: float = 150.0
    virtual_weight: float = 10.0
    max_iterations: int = 10_000
    length_scale: float = THESIS_LENGTH_SCALE
    palm_estimate: str = "base_points"
    jcc_as_printed: bool = False
    finger_limits: bool = True
    closed_chain_bias: float | None = None
    serial_bias: float | None = None

    def serial_step(self) -> TaskStep | None:
        """The serial chain's task step (``None``: the DLS with :attr:`damping`)."""
        if self.serial_bias is None:
            return None
        bias = float(self.serial_bias)
        return lambda J, e: edlm_step(J, e, bias)


# ------------------------------------------------------------------------ the closed chain
@dataclass(frozen=True)
class ClosedChain:
    """The arm-thumb closed chain at one virtual configuration (4.22)-(4.24).

    Attributes:
        active: virtual-model columns of ``[q_v, q_t2, q_arm7, q_arm6]``.
        passive: columns of ``[q_t1, q_arm1, ..., q_arm5]``.
        H: ``-H_p^-1 H_a`` (6 x 4), ``dq_p = H dq_a`` (4.23).
        M: ``nv x 4``, the whole joint motion ``dq = M dq_a`` (active unit rows, passive H).
        J: ``J_cc`` (6 x 4), the palm's body twist ``[omega; v_o]`` per active joint (4.24),
            the linear rows in ``scale`` units.
    """

    active: tuple[int, ...]
    passive: tuple[int, ...]
    H: FloatArray
    M: FloatArray
    J: FloatArray


def _chain_columns(c: Configuration) -> tuple[tuple[int, ...], tuple[int, ...]]:
    thumb = c.finger_columns(0)
    arm = c.arm_columns
    v = c.virtual_column
    if v is None:
        raise InputError("configuration", "the closed chain needs the virtual model")
    if len(thumb) != 2 or len(arm) != 7:
        raise InputError(
            "robot",
            f"IK-TFCC's closed chain (4.23) needs a 7-joint arm and a 2-joint thumb "
            f"(KUKA-Barrett), "
            f"{c.robot.name} has {len(arm)} and {len(thumb)}",
        )
    return (v, thumb[1], arm[6], arm[5]), (thumb[0], *arm[:5])


def closed_chain_jacobian(
    c: Configuration, scale: float = THESIS_LENGTH_SCALE, as_printed: bool = False
) -> ClosedChain:
    """(4.22)-(4.24) at the virtual configuration ``c`` (module docstring)."""
    active, passive = _chain_columns(c)
    Jc = c.frame_jacobian(c.robot.contact_frame)  # loop closure: the contact does not move
    Ha, Hp = Jc[:, list(active)], Jc[:, list(passive)]
    H = np.asarray(-np.linalg.solve(Hp, Ha), dtype=float)
    M = np.zeros((c.nv, 4))
    M[list(active), range(4)] = 1.0
    M[list(passive), :] = H
    J6 = c.palm_jacobian  # LOCAL_WORLD_ALIGNED, linear rows first
    arm = list(c.arm_columns[:6] if as_printed else c.arm_columns)
    R = c.palm_pose[:3, :3]
    Jb = np.vstack([R.T @ J6[3:, arm], scale * (R.T @ J6[:3, arm])])  # body twist [w; v]
    return ClosedChain(active, passive, H, M, np.asarray(Jb @ M[arm, :]))


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a x b`` of two 3-vectors (np.cross's axis handling costs ~50 us a call; this solver
    makes ~40 per iteration)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _turn(a: FloatArray, b: FloatArray) -> FloatArray:
    """(4.27): the smallest rotation taking direction ``a`` onto ``b`` (Rodrigues)."""
    axis = _cross(a, b)
    angle = normal_angle(a, b)
    if float(np.linalg.norm(axis)) < 1e-12:
        return np.eye(3)
    return rotation_about(axis, angle)


def palm_motion(
    problem: IKProblem, c: Configuration, scale: float = THESIS_LENGTH_SCALE
) -> tuple[FloatArray, FloatArray]:
    """``(eps_hpo, eps_hpp)`` (4.25)-(4.30), in the palm frame (module docstring), from the
    other fingers' (``1..F-1``) errors to ``problem.targets``."""
    t = problem.targets
    a0 = [np.asarray(f.normal_axis, dtype=float) for f in c.robot.fingers]
    Rtips, P = c.rotations, c.positions
    tips = [(Rtips[i], a0[i], P[i], t.normals[i], t.points[i]) for i in range(1, t.n_fingers)]
    return palm_motion_from(c, tips, scale)


def palm_motion_from(
    c: Configuration,
    tips: list[tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]],
    scale: float = THESIS_LENGTH_SCALE,
) -> tuple[FloatArray, FloatArray]:
    """(4.25)-(4.30) from given fingertips ``(R_tip, a0, p, n_d, p_d)``: the tip's rotation
    (base frame), its contact normal in the tip frame (``n = R_tip a0``), its point, and its
    desired normal and point.

    Only ``n = R_tip a0`` and ``p`` matter (the result is unchanged by any rotation of the tip
    frame about its normal: (4.27) is conjugated back by ``R_F``), so a fingertip that is not a
    model frame (Chapter 5's virtual finger) may be given as ``(I, n, p, n_d, p_d)``."""
    T = c.palm_pose
    R_hp, p_hp = T[:3, :3], T[:3, 3]
    blocks, trans = [], []
    for R_tip, a0, p, n_d, p_d in tips:
        R_F = R_hp.T @ R_tip  # palm -> tip i
        R_c = _turn(a0, R_tip.T @ n_d)  # (4.27), in the finger's frame
        blocks.append(R_F @ R_c @ R_F.T)  # a block of B in (4.28)
        d_palm = R_hp.T @ (p_d - p)  # p_id - p_ic in the palm frame
        xi = se3_log(np.block([[R_c, (R_F.T @ d_palm)[:, None]], [np.zeros((1, 3)), 1.0]]))
        e_o, e_p = R_F @ xi[:3], scale * (R_F @ xi[3:])  # (4.30), back in the palm frame
        t_F = scale * (R_hp.T @ (p - p_hp))
        trans.append(e_p - _cross(e_o, t_F))  # (4.29)
    A = np.vstack([np.eye(3)] * len(blocks))
    B = np.vstack(blocks)
    R_ls = np.linalg.solve(A.T @ A, A.T @ B)  # least squares of (4.28)
    return so3_log(project_to_rotation(R_ls)), np.mean(trans, axis=0)


def closed_chain_step(
    problem: IKProblem,
    c: Configuration,
    s: TFCCSettings,
    motion: tuple[FloatArray, FloatArray] | None = None,
) -> tuple[FloatArray, ClosedChain]:
    """Section 4.6.6: ``dq = M dq_a`` (whole virtual-model step) and the chain.

    ``motion``: the palm's desired ``(eps_hpo, eps_hpp)`` (default :func:`palm_motion` of the
    problem's other fingers). With ``s.closed_chain_bias`` set each of the two steps is EDLM
    (Table 5.1) instead of the weighted DLS."""
    chain = closed_chain_jacobian(c, s.length_scale, s.jcc_as_printed)
    e_o, e_p = palm_motion(problem, c, s.length_scale) if motion is None else motion
    W = np.array([s.virtual_weight, 1.0, 1.0, 1.0])
    J_o, J_p = chain.J[:3], chain.J[3:]
    if s.closed_chain_bias is None:
        dq_ap = damped_step(J_p, e_p, s.closed_chain_damping, joint_weights=W)
        dq_ao = damped_step(J_o, e_o, s.closed_chain_damping, joint_weights=W)
    else:
        dq_ap = edlm_step(J_p, e_p, s.closed_chain_bias, joint_weights=W)
        dq_ao = edlm_step(J_o, e_o, s.closed_chain_bias, joint_weights=W)
    dq_a = dq_ap + null_space_projector(J_p) @ dq_ao
    return np.asarray(chain.M @ dq_a), chain


# -------------------------------------------------------------------- the other fingers
def axis_line(c: Configuration, finger: int, col: int) -> tuple[FloatArray, FloatArray]:
    """Direction and a point of joint ``col``'s axis, from finger ``finger``'s tip Jacobian
    (``v = w x (p - o)`` gives the point ``p + w x v``; a mimic joint's own axis)."""
    w = c.angular_jacobians[finger][:, col]
    v = c.position_jacobians[finger][:, col]
    nw = float(np.linalg.norm(w))
    if nw < 1e-9:
        raise InputError("robot", f"joint column {col} does not move finger {finger}")
    w = w / nw
    return w, c.positions[finger] + _cross(w, v / nw)


def _rot(w: FloatArray, angle: float | FloatArray) -> FloatArray:
    return rotation_about(w, float(angle))


def _finger_structure(c: Configuration, i: int) -> tuple[int, int, int]:
    """(spread, flexion 1, flexion 2) columns of finger ``i`` (Barrett's structure) or an
    InputError."""
    robot = c.robot
    names = robot.fingers[i].joints
    model = c.model
    cols = [int(model.joints[int(model.getJointId(n))].idx_v) for n in names]
    if len(cols) != 3:
        raise InputError(
            "robot",
            f"IK-TFCC's finger IK (4.20)-(4.21) needs fingers of a spread and two flexion joints "
            f"(Barrett); {robot.fingers[i].name} of {robot.name} has {len(cols)} joints",
        )
    w1 = c.angular_jacobians[i][:, cols[1]]
    w2 = c.angular_jacobians[i][:, cols[2]]
    if float(np.linalg.norm(_cross(w1, w2))) > 1e-9:
        raise InputError("robot", f"{robot.fingers[i].name}'s flexion axes are not parallel")
    return cols[0], cols[1], cols[2]


def _best_turn(w: FloatArray, a: FloatArray, b: FloatArray) -> float:
    """The angle about ``w`` that brings ``a`` closest to ``b``."""
    u = a - w * (w @ a)
    v = b - w * (w @ b)
    return float(np.arctan2(w @ _cross(u, v), u @ v))


def other_fingers_ik(
    problem: IKProblem, c: Configuration, finger_limits: bool = True
) -> FloatArray:
    """Step 1 of Alg. 4.4, (4.20)-(4.21): the new joint vector of ``c``'s model with the other
    fingers' joints solved, the palm fixed (module docstring)."""
    t = problem.targets
    q = c.q.copy()  # Configuration arrays are read-only snapshots
    lo = np.asarray(c.model.lowerPositionLimit)
    hi = np.asarray(c.model.upperPositionLimit)
    fingers = list(range(1, t.n_fingers))
    struct = {i: _finger_structure(c, i) for i in fingers}
    # the spread theta_1d, shared by the fingers on the same spread column (Barrett: 2 and 3):
    # finger i's residual angle after its best flexion turn is |angle(R(ws, x) wf, n_d) - beta|
    # (beta: the fixed angle between its flexion axis wf and its normal), and
    # n_d . R(ws, x) wf = A cos x + B sin x + k (Rodrigues); minimise the sum of squares over x
    for col in sorted({s[0] for s in struct.values()}):
        terms = []
        for i in fingers:
            if struct[i][0] == col:
                ws, _ = axis_line(c, i, col)
                wf, _ = axis_line(c, i, struct[i][1])
                nd = t.normals[i]
                k = (ws @ wf) * (ws @ nd)
                beta = float(np.arccos(np.clip(wf @ c.normals[i], -1, 1)))
                terms.append((wf @ nd - k, _cross(ws, wf) @ nd, k, beta))

        def cost(
            x: FloatArray, terms: list[tuple[float, float, float, float]] = terms
        ) -> FloatArray:
            out = 1e-9 * np.abs(x)  # ties: the smaller turn
            for A, B, k, beta in terms:
                d = np.clip(A * np.cos(x) + B * np.sin(x) + k, -1, 1)
                out = out + (np.arccos(d) - beta) ** 2
            return np.asarray(out)

        def refine(x: float, h: float, n: int, cost=cost) -> float:  # type: ignore[no-untyped-def]
            for _ in range(4):  # nested grids, each over two cells of the previous
                grid = np.linspace(x - h, x + h, n)
                x = float(grid[int(np.argmin(cost(grid)))])
                h, n = float(grid[1] - grid[0]), 201
            return x

        x1 = refine(0.0, np.pi, 721)
        # (4.20) has two branches (theta_1 and theta_1 + pi with theta_23 mirrored; with a
        # normal perpendicular to the flexion axes both align the normal exactly): the one
        # whose fingers then come closer to their targets (in units of the tolerances)
        best = None
        for x in (x1, refine(x1 + np.pi, 2 * np.pi / 720, 201)):
            x = float(np.arctan2(np.sin(x), np.cos(x)))
            sols = {
                i: _solve_finger(problem, c, i, struct[i], x, lo, hi, finger_limits)
                for i in fingers
                if struct[i][0] == col
            }
            score = sum(v[2] for v in sols.values())
            if best is None or score < best[0] - 1e-12:
                best = (score, x, sols)
        assert best is not None
        q[col] += best[1]
        for i, (th2, th3, _) in best[2].items():
            q[struct[i][1]], q[struct[i][2]] = th2, th3
    return q


def _solve_finger(
    problem: IKProblem,
    c: Configuration,
    i: int,
    struct: tuple[int, int, int],
    dspread: float,
    lo: FloatArray,
    hi: FloatArray,
    finger_limits: bool,
) -> tuple[float, float, float]:
    """Finger ``i``'s flexion angles for the spread turned by ``dspread`` ((4.20): the flexion
    sum aligning the normal; (4.21): the split nearest the point), and its score
    ``(e_p / tol_p)^2 + (e_o / tol_o)^2`` (product of exponentials about the current axes)."""
    t = problem.targets
    cs, c1, c2 = struct
    ws, os_ = axis_line(c, i, cs)
    Rs = _rot(ws, dspread)
    w1, o1 = axis_line(c, i, c1)
    _, o2 = axis_line(c, i, c2)
    w = Rs @ w1
    o1r, o2r = os_ + Rs @ (o1 - os_), os_ + Rs @ (o2 - os_)
    pr = os_ + Rs @ (c.positions[i] - os_)
    nr = Rs @ c.normals[i]
    dphi = _best_turn(w, nr, t.normals[i])
    q = c.q
    th2, th3 = float(q[c1]), float(q[c2])
    phi_d = th2 + th3 + dphi
    if finger_limits:
        phi_d = float(np.clip(phi_d, lo[c1] + lo[c2], hi[c1] + hi[c2]))
    dphi = phi_d - th2 - th3
    Rphi = _rot(w, dphi)
    c0 = o1r + Rphi @ (pr - o2r)
    x = _best_turn(w, o2r - o1r, t.points[i] - c0)
    if finger_limits:
        L = max(lo[c1] - th2, phi_d - th2 - hi[c2])
        U = min(hi[c1] - th2, phi_d - th2 - lo[c2])
        x = _on_interval(x, L, U)
    tip = c0 + _rot(w, x) @ (o2r - o1r)
    e_p = float(np.linalg.norm(t.points[i] - tip)) / problem.tol_position
    e_o = normal_angle(Rphi @ nr, t.normals[i]) / problem.tol_normal
    return th2 + x, phi_d - th2 - x, e_p**2 + e_o**2


def _on_interval(x: float, L: float, U: float) -> float:
    """The minimiser over ``[L, U]`` of ``-cos(y - x)`` (the distance to a circle point)."""
    if L > U:
        return float((L + U) / 2)
    k = np.ceil((L - x) / (2 * np.pi))
    y = x + 2 * np.pi * k
    if y <= U:
        return float(y)
    return float(L if np.cos(L - x) >= np.cos(U - x) else U)


# ------------------------------------------------------------------------------ the solver
@register_method("tfcc", max_iterations=10_000, time_budget_s=THESIS_TIME_BUDGET_S)
def solve_tfcc(problem: IKProblem) -> IKResult:
    """IK-TFCC from ``problem.q0`` (module docstring)."""
    from robots.configuration import Configuration

    s = parse_settings(problem, TFCCSettings, "tfcc")
    robot = problem.robot
    c = Configuration(robot, problem.q0)
    budget, tracer = Budget(problem, s.max_iterations), Tracer(problem)
    palm = palm_task(problem, c, s.palm_estimate)
    failed = thumb_reaching_phase(problem, c, budget, tracer, "tfcc", palm, s.damping,
                                  s.length_scale, s.serial_step())  # fmt: skip
    if failed is not None:
        return failed
    cv = Configuration(robot, robot.to_virtual(c.q, 0.0), virtual=True)
    tracer.start("closed_chain", cv)
    status = hand_alignment(problem, cv, budget, s, tracer)
    return finish(problem, "tfcc", cv.physical_q, cv.virtual_angle, status, budget, tracer)


def hand_alignment(
    problem: IKProblem,
    cv: Configuration,
    budget: Budget,
    s: TFCCSettings,
    tracer: Tracer | None = None,
    fingers_ik: Callable[[Configuration], FloatArray] | None = None,
    motion: Callable[[Configuration], tuple[FloatArray, FloatArray]] | None = None,
    done: Callable[[Configuration], bool] | None = None,
) -> str:
    """Alg. 4.4's loop in place on the virtual configuration ``cv`` (module docstring: Step 1,
    Step 2, Step 3, the success test after each) until ``"converged"`` or a cap of ``budget``.

    The defaults are IK-TFCC's: ``fingers_ik`` :func:`other_fingers_ik` (the new joint vector),
    ``motion`` :func:`palm_motion` (the palm's desired motion from the other fingers' errors),
    ``done`` every finger of ``problem.targets`` within tolerance. Chapter 5's virtual-finger
    grasp (Alg. 5.4) passes its own three. Step 3 restores the thumb to ``problem.targets``'
    first point and normal (Alg. 4.1 without the palm task, ``s.serial_step()``)."""
    if fingers_ik is None:
        fingers_ik = lambda c: other_fingers_ik(problem, c, s.finger_limits)  # noqa: E731
    if done is None:
        fingers = range(problem.targets.n_fingers)
        done = lambda c: within_tolerance(problem, c, fingers)  # noqa: E731
    while True:
        status = budget.exhausted()
        if status:
            return status
        cv.update(fingers_ik(cv))  # Step 1
        budget.tick()
        if tracer is not None:
            tracer.add(cv)
        if done(cv):
            return CONVERGED
        status = budget.exhausted()
        if status:
            return status
        dq, _ = closed_chain_step(problem, cv, s, None if motion is None else motion(cv))  # Step 2
        cv.update(cv.integrate(dq))
        budget.tick()
        if tracer is not None:
            tracer.add(cv)
        if done(cv):
            return CONVERGED
        status = thumb_reaching(  # Step 3
            problem, cv, budget, "thumb", None, s.damping, s.length_scale, tracer, s.serial_step()
        )
        if status != CONVERGED:
            return status
        if done(cv):
            return CONVERGED
