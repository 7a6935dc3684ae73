"""Result types of the calibration solvers: :class:`Registration` and :class:`HandEyeResult`."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

from armhand.core.arrays import FloatArray
from armhand.core.frames import make_transform
from armhand.core.status import CONVERGED, check_status

__all__ = ["Registration", "HandEyeResult"]


@dataclass
class Registration:
    r"""A rigid registration ``base = R camera + t`` (the estimate of (2.5)) and how it was found.

    Attributes:
        rotation: 3x3 rotation ``R`` (the thesis' :math:`{}^B_C\hat R`).
        translation: translation ``t`` (:math:`{}^B_C\hat p`), metres.
        rms: residual RMS ``sqrt(f)`` of (2.6) at the result, metres (equals the RAE (2.36) on the
            training points).
        iterations: iterations run (0 for the closed form).
        time_s: wall time of the solve, seconds.
        converged: ``status == "converged"``: the solver's stopping test passed (each solver says
            what that certifies); ``False`` when a cap stopped it or it found a local minimum.
        method: the solver's name (``"kabsch"``, ``"hi_so3r3"``, ``"gd_se3"``, ``"icp"``,
            ``"cpd"``).
        status: ``"converged"``, ``"max_iterations"``, ``"max_time"``, ``"diverged"`` (the
            iterate overflowed; the last finite one is returned), ``"local_minimum"`` (ICP with
            nearest neighbours or CPD stopped by its step test with a residual far above the
            noise: a wrong matching) or ``"closed_form"``.
        history: per-iteration records for convergence plots (Figs. 2.7-2.8): ``"cost"`` (2.6),
            ``"dR"`` and ``"dp"`` (the three-iteration test quantities); empty for the closed form.
    """

    rotation: FloatArray
    translation: FloatArray
    rms: float
    iterations: int = 0
    time_s: float = 0.0
    converged: bool = True
    method: str = ""
    status: str = CONVERGED
    history: dict[str, list[float]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_status(self.status, "Registration.status")

    @classmethod
    def of_iterations(
        cls,
        method: str,
        rotation: FloatArray,
        translation: FloatArray,
        rms: float,
        iterations: int,
        t0: float,
        status: str,
        history: dict[str, list[float]] | None,
    ) -> Registration:
        """The result of an iterative solver started at ``time.perf_counter() == t0``.

        ``converged`` follows from ``status``; ``history`` is ``None`` when it was not recorded.
        """
        return cls(
            rotation,
            translation,
            rms,
            iterations,
            time.perf_counter() - t0,
            status == CONVERGED,
            method,
            status,
            history or {},
        )

    @property
    def transform(self) -> FloatArray:
        """The 4x4 ``camera_in_base`` transform ``[[R, t], [0, 1]]``."""
        return make_transform(self.rotation, self.translation)

    @property
    def cost(self) -> float:
        """The cost (2.6), the mean squared residual: ``rms**2``."""
        return self.rms**2

    def to_json(self) -> dict[str, Any]:
        """The CLI's JSON form: transform, rms_m, iterations, time_s, converged, status."""
        return {
            "rotation": self.rotation.tolist(),
            "translation": self.translation.tolist(),
            "rms_m": float(self.rms),
            "iterations": int(self.iterations),
            "time_s": float(self.time_s),
            "converged": bool(self.converged),
            "status": self.status,
        }


@dataclass
class HandEyeResult:
    """A hand-eye calibration: ``X`` (and ``Y`` for AX=YB) as 4x4 transforms.

    Attributes:
        X: the hand-eye transform. Eye-in-hand: ``camera_in_gripper`` (2.4, 2.7); eye-to-hand:
            ``camera_in_base``.
        method: the solver's name.
        time_s: wall time, seconds.
        Y: the second unknown of AX=YB (``target_in_base``), else ``None``.
        frame: name of the frame X maps into: ``"gripper"`` (eye-in-hand) or ``"base"``.
        per_pose: for point-set eye-in-hand, the per-pose registrations (empty otherwise).
    """

    X: FloatArray
    method: str
    time_s: float = 0.0
    Y: FloatArray | None = None
    frame: str = "gripper"
    per_pose: list[Registration] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        """The CLI's JSON form, one shape for every method: ``camera_in_gripper`` (or
        ``camera_in_base``) and ``target_in_base`` (``None`` unless AX=YB)."""
        return {
            f"camera_in_{self.frame}": self.X.tolist(),
            "target_in_base": None if self.Y is None else self.Y.tolist(),
        }
