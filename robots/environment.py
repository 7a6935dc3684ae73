"""The robot's surroundings: a table and objects, and the robot-obstacle distances with Jacobians.

An :class:`Environment` holds a :class:`Table` (a half-space, or a box, whose top is the plane
``z = height``; the robot base is mounted on it) and zero or more :class:`Obstacle` objects, each
a coal geometry at a fixed pose (built once and cached). :meth:`Environment.distances` returns,
for every robot collision object and every obstacle, a :class:`Distance`:

* the signed distance ``d`` (negative: penetration depth), from coal;
* the witness points ``a`` on the robot and ``b`` on the obstacle and the unit normal ``n`` from
  the robot towards the obstacle, so that ``d = n^T (b - a)``;
* the distance's Jacobian row ``J_d = dd/dq = -n^T J_p(a)``, with ``J_p(a)`` the Jacobian of the
  witness point as a point fixed to the robot body (the obstacles do not move). This is the row
  that pink and mink build for their collision limits, ``n^T (J_p(b) - J_p(a))`` with
  ``J_p(b) = 0``; to first order ``d(q + dq) = d + J_d dq``, so the IK's distance constraint is
  ``d + J_d dq >= d_min``. (It is the exact derivative wherever the closest features do not
  switch, by the envelope theorem: the witness point's own motion along the surface is
  orthogonal to ``n``.)

**Broad phase.** Each robot geometry and each bounded obstacle has a bounding sphere (centre and
radius of its local AABB's circumscribed sphere, from coal); the table half-space ``z >= h`` is
kept as a plane. ``|c_a - c_b| - r_a - r_b`` (``c_a,z - h - r_a`` against a half-space table) is a
lower bound on the pair's distance, so with a finite ``max_distance`` the pairs whose bound
exceeds it are skipped before coal runs: the same pairs are returned as without the broad phase.

Pairs left out: the fingertip pads (``robot.fingertip_geometries``, the intended contacts) against
objects, but not against the table (unless ``include_pads=True``: a pre-grasp or an approach
path, where the pads must clear the object too); and robot geometry fixed to the world (the base,
which stands on the table) against the table. The other geometries of a fingertip's link (the
distal link's body, which carries the pad) are checked against objects but flagged
``contact_link``: a fingertip grasp brings them close to the object by construction, so the IK
holds them to their own, smaller bound (:class:`armhand.ik.limits.DistanceLimits`
``contact_d_min``, -1 mm by default: touching, and entering by at most the planner's penetration
tolerance) instead of the clearance ``d_min`` of the rest of the robot. With ``include_pads`` the
pads against objects are flagged ``contact_link`` too.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.validation import as_array, as_choice, as_positive, as_transform

if TYPE_CHECKING:
    from armhand.core.objects import ObjectModel
    from robots.configuration import Configuration

__all__ = ["Table", "Obstacle", "Distance", "Environment", "distance_request", "EPA_TOLERANCE",
           "object_obstacles"]  # fmt: skip


@dataclass(frozen=True)
class Table:
    """The support surface: its top is the plane ``z = height`` (base frame, metres).

    Args:
        height: z of the table top.
        size: ``None`` for a half-space (infinite table), else the box's ``(x, y, thickness)``
            extents, centred over ``center_xy``.
        center_xy: the box's centre in x and y (ignored for a half-space).
    """

    height: float = 0.0
    size: tuple[float, float, float] | None = None
    center_xy: tuple[float, float] = (0.0, 0.0)

    def to_obstacle(self) -> Obstacle:
        """The table as an obstacle (coal ``Halfspace`` or ``Box``)."""
        import coal

        h = float(as_array("table height", self.height, ()))
        if self.size is None:
            return Obstacle("table", coal.Halfspace(np.array([0.0, 0.0, 1.0]), h), np.eye(4), True)
        sx, sy, sz = (as_positive(f"table size[{k}]", v) for k, v in enumerate(self.size))
        cx, cy = as_array("table center_xy", self.center_xy, (2,))
        pose = np.eye(4)
        pose[:3, 3] = [cx, cy, h - sz / 2]
        return Obstacle("table", coal.Box(sx, sy, sz), pose, True)


@dataclass(frozen=True)
class Obstacle:
    """A static obstacle: a coal geometry at ``pose`` (4x4, base frame).

    Attributes:
        name: label in :class:`Distance` results.
        geometry: the coal collision geometry (in its own frame).
        pose: its placement.
        is_table: the support surface (the fingertip pads are checked against it).
        role: which robot geometries it is checked against: ``"all"``; ``"contact"``, only the
            fingertip pads (``robot.fingertip_geometries``); ``"links"``, all but those
            (:func:`object_obstacles`: a mesh's convex parts and its hull).
    """

    name: str
    geometry: Any
    pose: FloatArray
    is_table: bool = False
    role: str = "all"
    _transform: Any = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        import coal

        pose = as_transform(f"obstacle '{self.name}' pose", self.pose)
        as_choice(f"obstacle '{self.name}' role", self.role, ("all", "contact", "links"))
        object.__setattr__(self, "pose", pose)
        object.__setattr__(self, "_transform", coal.Transform3s(pose[:3, :3], pose[:3, 3]))

    @classmethod
    def from_object(
        cls, obj: ObjectModel, pose: ArrayLike | None = None, convex: bool = True
    ) -> Obstacle:
        """An obstacle from an :class:`~armhand.core.objects.ObjectModel` (vertices in its frame).

        The geometry is :meth:`~armhand.core.objects.ObjectModel.coal_geometry`'s: a built-in
        primitive (box, sphere, cylinder, ellipsoid) is coal's EXACT shape at the object's
        ``object_in_base``; a mesh or a cloud is the convex hull of its points or its mesh.

        Args:
            obj: the object.
            pose: where it stands (identity: its points are in base coordinates already); the
                obstacle's pose is ``pose @ (the geometry's pose in the points' frame)``.
            convex: for a mesh or a cloud, use the convex hull of its points (signed distances
                inside the object, as the distance constraints need; conservative for a concave
                object) rather than its triangle mesh (exact surface, but no penetration depth).
        """
        T = np.eye(4) if pose is None else as_transform("pose", pose)
        geometry, local = obj.coal_geometry(convex)
        return cls(obj.name, geometry, T @ local)


def object_obstacles(obj: ObjectModel, parts: bool = True) -> list[Obstacle]:
    """The obstacles the IK sees for ``obj``: :meth:`Obstacle.from_object` (the hull, or a
    primitive's exact shape); where ``obj`` has convex parts
    (:meth:`~armhand.core.objects.ObjectModel.convex_parts`) and ``parts``, that hull for every
    geometry but the fingertip pads (role ``"links"``: the arm, the palm and the fingers' links
    kept out of the hull, conservative and few rows) and the parts, named ``<name>#<k>``, for
    the pads (role ``"contact"``: a pad reaches the surface in a concavity the hull hides)."""
    if parts and obj.is_sensor:
        return _sensor_obstacles(obj)
    if not (parts and obj.has_parts):
        return [Obstacle.from_object(obj)]

    def build() -> list[Obstacle]:
        import coal

        hull = Obstacle.from_object(obj)
        out = [Obstacle(hull.name, hull.geometry, hull.pose, role="links")]
        for k, v in enumerate(obj.convex_parts().vertices):
            pts = coal.StdVec_Vec3s()
            pts.extend(list(v))
            part = coal.Convex.convexHull(pts, False, "Qt")
            out.append(Obstacle(f"{obj.name}#{k}", part, np.eye(4), role="contact"))
        return out

    return list(obj._cached("part_obstacles", build))


def _sensor_obstacles(obj: ObjectModel) -> list[Obstacle]:
    """A sensor cloud's occupied volume widened by its silhouette margin for the rest of the
    robot, not widened for the fingertip pads (whose contacts are seen points on it)."""

    def build() -> list[Obstacle]:
        import coal

        out = []
        for widen, role in ((True, "links"), (False, "contact")):
            pts = coal.StdVec_Vec3s()
            pts.extend(list(obj.occluded_points(widen)))
            hull = coal.Convex.convexHull(pts, False, "Qt")
            out.append(Obstacle(obj.name if widen else f"{obj.name}#seen", hull, np.eye(4),
                                role=role))  # fmt: skip
        return out

    return list(obj._cached("sensor_obstacles", build))


@dataclass(frozen=True)
class Distance:
    """The signed distance from one robot collision object to one obstacle, with its Jacobian.

    Attributes:
        geometry: the robot collision object's name.
        obstacle: the obstacle's name.
        distance: signed distance (m; negative: penetration depth).
        point_robot: witness point ``a`` on the robot.
        point_obstacle: witness point ``b`` on the obstacle.
        normal: unit normal from the robot towards the obstacle (``d = n^T (b - a)``).
        jacobian: ``dd/dq = -n^T J_p(a)`` (length nv of the configuration's model; empty when
            asked for distances only).
        contact_link: the geometry belongs to a fingertip's link (its body, or its pad when
            pads are included) and the obstacle is an object (module docstring).
    """

    geometry: str
    obstacle: str
    distance: float
    point_robot: FloatArray
    point_obstacle: FloatArray
    normal: FloatArray
    jacobian: FloatArray
    contact_link: bool = False


_DEFAULT_TABLE = Table()

#: The tightest EPA tolerance (m) used. Below it coal 3.0's EPA now and then ends on a wrong face
#: of curved shapes and returns a wrong depth (measured on points inside a ``coal.Cylinder`` or
#: ``coal.Ellipsoid`` against a point query: at 1e-10, errors of centimetres and -DBL_MAX; at
#: 1e-7, 1 failure in 6,000 points (an error of 6 mm); at 3e-7, none in 60,000 points, every
#: error <= 3.1e-7 m). tests/test_objects_catalogue.py checks 1e-6 against closed forms.
EPA_TOLERANCE = 3e-7


def distance_request(tolerance: float = 1e-10) -> Any:
    """The coal request for signed distances: GJK at ``tolerance`` (its default 1e-6 leaves the
    normal of curved shapes off by ~1e-4, and the Jacobian rows need it tighter), EPA (the
    penetration depth) at ``max(tolerance, EPA_TOLERANCE)``, 1000 iterations each."""
    import coal

    tol = as_positive("tolerance", tolerance)
    request = coal.DistanceRequest()
    request.gjk_tolerance = tol
    request.epa_tolerance = max(tol, EPA_TOLERANCE)
    request.gjk_max_iterations = 1000
    request.epa_max_iterations = 1000
    return request


_NO_JACOBIAN = np.zeros(0)
_NO_JACOBIAN.setflags(write=False)


class Environment:
    """A table and objects around an arm-hand system (see the module docstring).

    Args:
        table: the support surface (default: a half-space with its top at z = 0), or ``None``
            for none.
        objects: obstacles, or :class:`armhand.core.objects.ObjectModel` objects (placed as given,
            :meth:`Obstacle.from_object`: the convex hull, or a built-in primitive's exact shape).
        tolerance: coal's GJK tolerance (m; EPA's: :func:`distance_request`).
    """

    def __init__(
        self,
        table: Table | None = _DEFAULT_TABLE,
        objects: Sequence[Obstacle | ObjectModel] = (),
        tolerance: float = 1e-10,
    ) -> None:
        self.tolerance = as_positive("tolerance", tolerance)
        obstacles = [] if table is None else [table.to_obstacle()]
        for k, obj in enumerate(objects):
            if isinstance(obj, Obstacle):
                obstacles.append(obj)
            elif hasattr(obj, "points"):
                obstacles.append(Obstacle.from_object(obj))
            else:
                raise InputError(f"objects[{k}]", "expected an Obstacle or an ObjectModel")
        self.obstacles: tuple[Obstacle, ...] = tuple(obstacles)
        self._pair_cache: dict[tuple[int, bool], tuple[Any, list[tuple[int, int]], Any]] = {}
        self._contact_pairs: dict[tuple[int, bool], set[tuple[int, int]]] = {}
        self._bounds: tuple[FloatArray, FloatArray, FloatArray] | None = None

    def _pairs(self, configuration: Configuration, include_pads: bool) -> list[tuple[int, int]]:
        """``(robot geometry index, obstacle index)`` pairs that are checked (cached per
        collision model; ``include_pads``: the fingertip pads against the objects too)."""
        gm = configuration.collision_model
        key = (id(gm), bool(include_pads))
        cached = self._pair_cache.get(key)
        if cached is not None and cached[0] is gm:
            return cached[1]
        pad_names = set(configuration.robot.fingertip_geometries)
        pad_joints = {int(o.parentJoint) for o in gm.geometryObjects if o.name in pad_names}
        pads = set() if include_pads else pad_names
        contact = set()
        pairs = []
        for g, obj in enumerate(gm.geometryObjects):
            for o, obstacle in enumerate(self.obstacles):
                if obstacle.is_table and obj.parentJoint == 0:
                    continue  # the base stands on the table
                if not obstacle.is_table and obj.name in pads:
                    continue  # the intended contacts
                is_pad = obj.name in pad_names
                if (obstacle.role == "contact" and not is_pad) or (
                    obstacle.role == "links" and is_pad
                ):
                    continue  # a mesh's parts see the pads, its hull the rest
                if not obstacle.is_table and int(obj.parentJoint) in pad_joints:
                    contact.add((g, o))  # a pad (include_pads) or the link that carries one
                pairs.append((g, o))
        from robots.self_distance import local_bounding_spheres

        index = np.array(pairs, dtype=np.intp).reshape(-1, 2)
        spheres = (index, *local_bounding_spheres(gm))
        self._pair_cache[key] = (gm, pairs, spheres)
        self._contact_pairs[key] = contact
        return pairs

    def _obstacle_bounds(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Per obstacle: whether it is a half-space ``n^T x >= h``, and ``(n, h)`` for one or
        its bounding sphere's ``(c, r)`` otherwise (as ``(is_plane, vectors, scalars)``)."""
        if self._bounds is None:
            import coal

            planes, vectors, scalars = [], [], []
            for ob in self.obstacles:
                geo = ob.geometry
                if isinstance(geo, coal.Halfspace):
                    n = ob.pose[:3, :3] @ np.array(geo.n, dtype=float)
                    planes.append(True)
                    vectors.append(n)
                    scalars.append(float(geo.d) + float(n @ ob.pose[:3, 3]))
                else:
                    geo.computeLocalAABB()
                    c = ob.pose[:3, :3] @ np.array(geo.aabb_center, dtype=float) + ob.pose[:3, 3]
                    planes.append(False)
                    vectors.append(c)
                    scalars.append(float(geo.aabb_radius))
            self._bounds = (
                np.array(planes, dtype=bool),
                np.array(vectors, dtype=float).reshape(-1, 3),
                np.array(scalars, dtype=float),
            )
        return self._bounds

    def _lower_bounds(self, configuration: Configuration, include_pads: bool) -> FloatArray:
        """Per checked pair, the broad phase's lower bound on its distance (module docstring)."""
        from robots.self_distance import sphere_centres

        self._pairs(configuration, include_pads)
        key = (id(configuration.collision_model), bool(include_pads))
        index, local, radii = self._pair_cache[key][2]
        if index.shape[0] == 0:
            return np.zeros(0)
        c = sphere_centres(configuration.geometry_transforms, local)
        is_plane, vectors, scalars = self._obstacle_bounds()
        g, o = index[:, 0], index[:, 1]
        cg, v = c[g], vectors[o]
        to_plane = np.einsum("ki,ki->k", v, cg) - scalars[o]
        to_sphere = np.linalg.norm(cg - v, axis=1) - scalars[o]
        return np.where(is_plane[o], to_plane, to_sphere) - radii[g]

    def distances(
        self,
        configuration: Configuration,
        max_distance: float = np.inf,
        include_pads: bool = False,
        jacobians: bool = True,
    ) -> list[Distance]:
        """Every checked pair's :class:`Distance` at ``configuration`` (see the module docstring).

        Args:
            configuration: the robot's configuration (physical or virtual model).
            max_distance: leave out pairs farther apart than this (their constraints are
                inactive); the infinite default keeps them all.
            include_pads: check the fingertip pads against the objects too (by default they
                are left out: they are the intended contacts).
            jacobians: compute the Jacobian rows (``False``: distances only, each
                ``jacobian`` an empty array; a validity check needs no more).
        """
        import coal

        from robots.self_distance import witnessed_distance

        gm = configuration.collision_model
        placements = configuration.geometry_data.oMg
        request = distance_request(self.tolerance)
        out = []
        pairs = self._pairs(configuration, include_pads)
        contact = self._contact_pairs[(id(gm), bool(include_pads))]
        near = (
            np.ones(len(pairs), dtype=bool)
            if not np.isfinite(max_distance)
            else self._lower_bounds(configuration, include_pads) <= max_distance
        )
        for (g, o), keep in zip(pairs, near):
            if not keep:
                continue  # the broad phase's bound already exceeds max_distance
            obj, obstacle = gm.geometryObjects[g], self.obstacles[o]
            M = placements[g]
            found = witnessed_distance(
                obj.geometry, coal.Transform3s(M.rotation, M.translation),
                obstacle.geometry, obstacle._transform, request, max_distance,
            )  # fmt: skip
            if found is None:
                continue
            d, a, b, n = found
            jacobian = (
                -n @ configuration.point_jacobian(int(obj.parentJoint), a)
                if jacobians
                else _NO_JACOBIAN
            )
            out.append(
                Distance(str(obj.name), obstacle.name, d, a, b, n, jacobian, (g, o) in contact)
            )
        return out

    def min_distance(self, configuration: Configuration, include_pads: bool = False) -> float:
        """The smallest signed distance over the checked pairs (``inf`` when there are none;
        ``include_pads``: as in :meth:`distances`)."""
        ds = self.distances(configuration, include_pads=include_pads)
        return min((d.distance for d in ds), default=np.inf)

    def in_collision(
        self, configuration: Configuration, margin: float = 0.0, include_pads: bool = False
    ) -> bool:
        """True when some checked pair is closer than ``margin`` (0: touching or penetrating;
        ``include_pads``: as in :meth:`distances`)."""
        return self.min_distance(configuration, include_pads) <= margin
