"""Validated AX=XB / AX=YB input: gripper and target poses, and the motion pairs of (2.1)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.frames import invert_transform, so3_log
from armhand.core.validation import as_choice, as_transform

__all__ = ["HandEyePoses", "PAIRINGS"]


#: Motion pairings: ``"all"`` (every i < j) or ``"consecutive"`` (i, i + 1).
PAIRINGS = ("all", "consecutive")

#: Rotation angle (rad) below which a motion carries no rotation-axis information.
MIN_MOTION_ANGLE = 1e-3
#: ``|a_i x a_j|`` below which all motion axes count as parallel.
PARALLEL_TOL = 1e-3


@dataclass(frozen=True)
class HandEyePoses:
    """``m >= 3`` synchronised poses: ``gripper_in_base[i]`` and ``target_in_camera[i]``.

    Attributes:
        gripper_in_base: 4x4 poses :math:`{}^B_G T_i` (the thesis' :math:`A_i` before (2.1)).
        target_in_camera: 4x4 poses :math:`{}^C_W T_i` (:math:`B_i`).
        corners_in_camera: optional per-pose ``(k, 3)`` board corners in the camera frame.
        corners_in_target: optional ``(k, 3)`` board corners in the target frame.
    """

    gripper_in_base: list[FloatArray]
    target_in_camera: list[FloatArray]
    corners_in_camera: list[FloatArray] = field(default_factory=list)
    corners_in_target: FloatArray | None = None

    @classmethod
    def make(
        cls,
        gripper_in_base: Sequence[Any],
        target_in_camera: Sequence[Any],
        corners_in_camera: Sequence[Any] | None = None,
        corners_in_target: Any = None,
    ) -> HandEyePoses:
        """Validate: >= 3 poses of each, equal counts, rigid 4x4 transforms.

        Raises:
            InputError: naming the field.
        """
        G = [as_transform(f"gripper_in_base[{i}]", g) for i, g in enumerate(gripper_in_base)]
        T = [as_transform(f"target_in_camera[{i}]", t) for i, t in enumerate(target_in_camera)]
        if len(G) < 3:
            raise InputError("gripper_in_base", f"expected at least 3 poses, got {len(G)}")
        if len(T) != len(G):
            raise InputError(
                "target_in_camera", f"has {len(T)} poses but gripper_in_base has {len(G)}"
            )
        cc = [np.asarray(c, dtype=float) for c in (corners_in_camera or [])]
        ct = None if corners_in_target is None else np.asarray(corners_in_target, dtype=float)
        return cls(G, T, cc, ct)

    @classmethod
    def of(
        cls, gripper_in_base: Sequence[Any] | HandEyePoses, target_in_camera: Sequence[Any] | None
    ) -> HandEyePoses:
        """``gripper_in_base`` itself when it is a :class:`HandEyePoses`, else the validated
        :meth:`make` of the two pose lists (``target_in_camera`` ``None``: no poses).

        Raises:
            InputError: as :meth:`make`.
        """
        if isinstance(gripper_in_base, HandEyePoses):
            return gripper_in_base
        return cls.make(gripper_in_base, target_in_camera or [])

    @property
    def m(self) -> int:
        """Number of poses."""
        return len(self.gripper_in_base)

    def subset(self, idx: Sequence[int]) -> HandEyePoses:
        """The poses ``idx`` (e.g. a training split)."""
        cc = [self.corners_in_camera[i] for i in idx] if self.corners_in_camera else []
        return HandEyePoses(
            [self.gripper_in_base[i] for i in idx],
            [self.target_in_camera[i] for i in idx],
            cc,
            self.corners_in_target,
        )

    def motions(self, pairing: str = "all") -> tuple[list[FloatArray], list[FloatArray]]:
        """Relative motions of (2.1): ``A = G_j^-1 G_i``, ``B = T_j T_i^-1``, ``A X = X B``.

        Args:
            pairing: ``"all"`` pairs i < j, or ``"consecutive"``.
        """
        pairing = as_choice("pairing", pairing, list(PAIRINGS))
        m = self.m
        pairs = (
            [(i, j) for i in range(m) for j in range(i + 1, m)]
            if pairing == "all"
            else [(i, i + 1) for i in range(m - 1)]
        )
        A = [invert_transform(self.gripper_in_base[j]) @ self.gripper_in_base[i] for i, j in pairs]
        B = [
            self.target_in_camera[j] @ invert_transform(self.target_in_camera[i]) for i, j in pairs
        ]
        return A, B

    def check_motions(self, A: Sequence[FloatArray]) -> None:
        """Raise :class:`InputError` unless the motions rotate about >= 2 non-parallel axes.

        AX=XB determines X only when at least two relative rotations have non-parallel axes
        (Tsai & Lenz 1989); pure translations or rotations about one axis leave X undetermined.
        """
        axes = []
        for a in A:
            w = so3_log(a[:3, :3])
            if np.linalg.norm(w) > MIN_MOTION_ANGLE:
                axes.append(w / np.linalg.norm(w))
        if len(axes) < 2:
            raise InputError(
                "gripper_in_base",
                "fewer than 2 motions rotate: X is undetermined (degenerate motion)",
            )
        ax = np.array(axes)
        cross = np.linalg.norm(np.cross(ax[:, None, :], ax[None, :, :]), axis=-1)
        if cross.max() < PARALLEL_TOL:
            raise InputError(
                "gripper_in_base",
                "all relative rotations have parallel axes: X is undetermined (degenerate motion)",
            )
