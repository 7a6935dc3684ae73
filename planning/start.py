r"""The start configuration, checked before any planning (issue 19 item 4).

A start outside the joint limits, or in collision, used to be accepted: the planner then spent
its budget, or the approach motion failed late with a misleading reason. :func:`check_start`
refuses such a start at once with one line saying why.

What counts as a collision, at the robot's physical ``q0`` (the same geometry as the coal
check of the planned configuration, :mod:`planning.final_check`):

* the table: any robot geometry not fixed to the world (the fingertip pads included) below the
  table top ``z = table_height`` (a signed distance < 0; touching it is allowed);
* the object: any robot geometry (the pads included) inside the object, measured as
  :meth:`robots.environment.Obstacle.from_object` does: a built-in primitive's exact shape,
  else the object's CONVEX HULL, so a start that reaches into the hull (e.g. into the mouth
  of a mug) is refused although it may not touch the mesh itself (conservative for a concave
  object);
* itself: an active self-collision pair (:func:`robots.self_distance.self_distances`) at a
  signed distance < 0.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError

if TYPE_CHECKING:
    from armhand.core.objects import ObjectModel
    from robots.arm_hand import ArmHand

__all__ = ["check_start"]


def check_start(
    robot: ArmHand,
    q0: ArrayLike,
    obj: ObjectModel | None = None,
    table_height: float | None = 0.0,
    field: str = "q0",
) -> FloatArray:
    """``q0`` as a float array, checked as a start configuration (module docstring).

    Args:
        robot: the arm-hand system.
        q0: the start configuration (physical joint values, radians, the robot's joint order).
        obj: the object to grasp, in the base frame (e.g. :meth:`ObjectModel.placed`); its
            convex hull (a built-in primitive: its exact shape) is the obstacle; ``None``: no
            object.
        table_height: z of the table top (m); ``None``: no table.
        field: the name of ``q0`` in the errors (``"--q0"`` on the command line).

    Returns:
        The checked configuration.

    Raises:
        InputError: naming ``field``: the wrong length, NaN; every joint outside its limits
            (name, value, range); or what the start collides with: the table (the deepest
            geometry and its depth), the object (likewise, the convex hull), or itself (the
            deepest pair's two geometries and their distance).
    """
    from robots.configuration import Configuration
    from robots.environment import Environment, Table
    from robots.self_distance import self_distances

    q = robot.check_q(q0, field)
    outside = robot.limit_violations(q)
    if outside:
        raise InputError(
            field,
            "outside the joint limits: " + "; ".join(f"{v} rad" for v in outside),
        )
    c = Configuration(robot, q)
    table = None if table_height is None else Table(float(table_height))
    env = Environment(table, [] if obj is None else [obj])
    worst: dict[str, tuple[float, str]] = {}
    for d in env.distances(c, include_pads=True, jacobians=False):
        key = "table" if d.obstacle == "table" else "object"
        if d.distance < 0.0 and d.distance < worst.get(key, (0.0, ""))[0]:
            worst[key] = (d.distance, d.geometry)
    pairs = [e for e in self_distances(c, jacobians=False) if e.distance < 0.0]
    if pairs:
        e = min(pairs, key=lambda p: p.distance)
        worst["self"] = (e.distance, f"{e.geometry_a} and {e.geometry_b}")
    if not worst:
        return q
    what = []
    if "table" in worst and table_height is not None:
        depth, geom = worst["table"]
        what.append(
            f"the table (z = {float(table_height):g} m): {geom} is {1e3 * -depth:.1f} mm below "
            "its top"
        )
    if "object" in worst:
        depth, geom = worst["object"]
        name = getattr(obj, "name", "object")
        what.append(
            f"the object '{name}' (its convex hull): {geom} is {1e3 * -depth:.1f} mm inside it"
        )
    if "self" in worst:
        depth, geoms = worst["self"]
        what.append(f"itself: {geoms} overlap by {1e3 * -depth:.1f} mm")
    raise InputError(field, "the start configuration collides with " + "; ".join(what))
