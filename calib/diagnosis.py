r"""Can these poses determine X? The spread of the relative motions, and which motion to add.

Linearising :math:`A_k X = X B_k` about the solution, :math:`X \to X\operatorname{Exp}(\delta)`,
the rotation equation :math:`R_{A_k} R_X = R_X R_{B_k}` becomes :math:`(R_{B_k} - I)\,\delta_\omega
= 0` and the translation equation (2.2) is :math:`(R_{A_k} - I)\,t_X = R_X t_{B_k} - t_{A_k}`: both
are governed by the same matrices, :math:`R_{A_k} - I = R_X (R_{B_k} - I) R_X^\top`. For a motion
of angle :math:`\theta` about the axis :math:`a`, :math:`(R - I)^\top(R - I) = 2(1 - \cos\theta)(I
- a a^\top)`: it says nothing about rotations of X about :math:`a`, nor about its translation along
:math:`a`. The diagnosis is therefore the eigen-decomposition of

.. math:: S = \frac{1}{K} \sum_k (R_{A_k} - I)^\top (R_{A_k} - I)

over the :math:`K` motion pairs: the square roots of its eigenvalues, :math:`s_1 \ge s_2 \ge s_3`
(in [0, 2]; a motion of 30 degrees perpendicular to a direction gives 0.52 there), its
condition :math:`s_1 / s_3`, and the weakest direction :math:`d` (the eigenvector of
:math:`s_3`), in the frame the motions are written in (the gripper's for eye-in-hand, the base's for
eye-to-hand). X's errors grow like :math:`1 / s_3` along :math:`d`.

X counts as weakly determined when :math:`s_3 <` :data:`WEAK_SPREAD`; the warning then says which
kind of motion to add: larger rotations when even :math:`s_1` is small (tiny rotations), else a
rotation about an axis perpendicular to :math:`d` (rotations about nearly one axis). The suggested
axis and angle are the ones that, added as one more pose after the last, lift :math:`s_3` above the
threshold (searched over axes perpendicular to :math:`d` and angles of 30-90 degrees).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.frames import invert_transform, make_transform, rotation_about, so3_log
from calib.motions import ROTATION_GAP_TOL, rotation_gap

__all__ = [
    "MotionDiagnosis",
    "diagnose_motions",
    "motion_pairs",
    "WEAK_SPREAD",
    "SUGGESTED_ANGLES_DEG",
]


#: ``s_3`` below this: X weakly determined (a rotation of about 6 degrees perpendicular to the
#: weakest direction in every motion gives 0.1).
WEAK_SPREAD = 0.1
#: Angles tried for the suggested motion (degrees), smallest first.
SUGGESTED_ANGLES_DEG = (30.0, 45.0, 60.0, 90.0)
#: Motions rotating less than this (rad) carry no axis.
_MIN_ANGLE = 1e-3


def motion_pairs(M: Sequence[FloatArray]) -> list[FloatArray]:
    """Relative motions ``A = P_j^-1 P_i`` (``i < j``) of the poses ``P_i = M_i^-1`` (the
    gripper poses for eye-in-hand: ``M_i = G_i^-1``)."""
    P = [invert_transform(m) for m in M]
    return [invert_transform(P[j]) @ P[i] for i in range(len(P)) for j in range(i + 1, len(P))]


def _spread(A: Sequence[FloatArray]) -> tuple[FloatArray, FloatArray]:
    S = np.zeros((3, 3))
    for a in A:
        D = a[:3, :3] - np.eye(3)
        S += D.T @ D
    w, V = np.linalg.eigh(S / max(len(A), 1))
    return np.sqrt(np.clip(w[::-1], 0.0, None)), V[:, ::-1]


@dataclass(frozen=True)
class MotionDiagnosis:
    """How well the poses determine X (module docstring).

    Attributes:
        n_poses, n_motions: poses and motion pairs.
        max_rotation_deg: the largest relative rotation.
        max_axis_angle_deg: the largest angle between two motions' axes (folded into [0, 90]).
        spread: ``(s_1, s_2, s_3)``.
        condition: ``s_1 / s_3`` (inf when ``s_3 = 0``).
        weak_direction: the unit vector ``d`` of ``s_3``, in :attr:`frame`.
        frame: ``"gripper"`` (eye-in-hand) or ``"base"`` (eye-to-hand).
        rotation_gap: :func:`calib.motions.rotation_gap` (0: half turns leave R_X undetermined).
        weak: ``s_3 <`` :data:`WEAK_SPREAD` (or a zero rotation gap).
        warning: what is weak and which motion to add ("" when nothing is).
        suggestion: ``{"axis", "frame", "angle_deg", "spread_after"}`` of the motion to add, or
            ``{}``.
    """

    n_poses: int
    n_motions: int
    max_rotation_deg: float
    max_axis_angle_deg: float
    spread: tuple[float, float, float]
    condition: float
    weak_direction: tuple[float, float, float]
    frame: str
    rotation_gap: float
    weak: bool
    warning: str = ""
    suggestion: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """All fields (``condition`` null when infinite)."""
        return {
            "n_poses": self.n_poses,
            "n_motions": self.n_motions,
            "max_rotation_deg": self.max_rotation_deg,
            "max_axis_angle_deg": self.max_axis_angle_deg,
            "spread": list(self.spread),
            "condition": self.condition if np.isfinite(self.condition) else None,
            "weak_direction": list(self.weak_direction),
            "frame": self.frame,
            "rotation_gap": self.rotation_gap,
            "weak": self.weak,
            "warning": self.warning,
            "suggestion": self.suggestion,
        }


def _axes(A: Sequence[FloatArray]) -> tuple[float, float]:
    ws = [so3_log(a[:3, :3]) for a in A]
    angles = [float(np.linalg.norm(w)) for w in ws]
    ax = np.array([w / n for w, n in zip(ws, angles) if n > _MIN_ANGLE]).reshape(-1, 3)
    if len(ax) < 2:
        return float(np.degrees(max(angles, default=0.0))), 0.0
    c = np.clip(np.abs(ax @ ax.T), 0.0, 1.0)
    return float(np.degrees(max(angles))), float(np.degrees(np.arccos(c.min())))


def _suggest(M: Sequence[FloatArray], d: FloatArray) -> dict[str, Any]:
    """The axis ``u`` (perpendicular to ``d``) and the smallest angle that, as a rotation of the
    last pose about its own ``u``, lift ``s_3`` above :data:`WEAK_SPREAD`."""
    P_last = invert_transform(M[-1])
    e1 = np.cross(d, [1.0, 0.0, 0.0])
    if np.linalg.norm(e1) < 0.1:
        e1 = np.cross(d, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d, e1)
    best: dict[str, Any] = {}
    for angle in SUGGESTED_ANGLES_DEG:
        for phi in np.linspace(0.0, np.pi, 12, endpoint=False):
            u = np.cos(phi) * e1 + np.sin(phi) * e2
            P_new = P_last @ make_transform(rotation_about(u, np.radians(angle)))
            s = _spread(motion_pairs([*M, invert_transform(P_new)]))[0]
            if not best or s[2] > best["spread_after"]:
                best = {"axis": [float(v) for v in u], "angle_deg": angle,
                        "spread_after": float(s[2])}  # fmt: skip
        if best["spread_after"] >= WEAK_SPREAD:
            break
    return best


def diagnose_motions(M: Sequence[FloatArray], frame: str = "gripper") -> MotionDiagnosis:
    """Diagnose the poses ``P_i = M_i^-1`` (gripper poses for eye-in-hand; see
    :func:`motion_pairs`) before solving."""
    A = motion_pairs(M)
    s, V = _spread(A)
    max_rot, max_axis = _axes(A)
    gap = rotation_gap(A)
    d = V[:, 2]
    d = d * (1.0 if d[np.argmax(np.abs(d))] > 0 else -1.0)
    weak = bool(s[2] < WEAK_SPREAD or gap <= ROTATION_GAP_TOL)
    warning, suggestion = "", {}
    if weak:
        small = bool(s[0] < WEAK_SPREAD)
        suggestion = _suggest(M, d)
        suggestion["frame"] = frame
        u = ", ".join(f"{v:.2f}" for v in suggestion["axis"])
        add = (
            f"a pose rotated {suggestion['angle_deg']:.0f} deg about the {frame} axis "
            f"({u}) from the last one (its spread would become {suggestion['spread_after']:.3f})"
        )
        dd = ", ".join(f"{v:.2f}" for v in d)
        if small:
            warning = (
                f"X is weakly determined: the relative rotations are small (largest "
                f"{max_rot:.1f} deg, spread s3 {s[2]:.3f} < {WEAK_SPREAD}); X's rotation and "
                f"translation errors grow like 1/s3; add larger rotations (30 deg or more) about "
                f"different axes, e.g. {add}"
            )
        elif s[2] < WEAK_SPREAD:
            warning = (
                f"X is weakly determined: the rotation axes are nearly parallel (largest angle "
                f"between them {max_axis:.1f} deg, spread s3 {s[2]:.3f} < {WEAK_SPREAD}): X's "
                f"rotation about the {frame} direction ({dd}) and its translation along it are "
                f"poorly fixed; add a rotation about an axis perpendicular to it: {add}"
            )
        else:
            warning = (
                f"the rotations determine R_X only up to a half turn (rotation gap {gap:.1e}); "
                f"add {add}"
            )
    cond = float(s[0] / s[2]) if s[2] > 0 else float("inf")
    return MotionDiagnosis(
        len(M), len(A), max_rot, max_axis,
        (float(s[0]), float(s[1]), float(s[2])), cond,
        (float(d[0]), float(d[1]), float(d[2])), frame, gap, weak, warning, suggestion,
    )  # fmt: skip
