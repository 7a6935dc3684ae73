r"""The independent coal check of a planned configuration (issue 12: "re-checked by coal").

At the robot's physical ``q``, with the object (:meth:`robots.environment.Obstacle.from_object`:
a built-in primitive's exact shape, else the convex hull, so that a penetration has a signed
depth; conservative for a concave object) and the table (the half-space below
``z = table_height``, the robot's base standing on it), :func:`check_configuration` reports
the smallest signed distances (m):

* ``"object"``: every robot collision geometry except the fingertips (pads and the links that
  carry them, ``Distance.contact_link``) to the object;
* ``"pads"``: the fingertips (the intended contacts) to the object, negative = penetration;
* ``"table"``: every robot geometry not fixed to the world (pads included) to the table top;
* ``"self"``: the robot's active self-collision pairs (:func:`robots.self_distance.self_distances`);

and ``collision_free``: no pad deeper than ``pad_penetration`` (1 mm) in the object, no other
geometry touching it (> 0), nothing below the table top (>= 0) and no self-collision (> 0).
Distances from :class:`robots.environment.Environment` (coal; pads included).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.validation import as_nonnegative

if TYPE_CHECKING:
    from armhand.core.objects import ObjectModel
    from robots.arm_hand import ArmHand

__all__ = ["PAD_PENETRATION", "check_configuration"]

#: the deepest a fingertip pad may sink into the object (m; issue 12)
PAD_PENETRATION = 0.001
#: the IK's QPs hold the pads' bound to within their constraint tolerance: a pad the IK left at
#: the 1 mm bound reads up to this much deeper (m; seen: -1.00001 mm)
QP_SLACK_M = 1e-6


def check_configuration(
    robot: ArmHand,
    q: ArrayLike,
    obj: ObjectModel,
    table_height: float = 0.0,
    pad_penetration: float = PAD_PENETRATION,
    parts: bool = False,
) -> tuple[dict[str, float], bool]:
    """``(min_distances, collision_free)`` of ``q`` (module docstring); ``obj`` in the base
    frame (e.g. :meth:`ObjectModel.placed`); ``parts``: a mesh as the IK's convex parts
    (:func:`robots.environment.object_obstacles`) instead of its hull."""
    from robots.configuration import Configuration
    from robots.environment import Environment, Table, object_obstacles
    from robots.self_distance import self_distances

    tol = as_nonnegative("pad_penetration", pad_penetration)
    c = Configuration(robot, robot.check_q(q, "q"))
    env = Environment(Table(float(table_height)), object_obstacles(obj, parts))
    pads = set(robot.fingertip_geometries)
    out = {"object": np.inf, "pads": np.inf, "table": np.inf}
    for d in env.distances(c, include_pads=True, jacobians=False):
        if d.obstacle == "table":
            key = "table"
        else:
            # the pads and the fingertip links that carry them (Environment's contact_link)
            key = "pads" if (d.geometry in pads or d.contact_link) else "object"
        out[key] = min(out[key], d.distance)
    out["self"] = min((e.distance for e in self_distances(c)), default=np.inf)
    pads_ok = out["pads"] >= -tol - QP_SLACK_M
    free = pads_ok and out["object"] > 0.0 and out["table"] >= 0.0 and out["self"] > 0.0
    return {k: float(v) for k, v in out.items()}, bool(free)
