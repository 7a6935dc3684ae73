"""The hand's opposition widths: how narrow and how wide an object two facing fingertip pads hold.

Two fingers ``i, j`` with rolling pad contacts (:class:`armhand.ik.contact.PadContact`: pad
centres ``c = p - r n``, radii ``r``, cone ``alpha``) hold an object between them across the
line ``d = (c_j - c_i) / |c_j - c_i|`` when each pad can push along it, i.e. each finger's axis
``n`` lies within the cone of its push direction:

    n_i . d >= cos(alpha),    -n_j . d >= cos(alpha),

and the object's width along ``d`` between the two touch points ``c_i + r_i d`` and
``c_j - r_j d`` is

    w = |c_j - c_i| - r_i - r_j    (>= 0: the pads do not overlap).

:func:`opposition_widths` minimises and maximises ``w`` over the hand's joints within their
limits (the arm moves the pair as a whole and does not change ``w``), for every pair of
fingers, by SLSQP from seeded random starts (an iteration cap per start). Contacts between the
fingers and the palm are not modelled, so the minimum is what the joints and the cone allow (a
hand whose links collide there cannot do better), and SLSQP is a local method: the figures are
the best of the starts, reported with the configurations that reach them (their widths and cone
conditions re-checked by forward kinematics). An object narrower than a pair's minimum cannot
be held across between that pair's pads, whatever the arm does. The minimum depends strongly
on the cone: the KUKA-Barrett's thumb and a finger hold no narrower than 36.9 mm across with
the planner's 30 deg cone, 8.7 mm with 45 deg (``armhand aperture --pad-cone 45``). The YCB
large marker (19 mm) and banana (37 mm), lying on the table, are therefore grasped only in the
planner's relaxed pass, with the 45 deg cone (:class:`planning.planner.PlannerSettings`); the
claw hammer is as thin but is held along its length (notebook 04).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.validation import as_count, as_seed
from armhand.ik.contact import PAD_CONE, PadContact

if TYPE_CHECKING:
    from robots.arm_hand import ArmHand

__all__ = ["OppositionWidth", "opposition_widths", "pair_width"]


#: SLSQP's iteration cap per start.
MAX_ITERATIONS = 200
#: How far a reported configuration may break a cone condition (cosine units).
CONE_TOL = 1e-6


@dataclass(frozen=True)
class OppositionWidth:
    """The widths one pair of fingers can hold (module docstring).

    Attributes:
        fingers: the two fingers' names.
        min_m: the narrowest width found (m).
        max_m: the widest (m).
        q_min: a configuration reaching ``min_m`` (the robot's ``q``; the arm at ``q_home``).
        q_max: one reaching ``max_m``.
        starts: seeded starts per extreme.
        converged: starts at which SLSQP converged to a point within the cone, per extreme
            ``(min, max)``.
    """

    fingers: tuple[str, str]
    min_m: float
    max_m: float
    q_min: FloatArray
    q_max: FloatArray
    starts: int
    converged: tuple[int, int]

    def to_json(self) -> dict[str, Any]:
        """Plain JSON types: ``fingers``, ``min_m``, ``max_m`` (``None`` where no start
        converged), ``q_min``, ``q_max``, ``starts``, ``converged``."""
        return {
            "fingers": list(self.fingers),
            "min_m": None if np.isnan(self.min_m) else float(self.min_m),
            "max_m": None if np.isnan(self.max_m) else float(self.max_m),
            "q_min": [float(v) for v in self.q_min],
            "q_max": [float(v) for v in self.q_max],
            "starts": int(self.starts),
            "converged": list(self.converged),
        }


def pair_width(
    robot: ArmHand, q: FloatArray, i: int, j: int, pads: PadContact
) -> tuple[float, float, float]:
    """``(w, n_i . d - cos(alpha), -n_j . d - cos(alpha))`` at ``q`` by forward kinematics
    (module docstring; both margins ``>= 0`` when the pads can push along ``d``)."""
    fk = robot.forward_kinematics(q)
    c = pads.centres(fk.positions, fk.normals)
    v = c[j] - c[i]
    dist = float(np.linalg.norm(v))
    d = v / max(dist, 1e-12)
    cos_a = float(np.cos(pads.cone))
    w = dist - float(pads.radii[i] + pads.radii[j])
    return w, float(fk.normals[i] @ d) - cos_a, float(-fk.normals[j] @ d) - cos_a


def _hand_columns(robot: ArmHand) -> NDArray[np.int64]:
    from robots.configuration import Configuration

    if robot.model.nq != robot.model.nv:
        raise InputError("robot", f"{robot.name}: expected revolute joints only (nq == nv)")
    return np.array(Configuration(robot, robot.q_home).hand_columns, dtype=np.int64)


def _extreme(
    robot: ArmHand, i: int, j: int, pads: PadContact, sign: float, starts: int,
    rng: np.random.Generator,
) -> tuple[float, FloatArray, int]:  # fmt: skip
    """The smallest (``sign = 1``) or largest (``-1``) width of fingers ``i, j``."""
    from scipy.optimize import minimize

    cols = _hand_columns(robot)
    lo, hi = robot.lower[cols], robot.upper[cols]
    base = np.array(robot.q_home, dtype=float)

    def full(x: FloatArray) -> FloatArray:
        q = base.copy()
        q[cols] = np.clip(x, lo, hi)
        return q

    seen: dict[bytes, tuple[float, float, float]] = {}

    def at(x: FloatArray) -> tuple[float, float, float]:
        """:func:`pair_width` at ``x``, once per point: SLSQP asks the objective and the
        constraints at the same points (an iterate and its finite-difference neighbours, one
        per joint), so the last few dozen are kept."""
        key = np.asarray(x, dtype=float).tobytes()
        if key not in seen:
            if len(seen) >= 4 * (len(cols) + 1):
                seen.clear()
            seen[key] = pair_width(robot, full(x), i, j, pads)
        return seen[key]

    def objective(x: FloatArray) -> float:
        return sign * at(x)[0]

    def margins(x: FloatArray) -> FloatArray:  # both pads in the cone, not overlapping
        return np.array(at(x))

    best_w, best_q, ok = np.inf * sign, base, 0
    for _ in range(starts):
        x0 = rng.uniform(lo, hi)
        res = minimize(
            objective, x0, method="SLSQP", bounds=list(zip(lo, hi)),
            constraints=[{"type": "ineq", "fun": margins}],
            options={"maxiter": MAX_ITERATIONS, "ftol": 1e-10},
        )  # fmt: skip
        q = full(np.asarray(res.x, dtype=float))
        w, m_i, m_j = pair_width(robot, q, i, j, pads)
        if not (res.success and min(m_i, m_j) >= -CONE_TOL and w >= -CONE_TOL):
            continue
        ok += 1
        if sign * w < sign * best_w:
            best_w, best_q = w, q
    return float(best_w), best_q, ok


def opposition_widths(
    robot: ArmHand, cone: float = PAD_CONE, starts: int = 20, seed: int = 0
) -> list[OppositionWidth]:
    """The narrowest and widest object each pair of ``robot``'s fingers holds between facing
    pads with cone ``cone`` (rad; module docstring), the best of ``starts`` seeded SLSQP starts
    per extreme. A pair with no start in the cone gets ``nan`` widths.

    Raises:
        InputError: naming ``cone`` (outside [0, pi/2) or a finger without a pad) or
            ``starts`` (not an integer >= 1) or ``seed`` (not an integer >= 0).
    """
    pads = PadContact.of(robot, cone, "cone")
    starts = as_count("starts", starts)
    rng = np.random.default_rng(as_seed("seed", seed))
    names = [f.name for f in robot.fingers]
    out = []
    for i, j in combinations(range(len(names)), 2):
        w_min, q_min, ok_min = _extreme(robot, i, j, pads, 1.0, int(starts), rng)
        w_max, q_max, ok_max = _extreme(robot, i, j, pads, -1.0, int(starts), rng)
        out.append(
            OppositionWidth(
                (names[i], names[j]),
                float("nan") if not ok_min else w_min,
                float("nan") if not ok_max else w_max,
                q_min,
                q_max,
                int(starts),
                (ok_min, ok_max),
            )  # fmt: skip
        )
    return out
