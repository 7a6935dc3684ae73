"""The one object type: :class:`ObjectModel`, a triangle mesh or a point cloud, placed in the base.

Conventions:

* ``points`` are in the frame the caller works in (the robot base for a scene); ``object_in_base``
  (4x4, :mod:`armhand.core.frames`' ``X_in_Y``) is where the object's own model frame (the frame
  of its file, or a built-in shape's centre) sits, so ``points = object_in_base @ model_points``.
  Every placement (:meth:`ObjectModel.transformed`, :meth:`~ObjectModel.translated`,
  :meth:`~ObjectModel.resting_at`, :meth:`~ObjectModel.placed`) returns a moved copy and composes
  that pose.
* **Normals.** Surface normals stored on or computed by the object (``outward_normals``,
  ``face_normals``, a cloud's ``normals``) point OUT of the object. What :meth:`ObjectModel.sample`
  returns is the project's CONTACT normal, the direction a finger pushes: INTO the object
  (``-outward``), as :mod:`quality` (thesis erratum 7), the IK targets and the planner take it.
* A mesh's outward side (``orient``): ``"winding"`` takes each connected component's face order
  as given and flips the component when its signed volume ``V = (1/6) sum_f a_f . (b_f x c_f)``
  (divergence theorem) is negative (right for consistently wound meshes, closed or nearly so: the
  YCB scans); ``"centroid"`` turns each face normal away from the centroid (for inconsistently
  wound meshes; wrong on concave parts).
* A cloud's normals: given (``normals=``, outward), else estimated on first use by PCA over the
  ``k`` nearest neighbours, oriented by propagation (:mod:`armhand.core.objects.normals`).
* **A sensor cloud** (``viewpoint`` given: :meth:`ObjectModel.from_sensor`) is a single-view
  partial cloud in the base frame, seen from ``viewpoint`` above the table plane
  ``z = table_height``. Its normals (unless given) are PCA normals over a radius of
  :data:`~armhand.core.objects.normals.RADIUS_SPACINGS` point spacings (at least ``k``
  neighbours) turned toward the viewpoint, with a per-point :attr:`~ObjectModel.
  normal_uncertainty`. What the camera could not see counts as occupied: its collision geometry
  (:meth:`~ObjectModel.coal_geometry`, :meth:`~ObjectModel.to_coal`) and its
  :meth:`~ObjectModel.hull_depths` are those of the convex hull of the seen points together with
  their **shadows**: each seen point ``p`` carried along its camera ray ``p + t (p - viewpoint)``
  down to the table plane (``t = (table_height - p_z) / (p_z - v_z)``); a ray that does not
  descend (``p_z >= v_z``: a camera below the point) is carried by :data:`SHADOW_CAP_EXTENTS`
  times the cloud's bounding-box diagonal instead (:meth:`~ObjectModel.occluded_points`).
"""

from __future__ import annotations

import copy
import functools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray, IntArray
from armhand.core.errors import InputError
from armhand.core.frames import invert_transform, make_transform, rotation_about
from armhand.core.validation import (
    as_array,
    as_choice,
    as_points,
    as_transform,
    as_unit_vectors,
    as_vector,
)

if TYPE_CHECKING:
    from armhand.core.objects.parts import ConvexParts

__all__ = [
    "ObjectModel",
    "MESH_ORIENTATIONS",
    "MIN_CLOUD_POINTS",
    "MIN_OBJECT_SIZE",
    "FLAT_TOLERANCE",
    "check_spread",
    "SHADOW_CAP_EXTENTS",
]


MESH_ORIENTATIONS = ("winding", "centroid")
#: The fewest distinct points of a cloud whose normals are estimated (a normal estimate needs a
#: neighbourhood); a cloud file needs that many points.
MIN_CLOUD_POINTS = 10
#: The smallest object (m): its largest principal extent. Smaller is no object a hand grasps,
#: and most likely coordinates in the wrong unit.
MIN_OBJECT_SIZE = 1e-3
#: Points whose second (third) principal extent is at most this fraction of the largest lie on
#: one line (in one plane) up to rounding: no inside to grasp, no convex hull to collide with.
FLAT_TOLERANCE = 1e-6
#: A sensor cloud's shadow along a ray that never reaches the table: this many bounding-box
#: diagonals of the seen points long.
SHADOW_CAP_EXTENTS = 1.0
#: A sensor cloud's occupied volume is widened across each camera ray by this many point spacings
#: (the true silhouette lies up to a ray spacing beyond the outermost seen point).
SILHOUETTE_SPACINGS = 1.5


