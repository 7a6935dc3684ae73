r"""Rolling contacts on the fingertip pads (:class:`PadContact`): our fingertip model beside
the thesis' point contact.

**The thesis' point contact** (Section 4.2, the IK's default): finger ``i`` touches the object
at its tip point ``p_i(q)`` with the fixed contact normal ``n_i(q)``, so a contact asks for five
equations, ``p_i = p_id`` and ``n_i = n_id`` (two rows). Three fingers ask for 15 of the
KUKA-Barrett's 14 degrees of freedom: a generic grasp is out of reach, which is why the thesis
searches the neighbourhood of what the IK reached (Alg. 5.5).

**A rolling pad contact**: the fingertip is the pad sphere of radius ``r_i``
(:attr:`robots.arm_hand.Finger.pad_radius`) centred at ``c_i(q) = p_i(q) - r_i n_i(q)``, whose
surface passes through the tip point with outward normal ``n_i``. The sphere touches the object
at ``p_id`` with the object's inward normal ``n_id`` as its own outward normal there exactly
when its centre lies at

    c_id = p_id - r_i n_id,

whatever the orientation of the finger, so long as that point of the sphere is part of the
pad: its direction ``n_id`` within ``alpha`` (the pad cone) of the pad's axis ``n_i(q)``:

    e_p,i = ||c_i(q) - c_id||  <= tol_position,
    e_n,i = max(0, angle(n_i(q), n_id) - alpha)  <= tol_normal.

Three equations per finger and an inequality: three fingers ask for 9 of the 14 degrees of
freedom. The grasp (points, normals) and so its quality are unchanged: the sphere's contact
point and normal are the grasp's own, only the finger's orientation is free within the cone
(FRoGGeR's spherical fingertips and the rolling contacts of the dexterous-manipulation
literature, e.g. Montana 1988, have the same model, there with the whole sphere usable).
``e_p`` is also the distance between the point where the pad touches along ``n_id``
(``c_i + r_i n_id``) and ``p_id``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError

if TYPE_CHECKING:
    from armhand.ik.targets import GraspTarget
    from robots.arm_hand import ArmHand

__all__ = ["PadContact", "PAD_CONE", "pad_cone_degrees"]


#: The default pad cone ``alpha`` of our planner (rad): 30 degrees of a pad sphere. On the
#: KUKA-Barrett its distal capsule lies 3 mm behind the plane touching the pad at the axis but
#: reaches past it once that plane tilts 3.5 deg toward the finger's base
#: (:func:`robots.pad_cone.free_pad_cone`): the IK's distance rows keep it out, so part of the
#: cone is not reachable on a flat face. The Panda-Allegro has its own cone about tilted pad
#: axes (:attr:`robots.arm_hand.ArmHand.pad_cone`).
PAD_CONE = float(np.deg2rad(30.0))


def pad_cone_degrees(value: object, field: str) -> float:
    """A pad cone given in degrees (a command line's), in radians; an :class:`InputError`
    naming ``field`` for anything but a number in ``[0, 90)``."""
    from armhand.core.validation import as_array

    deg = float(as_array(field, value, ()))
    if not 0.0 <= deg < 90.0:
        raise InputError(field, f"expected degrees in [0, 90), got {value}")
    return float(np.radians(deg))


@dataclass(frozen=True)
class PadContact:
    """Rolling contacts on spherical pads (module docstring).

    Attributes:
        radii: ``(F,)`` pad radii (m), thumb first.
        cone: the pad cone ``alpha`` (rad), in ``[0, pi/2)``.
    """

    radii: FloatArray
    cone: float

    @classmethod
    def of(cls, robot: ArmHand, cone: float, field: str = "pad_cone") -> PadContact:
        """The pads of ``robot``'s fingers with cone ``cone``; an :class:`InputError` naming
        ``field`` for a cone outside ``[0, 90)`` degrees or a finger without a pad."""
        try:
            a = float(cone)
        except (TypeError, ValueError):
            raise InputError(field, f"expected an angle in radians, got {cone!r}") from None
        if not (0.0 <= a < np.pi / 2):
            raise InputError(field, f"expected an angle in [0, pi/2) rad, got {cone!r}")
        radii = np.array([f.pad_radius for f in robot.fingers], dtype=float)
        for f, r in zip(robot.fingers, radii):
            if not r > 0.0:
                raise InputError(
                    field, f"{robot.name}'s {f.name} has no fingertip pad (pad_radius 0)"
                )
        radii.setflags(write=False)
        return cls(radii, a)

    def centres(self, positions: ArrayLike, normals: ArrayLike) -> FloatArray:
        """``c_i = p_i - r_i n_i`` of tip points and normals ``(F, 3)``."""
        P = np.asarray(positions, dtype=float)
        N = np.asarray(normals, dtype=float)
        return np.asarray(P - self.radii[:, None] * N)

    def target_centres(self, targets: GraspTarget) -> FloatArray:
        """``c_id = p_id - r_i n_id``."""
        return self.centres(targets.points, targets.normals)

    def errors(
        self, targets: GraspTarget, positions: ArrayLike, normals: ArrayLike
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Per finger ``e_p`` (m), ``e_n`` (rad; the angle beyond the cone) and the angle
        itself between ``n_i`` and ``n_id`` (rad, (4.17))."""
        from armhand.ik.tasks.normal import normal_angles

        N = np.asarray(normals, dtype=float)
        pos = np.linalg.norm(self.centres(positions, N) - self.target_centres(targets), axis=1)
        ang = normal_angles(np.ascontiguousarray(N), np.ascontiguousarray(targets.normals))
        return pos, np.maximum(ang - self.cone, 0.0), ang

    def touch_points(self, positions: ArrayLike, normals: ArrayLike, push: ArrayLike) -> FloatArray:
        """Where each pad touches along push directions ``push`` (F, 3): ``c_i + r_i u_i``."""
        U = np.asarray(push, dtype=float)
        return np.asarray(self.centres(positions, normals) + self.radii[:, None] * U)
