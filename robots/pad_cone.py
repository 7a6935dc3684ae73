r"""The cone of a fingertip pad that its own finger leaves free (:func:`free_pad_cone`).

A rolling pad contact (:class:`armhand.ik.contact.PadContact`) touches an object on the pad
sphere (centre ``c``, radius ``r``) where the sphere's outward normal is the object's inward
normal ``u``, anywhere within the pad cone ``alpha`` of the finger's pad axis. Near a flat
patch of the object the surface is the plane tangent to the sphere there,
``{x : u . x = u . c + r}``, and the rigid body that carries the pad (the distal phalanx) must
stay behind it. Its **protrusion** in direction ``u`` is how far its other collision objects
reach past that plane,

    h(u) = max_g  s_g(u) - (u . c + r),        s_g(u) = max_{x in g} u . x

(the support function of each geometry ``g``; coal's signed distance of ``g`` to the half
space beyond the plane is ``-h``). A pad direction ``u`` is usable when ``h(u)`` is at most
the penetration the planner's IK lets a fingertip link's body have
(:data:`armhand.ik.limits.CONTACT_D_MIN`, less its rows' margin); the free cone is the widest
``alpha`` about the pad axis ``a`` whose every direction is usable.

The distal link lies behind the pad, so ``h`` grows quickly for directions tilted toward the
finger's base: the Allegro's distal box (19.6 x 27.5 mm, 26.7 mm long, its 12 mm pad sphere
centred on the box's end face) reaches past the plane ``9.8 cos t + 26.7 sin t - 12`` mm at a
tilt ``t`` toward the base, 0 at 5 deg; toward the tip the sphere stands clear. Only the pad's
own rigid body is measured: the links before it move with the joints.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.validation import as_unit_vector

if TYPE_CHECKING:
    from robots.arm_hand import ArmHand

__all__ = ["PadBody", "pad_body", "pad_protrusion", "free_pad_cone"]

#: Directions sampled on each ring of the cone (every 5 deg of azimuth).
RING = 72


@dataclass(frozen=True)
class PadBody:
    """One finger's pad sphere and the other collision objects of its rigid body, all in the
    tip frame.

    Attributes:
        centre: the pad sphere's centre (m).
        radius: its radius (m).
        geometries: ``(coal geometry, coal.Transform3s)`` of the body's other objects.
        axis: the pad axis (unit; the finger's ``normal_axis``).
    """

    centre: FloatArray
    radius: float
    geometries: list[tuple[Any, Any]]
    axis: FloatArray

    def protrusion(self, u: FloatArray) -> float:
        """``h(u)`` (module docstring) of a unit direction ``u`` in the tip frame (m)."""
        import coal

        if not self.geometries:
            return -np.inf
        offset = float(u @ self.centre) + self.radius
        beyond = coal.Halfspace(-u, -offset)  # {x : -u.x <= -offset}: past the plane
        identity = coal.Transform3s()
        worst = -np.inf
        for geometry, placement in self.geometries:
            req, res = coal.DistanceRequest(), coal.DistanceResult()
            d = coal.distance(geometry, placement, beyond, identity, req, res)
            worst = max(worst, -float(d))
        return worst


def pad_body(robot: ArmHand, finger: int) -> PadBody:
    """The :class:`PadBody` of ``robot``'s finger ``finger`` (index, thumb first); an
    :class:`InputError` for a finger without a pad sphere."""
    import coal

    if not 0 <= finger < len(robot.fingers):
        raise InputError("finger", f"expected an index in [0, {len(robot.fingers)}), got {finger}")
    f = robot.fingers[finger]
    model, geom = robot.model, robot.collision_model
    frame = model.frames[model.getFrameId(f.tip_frame)]
    to_tip = frame.placement.inverse()  # joint frame -> tip frame
    pads = [g for g in geom.geometryObjects if g.name in robot.fingertip_geometries
            and g.parentJoint == frame.parentJoint]  # fmt: skip
    if f.pad_radius <= 0.0 or not pads or not isinstance(pads[0].geometry, coal.Sphere):
        raise InputError("finger", f"{robot.name}'s {f.name} has no pad sphere")
    centre = to_tip.act(pads[0].placement).translation
    others = []
    for g in geom.geometryObjects:
        if g.parentJoint == frame.parentJoint and g.name not in robot.fingertip_geometries:
            M = to_tip.act(g.placement)
            others.append((g.geometry, coal.Transform3s(M.rotation, M.translation)))
    axis = np.asarray(f.normal_axis, dtype=float)
    return PadBody(np.asarray(centre, dtype=float), float(pads[0].geometry.radius), others, axis)


def _ring(axis: FloatArray, angle: float) -> FloatArray:
    """``RING`` unit directions at ``angle`` from ``axis``, ``(RING, 3)``."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    az = np.linspace(0.0, 2.0 * np.pi, RING, endpoint=False)
    ring = np.cos(az)[:, None] * e1 + np.sin(az)[:, None] * e2
    return np.asarray(np.cos(angle) * axis + np.sin(angle) * ring)


def pad_protrusion(robot: ArmHand, finger: int, direction: ArrayLike) -> float:
    """``h(u)`` (module docstring, m) of finger ``finger`` for the unit direction ``u`` given
    in its tip frame (positive: its body reaches past the plane touching the pad)."""
    u = as_unit_vector("direction", direction)
    return pad_body(robot, finger).protrusion(u)


def free_pad_cone(
    robot: ArmHand, allowance: float = 0.0, step_deg: float = 0.5, max_deg: float = 89.5
) -> float:
    """The widest pad cone (rad, a multiple of ``step_deg``) about every finger's pad axis
    (:attr:`robots.arm_hand.Finger.normal_axis`) in which each direction's protrusion ``h``
    is at most ``allowance`` (m), sampled on rings of :data:`RING` directions; 0 where even the
    axis itself protrudes more."""
    from armhand.core.validation import as_nonnegative

    tol = as_nonnegative("allowance", allowance)
    if not 0.0 < step_deg <= max_deg < 90.0:
        raise InputError("step_deg", f"expected 0 < step_deg <= max_deg < 90, got {step_deg}")
    bodies = [pad_body(robot, i) for i in range(len(robot.fingers))]
    best = 0.0
    for k in range(int(max_deg / step_deg) + 1):
        angle = np.radians(k * step_deg)
        for b in bodies:
            if max(b.protrusion(u) for u in _ring(b.axis, angle)) > tol:
                return best
        best = float(angle)
    return best