def check_spread(name: str, points: FloatArray) -> FloatArray:
    """Reject a degenerate set of points, one-line :class:`InputError` naming ``name``.

    The principal extents ``e_1 >= e_2 >= e_3`` are the ranges of the centred points along the
    eigenvectors of their scatter matrix ``sum (p - m)(p - m)^T`` (rotation invariant). Rejected:
    all points the same (``e_1 = 0``); an object smaller than :data:`MIN_OBJECT_SIZE`
    (``e_1 < 1 mm``); all on one line (``e_2 <= FLAT_TOLERANCE e_1``); all in one plane, a flat
    sheet (``e_3 <= FLAT_TOLERANCE e_1``).

    Returns:
        ``(e_1, e_2, e_3)`` in metres.
    """
    d = points - points.mean(axis=0)
    _, vecs = np.linalg.eigh(d.T @ d)
    ext = np.sort(np.ptp(d @ vecs, axis=0))[::-1]
    n = len(points)
    if not np.ptp(points, axis=0).any():
        raise InputError(name, f"all {n} points are the same point {points[0].tolist()}")
    if ext[0] < MIN_OBJECT_SIZE:
        raise InputError(
            name,
            f"span only {ext[0]:.3g} m (< {MIN_OBJECT_SIZE:g} m): too small to grasp "
            "(coordinates are metres)",
        )
    if ext[1] <= FLAT_TOLERANCE * ext[0]:
        raise InputError(name, f"all lie on one line ({n} points over {ext[0]:.3g} m)")
    if ext[2] <= FLAT_TOLERANCE * ext[0]:
        raise InputError(
            name,
            f"all lie in one plane (a flat sheet {ext[0]:.3g} x {ext[1]:.3g} m, "
            f"{ext[2]:.2g} m thick): no inside to grasp or collide with",
        )
    return np.asarray(ext)


@dataclass(eq=False, repr=False)
class ObjectModel:
    """An object: ``points`` (N, 3) and, for a mesh, ``faces`` (M, 3) indices into them.

    Args:
        name: label (errors, viewer, obstacles).
        points: vertices of a mesh or the points of a cloud (metres, at least 4, finite, not
            degenerate: :func:`check_spread`; a cloud whose normals are estimated needs
            :data:`MIN_CLOUD_POINTS` distinct points).
        faces: ``(M, 3)`` vertex indices (``None``: a point cloud).
        normals: a cloud's outward unit normals, one per point (``None``: estimated on use).
        orient: a mesh's outward side, ``"winding"`` or ``"centroid"`` (module docstring).
        k: neighbours for a cloud's normal estimation (itself included).
        object_in_base: the pose of the model frame (module docstring); identity by default.
        viewpoint: a sensor cloud's camera position (3,), outside the cloud's bounding box
            (``None``: no sensor; module docstring). Only for a cloud.
        table_height: a sensor cloud's table plane ``z`` (the shadows end there).
        normal_sigma: given per-point normal uncertainty (rad, ``(N,)``; ``None``: a sensor
            cloud's estimated one, zeros otherwise).
        n_seen: a COMPLETED sensor cloud (:meth:`from_sensor` with ``complete``): its first
            ``n_seen`` points were seen, the rest inferred (:mod:`armhand.core.objects.
            completion`); ``None``: every point was seen.
        completion_note: what the completion did (or why it refused), for reports.
    """

    name: str
    points: FloatArray
    faces: IntArray | None = None
    normals: FloatArray | None = None
    orient: str = "winding"
    k: int = 12
    object_in_base: FloatArray = field(default_factory=lambda: np.eye(4))
    viewpoint: FloatArray | None = None
    table_height: float = 0.0
    normal_sigma: FloatArray | None = None
    n_seen: int | None = None
    completion_note: str = ""
    _cache: dict[str, Any] = field(default_factory=dict, init=False, compare=False)

    def __post_init__(self) -> None:
        label = f"object '{self.name}'"
        self.points = as_points(f"{label} points", self.points, 4)
        check_spread(f"{label} points", self.points)
        if self.faces is not None:
            f = np.asarray(self.faces)
            if f.ndim != 2 or f.shape[1] != 3 or f.shape[0] < 1 or f.dtype.kind not in "iu":
                raise InputError(
                    f"{label} faces", f"expected (M, 3) integer indices, got {f.dtype} {f.shape}"
                )
            bad = np.flatnonzero((f < 0).any(axis=1) | (f >= len(self.points)).any(axis=1))
            if bad.size:
                raise InputError(
                    f"{label} faces[{bad[0]}]",
                    f"index out of range for {len(self.points)} points: {f[bad[0]].tolist()}",
                )
            self.faces = f.astype(np.int64)
        if self.normals is not None:
            self.normals = as_unit_vectors(f"{label} normals", self.normals, normalize=True)
            if len(self.normals) != len(self.points):
                raise InputError(
                    f"{label} normals",
                    f"expected one per point ({len(self.points)}), got {len(self.normals)}",
                )
        self.orient = as_choice(f"{label} orient", self.orient, MESH_ORIENTATIONS)
        if not isinstance(self.k, (int, np.integer)) or self.k < 3:
            raise InputError(f"{label} k", f"expected an integer >= 3, got {self.k!r}")
        self.object_in_base = as_transform(f"{label} object_in_base", self.object_in_base)
        self.table_height = float(as_array(f"{label} table_height", self.table_height, ()))
        if self.viewpoint is not None:
            if self.faces is not None:
                raise InputError(
                    f"{label} viewpoint", "is a sensor cloud's; a mesh has its own normals"
                )
            v = as_vector(f"{label} viewpoint", self.viewpoint, 3)
            lo, hi = self.bounds
            if np.all((v >= lo) & (v <= hi)):
                raise InputError(
                    f"{label} viewpoint",
                    f"{v.tolist()} lies inside the cloud's bounding box "
                    f"{lo.round(4).tolist()} .. {hi.round(4).tolist()}: a camera sees a cloud "
                    "from outside",
                )
            self.viewpoint = v
        if self.normal_sigma is not None:
            sig = as_array(f"{label} normal_sigma", self.normal_sigma, (len(self.points),))
            if not np.all(sig >= 0):
                raise InputError(f"{label} normal_sigma", "must be >= 0 (rad)")
            self.normal_sigma = sig

    @classmethod
    def from_sensor(
        cls,
        points: ArrayLike,
        viewpoint: ArrayLike,
        name: str = "sensor",
        table_height: float = 0.0,
        normals: ArrayLike | None = None,
        k: int = 12,
        smooth: bool = True,
        complete: bool = True,
    ) -> ObjectModel:
        """A single-view partial cloud already in the base frame, as is (no re-seating on the
        table), seen from ``viewpoint`` (module docstring: its normals, their uncertainty and
        its hidden volume); ``smooth``: each point projected onto its neighbourhood's plane
        (:func:`~armhand.core.objects.normals.smooth_points`, the depth noise averaged out).

        Args:
            points: ``(N, 3)`` metres, base frame, the table already removed.
            viewpoint: the camera position (3,), base frame.
            name: label.
            table_height: the table plane's ``z`` (the hidden volume reaches down to it).
            normals: outward normals, if the sensor gives them (default: estimated).
            k: the fewest neighbours of a normal's neighbourhood.
            smooth: project each point onto its neighbourhood's plane first.
            complete: add the hidden back by the half-turn symmetry where the view supports
                it (:func:`armhand.core.objects.completion.complete_by_symmetry`; refused for
                an object it does not fit, ``completion_note`` says why): its collision
                geometry is then the hull of the seen and completed points, no shadows.
        """
        pts = as_points(f"object '{name}' points", points, 4)
        if smooth and len(pts) >= k:
            from armhand.core.objects.normals import smooth_points

            pts = smooth_points(pts, k)
        if complete and normals is None:
            return cls._completed(pts, np.asarray(viewpoint, dtype=float), name, table_height, k)
        return cls(
            name,
            pts,
            normals=None if normals is None else np.asarray(normals, dtype=float),
            k=k,
            viewpoint=np.asarray(viewpoint, dtype=float),
            table_height=table_height,
        )

    @classmethod
    def _completed(
        cls, pts: FloatArray, viewpoint: FloatArray, name: str, table_height: float, k: int
    ) -> ObjectModel:
        """:meth:`from_sensor`'s completion: the seen cloud's normals, then the half turn."""
        from armhand.core.objects.completion import complete_by_symmetry

        seen = cls(name, pts, k=k, viewpoint=viewpoint, table_height=table_height)
        n, sigma = seen.outward_normals, seen.normal_uncertainty
        c = complete_by_symmetry(pts, n, sigma, viewpoint, table_height)
        if not c.accepted:
            seen.completion_note = f"no completion: {c.reason}"
            return seen
        note = (f"half-turn completion about ({c.axis[0]:.4f}, {c.axis[1]:.4f}): "
                f"{len(c.points)} points inferred, {c.violating:.0%} refused")  # fmt: skip
        return cls(name, np.vstack([pts, c.points]), normals=np.vstack([n, c.normals]), k=k,
                   viewpoint=seen.viewpoint, table_height=table_height,
                   normal_sigma=np.concatenate([sigma, c.sigma]), n_seen=len(pts),
                   completion_note=note)  # fmt: skip

    @property
    def is_completed(self) -> bool:
        """Whether some points were inferred, not seen (:attr:`n_seen`)."""
        return self.n_seen is not None and self.n_seen < len(self.points)

    def __getstate__(self) -> dict[str, Any]:
        """Pickled without the derived data (collision geometry, samplers): a copy in another
        process (a planner's worker) rebuilds what it uses."""
        state = dict(self.__dict__)
        state["_cache"] = {}
        return state

    def __repr__(self) -> str:
        kind = f"{len(self.faces)} faces" if self.faces is not None else "cloud"
        return f"{type(self).__name__}({self.name!r}, {len(self.points)} points, {kind})"

    # ------------------------------------------------------------------ cached derived data
    def _cached(self, key: str, compute: Any) -> Any:
        """``compute()`` once per state of ``points``/``faces``/``normals``/``orient``."""
        state = self._state()
        if self._cache.get("_state") != state:
            self._cache.clear()
            self._cache["_state"] = state
        if key not in self._cache:
            self._cache[key] = compute()
        return self._cache[key]

    def _state(self) -> tuple[Any, ...]:
        return (id(self.points), id(self.faces), id(self.normals), self.orient, self.k,
                id(self.viewpoint), self.table_height, id(self.normal_sigma))  # fmt: skip

    @property
    def is_sensor(self) -> bool:
        """Whether the object is a sensor cloud (has a ``viewpoint``)."""
        return self.viewpoint is not None

    @property
    def is_mesh(self) -> bool:
        """Whether the object has faces."""
        return self.faces is not None

    @property
    def centroid(self) -> FloatArray:
        """Mean of the points (the thesis' centre-of-mass estimate, erratum 7)."""
        return np.asarray(self.points.mean(axis=0))

    @property
    def bounds(self) -> tuple[FloatArray, FloatArray]:
        """Axis-aligned (min, max) corners."""
        return self.points.min(axis=0), self.points.max(axis=0)

    @property
    def model_points(self) -> FloatArray:
        """The points in the model frame: ``object_in_base^-1 @ points``."""
        T = invert_transform(self.object_in_base)
        return np.asarray(self.points @ T[:3, :3].T + T[:3, 3])

    def _mesh(self, what: str) -> IntArray:
        if self.faces is None:
            raise InputError(f"object '{self.name}'", f"{what} needs a mesh, got a point cloud")
        return self.faces

    def _face_geometry(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Triangles ``(M, 3, 3)``, doubled areas ``|e1 x e2|`` and OUTWARD unit normals (zero
        for degenerate faces)."""

        def compute() -> tuple[FloatArray, FloatArray, FloatArray]:
            faces = self._mesh("face geometry")
            tri = self.points[faces]
            cr = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
            area2 = np.linalg.norm(cr, axis=1)
            unit = np.zeros_like(cr)
            ok = area2 > 1e-14
            unit[ok] = cr[ok] / area2[ok, None]
            return tri, area2, unit * self._face_signs(tri)[:, None]

        result: tuple[FloatArray, FloatArray, FloatArray] = self._cached("faces", compute)
        return result

    def _face_signs(self, tri: FloatArray) -> FloatArray:
        """+1 where a face's counter-clockwise normal points out, -1 where it points in."""
        faces = self._mesh("orientation")
        if self.orient == "centroid":
            cr = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
            return np.where(
                np.einsum("ij,ij->i", cr, tri.mean(axis=1) - self.centroid) < 0, -1.0, 1.0
            )
        labels = _components(faces, len(self.points))
        c = self.centroid  # any origin: each closed component's signed volume is the same
        a, b, d = tri[:, 0] - c, tri[:, 1] - c, tri[:, 2] - c
        vol = np.bincount(labels, np.einsum("ij,ij->i", a, np.cross(b, d)))
        return np.where(vol[labels] < 0, -1.0, 1.0)

    @property
    def face_normals(self) -> FloatArray:
        """Outward unit normal of each face (``(M, 3)``; zero for a degenerate face)."""
        return self._face_geometry()[2]

    @property
    def face_areas(self) -> FloatArray:
        """Area of each face (``(M,)``, m^2)."""
        return 0.5 * self._face_geometry()[1]

    @property
    def area(self) -> float:
        """Surface area of the mesh (m^2)."""
        return float(self.face_areas.sum())

    @property
    def volume(self) -> float:
        """Enclosed volume of the mesh with its faces oriented outward (divergence theorem, m^3;
        exact for a closed mesh)."""
        tri, area2, unit = self._face_geometry()
        c = self.centroid
        # V = (1/3) sum_f A_f n_f . (x_f - c), x_f any vertex of the face
        return float(np.sum(0.5 * area2 * np.einsum("ij,ij->i", unit, tri[:, 0] - c)) / 3.0)

    @property
    def outward_normals(self) -> FloatArray:
        """Outward unit normal at each point ``(N, 3)``: a cloud's given or estimated normals;
        a mesh's vertex normals (the area-weighted mean of the adjacent faces' normals)."""

        def compute() -> FloatArray:
            if self.faces is not None:
                _, area2, unit = self._face_geometry()
                acc = np.zeros_like(self.points)
                for j in range(3):
                    np.add.at(acc, self.faces[:, j], area2[:, None] * unit)
                norm = np.linalg.norm(acc, axis=1, keepdims=True)
                return np.asarray(acc / np.where(norm > 0, norm, 1.0))
            if self.normals is not None:
                return self.normals
            if self.viewpoint is not None:
                return self._viewpoint_normals()[0]
            from armhand.core.objects.normals import estimate_normals

            distinct = len(np.unique(self.points, axis=0))
            if distinct < MIN_CLOUD_POINTS:
                raise InputError(
                    f"object '{self.name}' points",
                    f"normal estimation needs >= {MIN_CLOUD_POINTS} distinct points, got "
                    f"{distinct}; give the normals (or faces)",
                )
            return estimate_normals(
                self.points, min(self.k, distinct), name=f"object '{self.name}' points"
            )

        result: FloatArray = self._cached("outward_normals", compute)
        return result

    def _viewpoint_normals(self) -> tuple[FloatArray, FloatArray]:
        """A sensor cloud's estimated normals and their uncertainty (module docstring)."""

        def compute() -> tuple[FloatArray, FloatArray]:
            from armhand.core.objects.normals import viewpoint_normals

            k = min(self.k, len(self.points))
            n, u, _ = viewpoint_normals(
                self.points, self.viewpoint, k, name=f"object '{self.name}' points"
            )
            return n, u

        result: tuple[FloatArray, FloatArray] = self._cached("viewpoint_normals", compute)
        return result

    @property
    def normal_uncertainty(self) -> FloatArray:
        """Per-point uncertainty of :attr:`outward_normals` (rad, ``(N,)``): a sensor cloud's
        estimated normals' (:func:`armhand.core.objects.normals.normal_uncertainty`), zeros for
        a mesh or given normals. Calibrated so that it covers the true error at about 90 % of
        the points of the benchmark cameras' clouds (``tests/test_objects_sensor.py``). Given
        (``normal_sigma``): those."""
        if self.normal_sigma is not None:
            return self.normal_sigma
        if self.faces is None and self.normals is None and self.viewpoint is not None:
            return self._viewpoint_normals()[1]
        return np.zeros(len(self.points))

    def occluded_points(self, widen: bool = True) -> FloatArray:
        """A sensor cloud's occupied volume: the vertices ``(V, 3)`` of the convex hull of its
        seen points and their shadows (module docstring), what its collision geometry is;
        ``widen``: grown across each ray by the silhouette's margin (the rest of the robot's
        obstacle), else not (the fingertips', whose contacts are seen points on it).

        Raises:
            InputError: not a sensor cloud.
        """
        if self.viewpoint is None:
            raise InputError(f"object '{self.name}'", "occluded_points needs a sensor cloud")

        def seen() -> FloatArray:
            from scipy.spatial import ConvexHull

            v = np.asarray(self.viewpoint)
            d = self.points - v
            lo, hi = self.bounds
            cap = SHADOW_CAP_EXTENTS * float(np.linalg.norm(hi - lo))
            down = d[:, 2] < -1e-12
            t = np.zeros(len(d))
            t[down] = np.maximum((self.table_height - self.points[down, 2]) / d[down, 2], 0.0)
            t[~down] = cap / np.linalg.norm(d[~down], axis=1)
            feet = self.points.copy()
            feet[:, 2] = min(self.table_height, float(feet[:, 2].min()))
            all_pts = np.vstack([self.points, self.points + t[:, None] * d, feet])
            return np.asarray(all_pts[ConvexHull(all_pts).vertices])

        if self.is_completed:  # the completion models the hidden volume: no shadows
            hull: FloatArray = self._cached("occluded_seen", self._completed_hull)
        else:
            hull = self._cached("occluded_seen", seen)
        if not widen:
            return hull

        def compute() -> FloatArray:
            # the silhouette: widen across each ray by the pixel footprint (module docstring)
            from scipy.spatial import ConvexHull

            from armhand.core.objects.normals import point_spacing

            v = np.asarray(self.viewpoint)
            m = SILHOUETTE_SPACINGS * point_spacing(self.points)
            e = hull - v
            e /= np.linalg.norm(e, axis=1, keepdims=True)
            ref = np.where(np.abs(e[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
            a = np.cross(e, ref)
            a /= np.linalg.norm(a, axis=1, keepdims=True)
            b = np.cross(e, a)
            grown = np.vstack([hull + m * (sa * a + sb * b) for sa in (-1, 1) for sb in (-1, 1)])
            return np.asarray(grown[ConvexHull(grown).vertices])

        result: FloatArray = self._cached("occluded", compute)
        return result

    def _completed_hull(self) -> FloatArray:
        from scipy.spatial import ConvexHull

        return np.asarray(self.points[ConvexHull(self.points).vertices])

    def _hull_points(self) -> FloatArray:
        """The points whose convex hull the IK sees: a sensor cloud's occupied volume's."""
        return self.occluded_points() if self.viewpoint is not None else self.points

    # ------------------------------------------------------------------ sampling
    def sample(self, n: int, rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
        """``n`` random surface points and their INWARD unit normals (contact normals).

        A mesh: area-weighted, uniform on the surface: face ``f`` with probability
        ``A_f / sum A``, then the point ``(1 - sqrt(r1)) a + sqrt(r1)(1 - r2) b + sqrt(r1) r2 c``
        (uniform on the triangle for uniform ``r1, r2``; Osada et al. 2002, Sec. 4.2), its normal
        minus the face's outward normal. A cloud: points drawn uniformly from the cloud (with
        replacement only when ``n`` exceeds its size), minus their outward normals. Built-in
        shapes sample their exact surface (:mod:`armhand.core.objects.shapes`).
        """
        if not isinstance(n, (int, np.integer)) or n < 1:
            raise InputError("n", f"expected a positive number of samples, got {n!r}")
        if self.faces is None:
            idx = rng.choice(len(self.points), size=n, replace=n > len(self.points))
            return self.points[idx].copy(), -self.outward_normals[idx]
        tri, area2, unit = self._face_geometry()
        ok = area2 > 1e-14
        if not ok.any():
            raise InputError(f"object '{self.name}' faces", "every face is degenerate")
        tri, area2, unit = tri[ok], area2[ok], unit[ok]
        k = rng.choice(len(area2), size=n, p=area2 / area2.sum())
        r1, r2 = rng.uniform(size=(2, n))
        s = np.sqrt(r1)
        t = tri[k]
        w0, w1, w2 = 1 - s, s * (1 - r2), s * r2
        p = w0[:, None] * t[:, 0] + w1[:, None] * t[:, 1] + w2[:, None] * t[:, 2]
        return p, -unit[k]

    # ------------------------------------------------------------------ collision geometry
    def coal_geometry(self, convex: bool = True) -> tuple[Any, FloatArray]:
        """The coal collision geometry and its pose (4x4) in the points' frame.

        A mesh or a cloud: ``convex`` gives the convex hull of the points (``coal.Convex``:
        signed distances inside, as distance constraints need; conservative for a concave
        object), else :meth:`to_coal` (the triangle mesh, or a cloud's hull, as a BVH: exact
        surface, no penetration depth); the pose is the identity (the geometry's vertices are
        the points). The built-in shapes override this with their EXACT coal shape at
        ``object_in_base`` (:mod:`armhand.core.objects.shapes`), whatever ``convex``.
        """
        if not convex:
            return self.to_coal(), np.eye(4)
        import coal

        points = coal.StdVec_Vec3s()
        points.extend(list(np.asarray(self._hull_points(), dtype=float)))
        return coal.Convex.convexHull(points, False, "Qt"), np.eye(4)

    @property
    def has_parts(self) -> bool:
        """Whether the IK sees this object as convex parts (:meth:`convex_parts`): a mesh that
        is not a built-in primitive (exact already) and not a sensor cloud."""
        return self.faces is not None and self.viewpoint is None

    def convex_parts(self) -> ConvexParts:
        """The mesh as a union of small convex parts (:mod:`armhand.core.objects.parts`), the
        IK's model of a concave mesh (cached).

        Raises:
            InputError: not a mesh.
        """
        from armhand.core.objects.parts import convex_parts

        faces = self._mesh("convex parts")

        def compute() -> ConvexParts:
            return convex_parts(self.points, faces, self.face_normals, self.face_areas)

        result: ConvexParts = self._cached("convex_parts", compute)
        return result

    def model_depths(self, points: ArrayLike, parts: bool = True) -> FloatArray:
        """How deep each of ``points`` (K, 3) lies inside the IK's model of the object for the
        fingertips (m; 0 on it, negative outside): with ``parts``, the union of
        :meth:`convex_parts` where :attr:`has_parts`, a sensor cloud's occupied volume not
        widened (:meth:`occluded_points`); else the convex hull (:meth:`hull_depths`)."""
        P = as_points("points", points, 1)
        if parts and self.has_parts:
            return self.convex_parts().depths(P)
        if parts and self.viewpoint is not None:
            seen = functools.partial(self.occluded_points, widen=False)
            return self._hull_depths("seen_hull_equations", seen, P)
        return self.hull_depths(P)

    def hull_depths(self, points: ArrayLike) -> FloatArray:
        """How deep each of ``points`` (K, 3) lies inside the convex hull of :attr:`points` (m:
        the distance to the nearest hull facet's plane, ``-max_f (a_f . p + b_f)``; 0 on the
        hull, negative outside). The IK's distance rows see a mesh or a cloud as that hull
        (:meth:`coal_geometry`), so a fingertip pad can come no nearer than this to a surface
        point in a concavity (a drill's handle under its housing, a banana's inner curve)."""
        return self._hull_depths("hull_equations", self._hull_points, points)

    def _hull_depths(self, key: str, vertices: Any, points: ArrayLike) -> FloatArray:
        """Depths of ``points`` in the convex hull of ``vertices()``, ``-max_f (a_f . p + b_f)``
        over its facet planes (cached under ``key``)."""
        P = as_points("points", points, 1)

        def compute() -> FloatArray:
            from scipy.spatial import ConvexHull

            return np.asarray(ConvexHull(vertices()).equations)

        eq: FloatArray = self._cached(key, compute)
        return np.asarray(-(P @ eq[:, :3].T + eq[:, 3]).max(axis=1))

    def to_coal(self) -> Any:
        """A coal geometry in the points' frame: the triangle mesh (BVH) or, for a point cloud,
        its convex hull (for the built-in shapes' exact geometry, use :meth:`coal_geometry`)."""
        if self.faces is not None:
            return _bvh(self.points, self.faces)
        from scipy.spatial import ConvexHull, QhullError

        pts = self._hull_points()
        try:
            hull = ConvexHull(pts)
        except QhullError:
            raise InputError(
                f"object '{self.name}' points", "are coplanar: no convex hull to collide with"
            ) from None
        index = {int(v): k for k, v in enumerate(hull.vertices)}
        tris = np.array([[index[int(i)] for i in f] for f in hull.simplices], dtype=np.int64)
        return _bvh(pts[hull.vertices], tris)

    # ------------------------------------------------------------------ placement
    def transformed(self, transform: ArrayLike) -> ObjectModel:
        """A copy moved by the rigid ``transform`` (4x4): points, normals and ``object_in_base``
        (``T @ object_in_base``); built-in shapes stay exact. A sensor cloud's viewpoint and table
        plane move with it (so ``T`` must keep z vertical: a turn about z and a translation)."""
        T = as_transform("transform", transform)
        R, t = T[:3, :3], T[:3, 3]
        if self.viewpoint is not None and abs(R[2, 2] - 1.0) > 1e-9:
            raise InputError(
                "transform",
                f"would tilt sensor cloud '{self.name}''s table plane; expected a turn about z "
                "and a translation",
            )
        new = copy.copy(self)
        new._cache = {}
        new.points = self.points @ R.T + t
        if self.normals is not None:
            new.normals = self.normals @ R.T
        if self.viewpoint is not None:
            new.viewpoint = self.viewpoint @ R.T + t
            new.table_height = self.table_height + float(t[2])
            if "viewpoint_normals" in self._cache:  # estimated: keep (with their uncertainty)
                n, u = self._cache["viewpoint_normals"]
                new._cache = {"_state": new._state(), "viewpoint_normals": (n @ R.T, u)}
        elif self.faces is None and "outward_normals" in self._cache and self.normals is None:
            new.normals = self._cache["outward_normals"] @ R.T  # estimated: keep, don't redo
        new.object_in_base = T @ self.object_in_base
        return new

    def translated(self, offset: ArrayLike) -> ObjectModel:
        """A copy moved by ``offset`` (3,)."""
        return self.transformed(make_transform(t=as_vector("offset", offset, 3)))

    def resting_at(self, xy: ArrayLike, z: float = 0.0) -> ObjectModel:
        """A copy translated so that its lowest point lies on the plane ``z`` with its bounding
        box's centre above ``xy`` (orientation unchanged)."""
        xy = as_vector("xy", xy, 2)
        z = float(as_array("z", z, ()))
        lo, hi = self.bounds
        centre = (lo + hi) / 2
        return self.translated(np.array([xy[0] - centre[0], xy[1] - centre[1], z - lo[2]]))

    def placed(self, x: float, y: float, yaw: float = 0.0, z: float = 0.0) -> ObjectModel:
        """A copy upright on the table at ``(x, y)``, turned by ``yaw`` (rad).

        Its model frame's z points up, turned by ``yaw`` about the vertical, the centre of its
        model-frame bounding box above ``(x, y)`` and its lowest point on the plane ``z`` (the
        table top). Absolute: the result does not depend on where the object was before. Its
        ``object_in_base`` is ``T(x, y, z) Rz(yaw) T(-c_x, -c_y, -lo_z)``, with ``c`` the
        model-frame box centre and ``lo_z`` the lowest model-frame z.
        """
        x, y, z = (float(as_array(k, v, ())) for k, v in (("x", x), ("y", y), ("z", z)))
        yaw = float(as_array("yaw", yaw, ()))
        model = self.model_points
        lo, hi = model.min(axis=0), model.max(axis=0)
        c = (lo + hi) / 2
        pose = make_transform(rotation_about([0.0, 0.0, 1.0], yaw), [x, y, z]) @ make_transform(
            t=[-c[0], -c[1], -lo[2]]
        )
        return self.transformed(pose @ invert_transform(self.object_in_base))


def _components(faces: IntArray, n_points: int) -> IntArray:
    """Connected-component label of each face (faces sharing a vertex are connected)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    rows = faces[:, [0, 1, 2]].ravel()
    cols = faces[:, [1, 2, 0]].ravel()
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_points, n_points))
    _, labels = connected_components(graph, directed=False)
    return np.asarray(labels[faces[:, 0]], dtype=np.int64)


def _bvh(vertices: FloatArray, triangles: IntArray) -> Any:
    import coal

    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(triangles), len(vertices))
    bvh.addVertices(vertices)
    bvh.addTriangles(triangles)
    bvh.endModel()
    return bvh
