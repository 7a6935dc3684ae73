"""Meshcat scenes: robots, objects, point clouds, contacts with friction cones, frames, animations.

:class:`Scene` records every meshcat command it sends, so a scene can always be exported as a
self-contained HTML page (:meth:`Scene.to_html`, :meth:`Scene.html`) or shown inline in Jupyter
(:meth:`Scene.show`) **without** starting a meshcat server. With ``Scene(live=True)`` the same
commands also go to a live meshcat server, whose URL is printed.

**Streaming a solve.** A scene is a callback of :func:`armhand.ik.solve.solve_ik`: with
``solve_ik(robot, target, callback=scene)`` it moves its robot to each configuration the
solver reports (at most one per ``stream_interval_s``, plus the first of each phase), so a live
scene shows the solve as it runs::

    scene = Scene(live=True)                       # prints the URL to open
    scene.add_robot("robot", robot.model, robot.visual_model, robot.q_home)
    result = solve_ik(robot, target, callback=scene)

Conventions: world frame z-up, metres. Contact normals are inward (the direction the finger
pushes); a friction cone is drawn with its apex at the contact and its axis along ``-n`` (on the
finger's side), half-angle ``atan(mu)``.
"""

from __future__ import annotations

import atexit
import base64
import html as _html
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.frames import make_transform
from armhand.core.validation import (
    as_array,
    as_nonnegative,
    as_points,
    as_positive,
    as_unit_vector,
    as_unit_vectors,
)

if TYPE_CHECKING:  # pragma: no cover
    import pinocchio as pin

__all__ = [
    "CameraView",
    "Scene",
    "build_scene",
    "color_hex",
    "html_output_path",
    "subsample_frames",
]


# meshcat's own viewer bundle (three.js and the MeshCat.Viewer class), inlined into exported pages.
_DEFAULT_CAMERA = "/Cameras/default"
#: Contacts' colour (balls, push arrows, friction cones): a green no robot or object is drawn in.
CONTACT_COLOR = 0x10E050
#: Paths' colour (an approach motion's palm path).
PATH_COLOR = 0xF0B000
#: A grasp's view (:meth:`Scene.set_grasp_camera`) looks down on it by this angle (deg).
GRASP_ELEVATION_DEG = 30.0
#: The share of the view (NDC, both axes) a grasp's object and contacts fill.
GRASP_FILL = 0.45


def color_hex(color: int | str | Sequence[float]) -> int:
    """Convert ``0xRRGGBB``, ``"#rrggbb"`` or RGB in [0, 1] to an integer colour."""
    if isinstance(color, int):
        return color
    if isinstance(color, str):
        return int(color.lstrip("#"), 16)
    r, g, b = (int(round(255 * float(np.clip(c, 0, 1)))) for c in color)
    return (r << 16) | (g << 8) | b


class _RecordingWindow:
    """A meshcat "window" that keeps the scene tree's last commands and optionally forwards them.

    It stores, per path, the last object, transform, properties and animation, like meshcat's
    server does, so that :meth:`commands` replays the current scene in order.
    """

    def __init__(self, forward: Any | None = None) -> None:
        self.forward = forward
        self.entries: dict[tuple[str, ...], bytes] = {}

    def send(self, command: Any) -> None:
        import umsgpack

        data = command.lower()
        kind = data["type"]
        path = data.get("path", "")
        if kind == "delete":
            for old in [k for k in self.entries if k[1] == path or k[1].startswith(path + "/")]:
                del self.entries[old]
        else:
            key: tuple[str, ...] = (kind, path)
            if kind == "set_property":
                key = (kind, path, str(data["property"]))
            self.entries.pop(key, None)  # re-insert at the end: replay order = last write order
            self.entries[key] = umsgpack.packb(data)
        if self.forward is not None:
            self.forward.send(command)

    def commands(self) -> list[bytes]:
        """The recorded commands, objects first, then properties, transforms and animations."""
        order = {"set_object": 0, "set_property": 1, "set_transform": 2, "set_animation": 3}
        items = sorted(self.entries.items(), key=lambda kv: order.get(kv[0][0], 4))
        return [v for _, v in items]


def _coal_to_meshcat(geometry: Any) -> tuple[Any, FloatArray]:
    """Meshcat geometry and local offset of a coal shape (box, sphere, cylinder, capsule, mesh)."""
    import coal
    import meshcat.geometry as mg

    # meshcat cylinders are along +Y, coal's along +Z.
    y_to_z = make_transform(np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]))
    if isinstance(geometry, coal.Box):
        return mg.Box(list(2.0 * np.asarray(geometry.halfSide))), np.eye(4)
    if isinstance(geometry, coal.Sphere):
        return mg.Sphere(geometry.radius), np.eye(4)
    if isinstance(geometry, coal.Cylinder):
        return mg.Cylinder(2.0 * geometry.halfLength, geometry.radius), y_to_z
    if isinstance(geometry, coal.Capsule):
        return _capsule_mesh(geometry.radius, 2.0 * geometry.halfLength), np.eye(4)
    if isinstance(geometry, (coal.BVHModelBase, coal.Convex)) or hasattr(geometry, "num_vertices"):
        from armhand.core.objects.meshing import coal_mesh_arrays

        verts, faces = coal_mesh_arrays(geometry)
        return mg.TriangularMeshGeometry(verts, faces), np.eye(4)
    raise TypeError(f"cannot draw coal geometry of type {type(geometry).__name__}")


def _capsule_mesh(radius: float, length: float, n_around: int = 20, n_cap: int = 6) -> Any:
    """A triangulated capsule along +Z (cylinder of ``length`` with hemispherical caps)."""
    import meshcat.geometry as mg

    rings = []
    for k in range(n_cap + 1):  # bottom cap, from the pole up to the equator
        phi = -np.pi / 2 + (np.pi / 2) * k / n_cap
        rings.append((radius * np.cos(phi), -length / 2 + radius * np.sin(phi)))
    for k in range(n_cap + 1):  # top cap, from the equator to the pole
        phi = (np.pi / 2) * k / n_cap
        rings.append((radius * np.cos(phi), length / 2 + radius * np.sin(phi)))
    ang = np.linspace(0, 2 * np.pi, n_around, endpoint=False)
    verts = np.array([[r * np.cos(a), r * np.sin(a), z] for r, z in rings for a in ang])
    faces = []
    for i in range(len(rings) - 1):
        for j in range(n_around):
            a, b = i * n_around + j, i * n_around + (j + 1) % n_around
            c, d = a + n_around, b + n_around
            faces += [[a, b, d], [a, d, c]]
    return mg.TriangularMeshGeometry(verts, np.array(faces))


class Scene:
    """A meshcat scene that can be exported to static HTML without a server.

    Args:
        live: also start a meshcat server (prints its URL) and stream every command to it.
        zmq_url: connect to an existing meshcat server instead of starting one (implies live).
        stream_interval_s: as a :func:`armhand.ik.solve.solve_ik` callback (:meth:`__call__`),
            the shortest time between two frames of the same phase (s).

    Example:
        >>> scene = Scene()
        >>> scene.add_points("cloud", np.random.rand(100, 3))
        >>> scene.to_html("cloud.html")  # doctest: +SKIP
    """

    def __init__(
        self, live: bool = False, zmq_url: str | None = None, stream_interval_s: float = 1 / 30
    ) -> None:
        import meshcat

        self.stream_interval_s = as_nonnegative("stream_interval_s", stream_interval_s)
        #: frames sent by :meth:`__call__` so far
        self.streamed = 0
        self._stream_last: tuple[str, float] = ("", -np.inf)

        forward = None
        self._server_proc = None
        if live or zmq_url is not None:
            window = meshcat.visualizer.ViewerWindow(
                zmq_url=zmq_url, start_server=zmq_url is None, server_args=[]
            )
            forward = window
            self._server_proc = getattr(window, "server_proc", None)
            if self._server_proc is not None:
                atexit.register(self.close)  # also when the interpreter exits without close()
            self.url: str | None = window.web_url
        else:
            self.url = None
        self._window = _RecordingWindow(forward)
        self.vis = meshcat.Visualizer(window=self._window)
        self._lo = np.full(3, np.inf)
        self._hi = np.full(3, -np.inf)
        self._extent: list[FloatArray] = []  # points that outline what is drawn (for framing)
        self._robots: dict[str, tuple[Any, Any, Any]] = {}
        #: The camera last set by :meth:`set_camera` (the page's initial view), or None.
        self.camera: CameraView | None = None
        self.show_grid(False)

    def show_grid(self, visible: bool = True) -> None:
        """Show or hide meshcat's default ground grid and world axes (hidden by default)."""
        self.vis["/Grid"].set_property("visible", bool(visible))
        self.vis["/Axes"].set_property("visible", bool(visible))

    # ----------------------------------------------------------------------------------- helpers
    def _grow(self, points: ArrayLike) -> None:
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        if p.size:
            lo, hi = p.min(axis=0), p.max(axis=0)
            self._lo = np.minimum(self._lo, lo)
            self._hi = np.maximum(self._hi, hi)
            self._extent.append(p if len(p) <= 64 else _corners(lo, hi))

    def extent_points(self) -> FloatArray:
        """Points outlining everything drawn (the ground excluded): each primitive's or robot
        geometry's bounding-box corners, small point sets as they are. The camera frames these."""
        return np.vstack(self._extent) if self._extent else np.zeros((1, 3))

    @staticmethod
    def _material(color: Any, opacity: float = 1.0) -> Any:
        import meshcat.geometry as mg

        return mg.MeshLambertMaterial(
            color=color_hex(color), opacity=float(opacity), transparent=opacity < 1.0
        )

    def bounds(self) -> tuple[FloatArray, FloatArray]:
        """Axis-aligned bounds of everything drawn so far (world frame)."""
        if not np.all(np.isfinite(self._lo)):
            return np.zeros(3), np.zeros(3)
        return self._lo.copy(), self._hi.copy()

    # ---------------------------------------------------------------------------- primitives
    def add_mesh(
        self,
        name: str,
        vertices: ArrayLike,
        faces: ArrayLike,
        color: Any = 0xB0B0B0,
        opacity: float = 1.0,
        T: ArrayLike | None = None,
    ) -> None:
        """A triangle mesh (``vertices`` (N, 3), ``faces`` (M, 3) indices), placed at ``T``."""
        import meshcat.geometry as mg

        v = as_points("vertices", vertices, min_count=3)
        f = np.asarray(faces, dtype=np.int64)
        if f.ndim != 2 or f.shape[1] != 3 or f.min() < 0 or f.max() >= len(v):
            raise ValueError("faces: expected (M, 3) vertex indices")
        Tm = np.eye(4) if T is None else np.asarray(T, dtype=float)
        self.vis[name].set_object(mg.TriangularMeshGeometry(v, f), self._material(color, opacity))
        self.vis[name].set_transform(Tm)
        self._grow(v @ Tm[:3, :3].T + Tm[:3, 3])

    def add_points(
        self, name: str, points: ArrayLike, color: Any = (0.1, 0.4, 0.9), size: float = 0.004
    ) -> None:
        """A point cloud; ``color`` is one colour or an (N, 3) array of RGB in [0, 1]."""
        import meshcat.geometry as mg

        p = as_points("points", points)
        c = np.asarray(color, dtype=float) if not isinstance(color, (int, str)) else None
        if c is None or c.shape == (3,):
            rgb = np.array([(color_hex(color) >> s) & 255 for s in (16, 8, 0)]) / 255.0
            cols = np.tile(rgb, (len(p), 1))
        else:
            cols = as_array("color", c, (len(p), 3))
        self.vis[name].set_object(
            mg.PointCloud(position=p.T, color=cols.T.astype(np.float32), size=size)
        )
        self._grow(p)

    def add_sphere(
        self, name: str, center: ArrayLike, radius: float, color: Any = 0xE04040, opacity: float = 1
    ) -> None:
        """A sphere of ``radius`` at ``center``."""
        import meshcat.geometry as mg

        c = as_array("center", center, (3,))
        self.vis[name].set_object(mg.Sphere(radius), self._material(color, opacity))
        self.vis[name].set_transform(make_transform(t=c))
        self._grow([c - radius, c + radius])

    def add_arrow(
        self,
        name: str,
        origin: ArrayLike,
        vector: ArrayLike,
        color: Any = 0xE04040,
        radius: float | None = None,
    ) -> None:
        """An arrow from ``origin`` to ``origin + vector`` (a cylinder shaft and a cone head)."""
        import meshcat.geometry as mg

        o = as_array("origin", origin, (3,))
        v = as_array("vector", vector, (3,))
        length = float(np.linalg.norm(v))
        if length < 1e-12:
            return
        r = radius if radius is not None else 0.04 * length
        head = min(0.3 * length, 6 * r)
        R = _rotation_y_to(v / length)
        shaft = length - head
        mat = self._material(color)
        self.vis[name]["shaft"].set_object(mg.Cylinder(shaft, r), mat)
        self.vis[name]["shaft"].set_transform(make_transform(R, o + R[:, 1] * shaft / 2))
        self.vis[name]["head"].set_object(
            mg.Cylinder(head, radiusTop=0.0, radiusBottom=2.2 * r), mat
        )
        self.vis[name]["head"].set_transform(make_transform(R, o + R[:, 1] * (shaft + head / 2)))
        self._grow([o, o + v])

    def add_cone(
        self,
        name: str,
        apex: ArrayLike,
        axis: ArrayLike,
        half_angle: float,
        height: float,
        color: Any = 0x40A040,
        opacity: float = 0.35,
    ) -> None:
        """A circular cone with its apex at ``apex``, opening along ``axis`` (friction cones)."""
        import meshcat.geometry as mg

        a = as_array("apex", apex, (3,))
        d = as_unit_vector("axis", axis, normalize=True)
        R = _rotation_y_to(-d)  # meshcat's cone: radiusTop at +Y; we want the tip at the apex
        base_r = height * np.tan(half_angle)
        self.vis[name].set_object(
            mg.Cylinder(height, radiusTop=0.0, radiusBottom=base_r), self._material(color, opacity)
        )
        self.vis[name].set_transform(make_transform(R, a + d * height / 2))
        self._grow([a, a + d * height])

    def add_contacts(
        self,
        name: str,
        points: ArrayLike,
        normals: ArrayLike,
        mu: float | None = None,
        length: float = 0.03,
        color: Any = CONTACT_COLOR,
        marker: float = 0.005,
    ) -> None:
        """Contacts: a ball of radius ``marker`` at each point, inward normal arrows ending there
        and, with ``mu``, friction cones (in :data:`CONTACT_COLOR` by default: a green no robot
        or object of the package is drawn in).

        The arrow for contact i runs from ``p_i - length n_i`` to ``p_i`` (the push direction);
        its friction cone has apex ``p_i``, axis ``-n_i`` and half-angle ``atan(mu)``.
        """
        p = as_points("points", points)
        n = as_unit_vectors("normals", normals, normalize=True)
        if len(p) != len(n):
            raise ValueError(
                f"normals: expected {len(p)} normals for {len(p)} points, got {len(n)}"
            )
        for i, (pi, ni) in enumerate(zip(p, n)):
            self.add_arrow(f"{name}/normal_{i}", pi - length * ni, length * ni, color=color)
            self.add_sphere(f"{name}/point_{i}", pi, marker, color=color)
            if mu is not None:
                self.add_cone(f"{name}/cone_{i}", pi, -ni, float(np.arctan(mu)), length,
                              color=color)  # fmt: skip

    def add_path(
        self, name: str, points: ArrayLike, color: Any = PATH_COLOR, width: float = 3.0
    ) -> None:
        """A polyline through ``points`` (K, 3), e.g. the palm's way along an approach motion."""
        import meshcat.geometry as mg

        p = as_points("points", points)
        if len(p) < 2:
            raise InputError("points", f"a path needs at least 2 points, got {len(p)}")
        material = mg.LineBasicMaterial(color=color_hex(color), linewidth=float(width))
        self.vis[name].set_object(mg.Line(mg.PointsGeometry(p.T), material))
        self._grow(p)

    def add_frame(self, name: str, T: ArrayLike, scale: float = 0.05) -> None:
        """A coordinate triad (x red, y green, z blue) at the pose ``T``."""
        import meshcat.geometry as mg

        Tm = as_array("T", T, (4, 4))
        self.vis[name].set_object(mg.triad(scale))
        self.vis[name].set_transform(Tm)
        self._grow([Tm[:3, 3] - scale, Tm[:3, 3] + scale])

    def add_ground(
        self,
        name: str = "ground",
        z: float = 0.0,
        spacing: float = 0.1,
        margin: float = 0.15,
        color: Any = 0x9AA0A6,
    ) -> None:
        """A ground grid with a faint plane at height ``z`` (a table at the robot base) under
        everything drawn so far: lines every ``spacing`` metres over the scene's x-y bounds plus
        ``margin``. It does not count in :meth:`bounds`, so the camera frames what stands on it.
        """
        import meshcat.geometry as mg

        step = as_positive("spacing", spacing)
        lo, hi = self.bounds()
        x0, x1 = (np.floor((lo[0] - margin) / step) * step, np.ceil((hi[0] + margin) / step) * step)
        y0, y1 = (np.floor((lo[1] - margin) / step) * step, np.ceil((hi[1] + margin) / step) * step)
        xs = np.arange(round((x1 - x0) / step) + 1) * step + x0
        ys = np.arange(round((y1 - y0) / step) + 1) * step + y0
        segs = [[(x, y0, z), (x, y1, z)] for x in xs] + [[(x0, y, z), (x1, y, z)] for y in ys]
        pts = np.array(segs, dtype=float).reshape(-1, 3)
        self.vis[name]["grid"].set_object(
            mg.LineSegments(mg.PointsGeometry(pts.T), mg.LineBasicMaterial(color=color_hex(color)))
        )
        plane = mg.Box([float(x1 - x0), float(y1 - y0), 0.002])
        self.vis[name]["plane"].set_object(plane, self._material(0xE8EAED, 0.6))
        self.vis[name]["plane"].set_transform(
            make_transform(t=[(x0 + x1) / 2, (y0 + y1) / 2, z - 0.0011])
        )

    def delete(self, name: str) -> None:
        """Remove ``name`` and everything below it."""
        self.vis[name].delete()

    # ---------------------------------------------------------------------------------- robots
    def add_robot(
        self,
        name: str,
        model: pin.Model,
        geometry_model: pin.GeometryModel,
        q: ArrayLike | None = None,
        color: Any = 0x8899AA,
        opacity: float = 1.0,
    ) -> None:
        """A Pinocchio model drawn from ``geometry_model`` (primitives or meshes) at ``q``."""
        import pinocchio as pin

        for k, obj in enumerate(geometry_model.geometryObjects):
            geom, offset = self._geometry_of(obj)
            rgba = np.asarray(obj.meshColor, dtype=float)
            has_color = rgba.size == 4 and not np.allclose(rgba, [0.9, 0.9, 0.9, 1.0])
            col = rgba[:3] if has_color else color
            node = self.vis[name][f"{k:03d}_{obj.name}"]
            node["shape"].set_object(geom, self._material(col, opacity))
            node["shape"].set_transform(offset)
        data = model.createData()
        self._robots[name] = (model, geometry_model, data)
        self.set_robot_configuration(name, pin.neutral(model) if q is None else q)

    @staticmethod
    def _geometry_of(obj: Any) -> tuple[Any, FloatArray]:
        import meshcat.geometry as mg

        path = getattr(obj, "meshPath", "")
        ext = os.path.splitext(path)[1].lower()
        scale = np.asarray(getattr(obj, "meshScale", np.ones(3)), dtype=float)
        loaders = {
            ".stl": mg.StlMeshGeometry,
            ".obj": mg.ObjMeshGeometry,
            ".dae": mg.DaeMeshGeometry,
        }
        if path and ext in loaders and os.path.isfile(path):
            geom = loaders[ext].from_file(path)
            return geom, make_transform(np.diag(scale))
        return _coal_to_meshcat(obj.geometry)

    def set_robot_configuration(self, name: str, q: ArrayLike) -> None:
        """Move robot ``name`` (added with :meth:`add_robot`) to configuration ``q``."""
        import pinocchio as pin

        model, gmodel, data = self._robots[name]
        qv = as_array("q", q, (model.nq,))
        gdata = pin.GeometryData(gmodel)
        pin.forwardKinematics(model, data, qv)
        pin.updateGeometryPlacements(model, data, gmodel, gdata)
        for k, obj in enumerate(gmodel.geometryObjects):
            M = gdata.oMg[k].homogeneous
            self.vis[name][f"{k:03d}_{obj.name}"].set_transform(M)
            self._grow(_box_corners(obj.geometry) @ M[:3, :3].T + M[:3, 3])

    def __call__(self, configuration: Any, phase: str) -> None:
        """The :func:`armhand.ik.solve.solve_ik` callback: move the robot to
        ``configuration.physical_q`` (the first robot added whose model has that many joints),
        throttled to one frame per ``stream_interval_s`` within a phase (a new phase's first
        configuration is always sent). Live scenes send it to the server at once."""
        import time

        now = time.perf_counter()
        last_phase, last_time = self._stream_last
        if phase == last_phase and now - last_time < self.stream_interval_s:
            return
        q = np.asarray(configuration.physical_q, dtype=float)
        name = next((k for k, v in self._robots.items() if v[0].nq == q.shape[0]), None)
        if name is None:
            raise InputError("scene", f"no robot with {q.shape[0]} joints was added to stream")
        self.set_robot_configuration(name, q)
        self._stream_last = (phase, now)
        self.streamed += 1

    def animate_robot(
        self,
        name: str,
        configurations: Sequence[ArrayLike],
        fps: float = 10.0,
        loop: bool = True,
        shown: Mapping[str, Sequence[bool]] | None = None,
    ) -> None:
        """Play a sequence of configurations of robot ``name`` as a meshcat animation.

        ``shown`` maps paths of other drawn items (e.g. ``"targets/t0"``) to one flag per
        frame: the item is in place where its flag is true and moved 1000 km away (out of
        view) elsewhere, so one animation can show, e.g., each target's contacts in turn.
        """
        import meshcat.animation as ma
        import pinocchio as pin

        model, gmodel, data = self._robots[name]
        anim = ma.Animation(default_framerate=fps)
        gdata = pin.GeometryData(gmodel)
        away = make_transform(t=[1e6, 1e6, 1e6])
        flags = {path: list(v) for path, v in (shown or {}).items()}
        for path, v in flags.items():
            if len(v) != len(configurations):
                raise InputError(f"shown[{path!r}]", f"expected {len(configurations)} flags")
        for i, q in enumerate(configurations):
            qv = as_array(f"configurations[{i}]", q, (model.nq,))
            pin.forwardKinematics(model, data, qv)
            pin.updateGeometryPlacements(model, data, gmodel, gdata)
            with anim.at_frame(self.vis, i) as frame:
                for k, obj in enumerate(gmodel.geometryObjects):
                    frame[name][f"{k:03d}_{obj.name}"].set_transform(gdata.oMg[k].homogeneous)
                for path, v in flags.items():
                    frame[path].set_transform(np.eye(4) if v[i] else away)
        self.vis.set_animation(anim, play=True, repetitions=0 if loop else 1)

    # ---------------------------------------------------------------------------------- camera
    def set_camera(
        self,
        target: ArrayLike | None = None,
        distance: float | None = None,
        azimuth_deg: float = 35.0,
        elevation_deg: float = 25.0,
        fill: float = 0.8,
        aspect: float = 4.0 / 3.0,
        frame: ArrayLike | None = None,
    ) -> CameraView:
        """Aim the camera at ``target`` from ``distance``, looking down by ``elevation_deg``.

        Defaults frame everything drawn (:meth:`extent_points`; the ground does not count), or
        the points ``frame`` (K, 3) when given (a grasp: the object and its contacts): the
        target is moved until the projection of those points is centred, and the distance is the
        smallest at which all of them project inside ``fill`` of the view (in NDC, both axes)
        for a page of width/height ``aspect`` (see :class:`CameraView` for the projection).
        Meshcat's orbit controls turn about the world origin, so the scene (``/meshcat``) is
        shifted by ``-target``: dragging then orbits the target.
        """
        if not 0.0 < fill <= 1.0:
            raise InputError("fill", f"must be in (0, 1], got {fill}")
        if not -90.0 < elevation_deg < 90.0:
            raise InputError("elevation_deg", f"must be in (-90, 90) degrees, got {elevation_deg}")
        as_positive("aspect", aspect)
        if frame is None:
            lo, hi = self.bounds()
            corners = self.extent_points()
        else:
            corners = as_points("frame", frame)
            lo, hi = corners.min(axis=0), corners.max(axis=0)
        az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
        direction = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        c = (lo + hi) / 2 if target is None else as_array("target", target, (3,))
        d = float(distance) if distance is not None else 1.0
        for _ in range(1 if target is not None else 4):
            if distance is None:
                d = _fit_distance(corners, c, direction, fill, aspect)
            view = CameraView(c, c + d * direction, aspect=aspect)
            if target is not None:
                break
            ndc = view.project(corners)
            shift = (ndc.max(axis=0) + ndc.min(axis=0)) / 2  # centre of the projected box
            half_h = d * np.tan(np.radians(view.fov_deg) / 2)
            c = c + shift[0] * half_h * aspect * view.right + shift[1] * half_h * view.up
        offset = view.position - view.target
        self.vis.set_transform(make_transform(t=-view.target))  # "/meshcat": target -> origin
        self.vis[_DEFAULT_CAMERA].set_transform(np.eye(4))
        # meshcat's camera sits at /Cameras/default/rotated/<object>, whose frame is y-up.
        self.vis[_DEFAULT_CAMERA]["rotated"]["<object>"].set_property(
            "position", [float(offset[0]), float(offset[2]), float(-offset[1])]
        )
        self.camera = view
        return view

    def set_grasp_camera(
        self, contacts: ArrayLike, palm: ArrayLike, extent: ArrayLike | None = None
    ) -> CameraView:
        """Open the page on a grasp: the camera frames the bounding box of ``extent`` (the
        object's points; default the contacts) and the ``contacts`` (thumb first) in
        :data:`GRASP_FILL` of the view, looking down by :data:`GRASP_ELEVATION_DEG` from across
        the grasp: horizontally perpendicular to the axis from the thumb's contact to the other
        contacts' mean (both sides in view, side by side), on the side away from the ``palm``
        (the hand does not stand between the camera and the contacts); where the palm is
        above the grasp, on the side away from the robot's base (the world origin)."""
        P = as_points("contacts", contacts, min_count=2)
        E = P if extent is None else as_points("extent", extent)
        lo, hi = E.min(axis=0), E.max(axis=0)
        centre = (lo + hi) / 2
        axis = P[0, :2] - P[1:, :2].mean(axis=0)
        if np.linalg.norm(axis) < 1e-9:
            axis = np.array([1.0, 0.0])
        across = np.array([-axis[1], axis[0]]) / np.linalg.norm(axis)
        to_palm = as_array("palm", palm, (3,)) - centre
        side = float(across @ to_palm[:2])
        if abs(side) < 0.25 * float(np.linalg.norm(to_palm)):  # the palm above: away from base
            side = float(across @ -centre[:2])
        direction = -across if side > 0 else across
        return self.set_camera(
            azimuth_deg=float(np.degrees(np.arctan2(direction[1], direction[0]))),
            elevation_deg=GRASP_ELEVATION_DEG, fill=GRASP_FILL,
            frame=np.vstack([_corners(lo, hi), P]),
        )  # fmt: skip

    # ---------------------------------------------------------------------------------- export
    def html(self) -> str:
        """A self-contained HTML page of the scene (no network needed to view it)."""
        import meshcat

        if self.camera is None:
            self.set_camera()
        js_path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
        js = js_path.read_text(encoding="utf-8")
        cmds = "\n".join(
            'viewer.handle_command_bytearray(_b("' + base64.b64encode(c).decode("ascii") + '"));'
            for c in self._window.commands()
        )
        return (
            "<!DOCTYPE html>\n<html><head><meta charset=utf-8><title>armhand scene</title>"
            "<style>body{margin:0}#meshcat-pane{width:100vw;height:100vh;overflow:hidden}</style>"
            "</head><body><div id='meshcat-pane'></div>\n<script>" + js + "</script>\n<script>\n"
            "function _b(s){const r=atob(s);const a=new Uint8Array(r.length);"
            "for(let i=0;i<r.length;i++){a[i]=r.charCodeAt(i);}return a;}\n"
            "var viewer = new MeshCat.Viewer(document.getElementById('meshcat-pane'));\n"
            + cmds
            + "\n</script></body></html>\n"
        )

    def to_html(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`html` to ``path`` and return the path."""
        out = html_output_path("path", path)
        out.write_text(self.html(), encoding="utf-8")
        return out

    def show(self, height: int = 420) -> Any:
        """An inline Jupyter view (an iframe holding the static page); return it from a cell."""
        import warnings

        from IPython.display import HTML

        doc = _html.escape(self.html(), quote=True)
        with warnings.catch_warnings():  # IPython suggests IFrame, which cannot take a srcdoc
            warnings.simplefilter("ignore", UserWarning)
            return HTML(
                f'<iframe srcdoc="{doc}" style="width:100%;height:{height}px;border:none"></iframe>'
            )

    def close(self) -> None:
        """Stop the live server, if this scene started one (meshcat 0.3.2's ``vis.close()`` is
        broken: the server process is killed and reaped here). Safe to call twice."""
        proc, self._server_proc = self._server_proc, None
        if proc is not None:
            atexit.unregister(self.close)
            proc.kill()
            try:
                proc.wait(timeout=5)
            except Exception:  # noqa: BLE001 - a kill that is slow to land is not our error
                pass


@dataclass(frozen=True)
class CameraView:
    """The page's initial view: meshcat's perspective camera (vertical field of view
    ``fov_deg`` = 75 degrees, three.js ``PerspectiveCamera(75, ...)``) at ``position`` looking at
    ``target`` with the world z-axis up.

    A point X projects to normalised device coordinates ``(x, y)`` in [-1, 1]^2 (x right, y up)
    with camera axes ``f = (target - position) / |.|``, ``r = f x z / |.|``, ``u = r x f``:
    ``x = (X - C).r / (depth tan(fov/2) aspect)``, ``y = (X - C).u / (depth tan(fov/2))``,
    ``depth = (X - C).f``; pixel ``((x + 1) W / 2, (1 - y) H / 2)`` on a W x H page.
    """

    target: FloatArray
    position: FloatArray
    fov_deg: float = 75.0
    aspect: float = 4.0 / 3.0

    @property
    def forward(self) -> FloatArray:
        """Unit view direction ``f``."""
        f = np.asarray(self.target - self.position, dtype=float)
        return f / np.linalg.norm(f)

    @property
    def right(self) -> FloatArray:
        """Unit screen-right axis ``r``."""
        r = np.cross(self.forward, [0.0, 0.0, 1.0])
        return r / np.linalg.norm(r)

    @property
    def up(self) -> FloatArray:
        """Unit screen-up axis ``u``."""
        return np.cross(self.right, self.forward)

    def depths(self, points: ArrayLike) -> FloatArray:
        """Distance of each point in front of the camera, along the view direction."""
        return (np.asarray(points, dtype=float).reshape(-1, 3) - self.position) @ self.forward

    def project(self, points: ArrayLike) -> FloatArray:
        """``(N, 2)`` normalised device coordinates of ``points`` (see the class docstring)."""
        rel = np.asarray(points, dtype=float).reshape(-1, 3) - self.position
        depth = rel @ self.forward
        t = np.tan(np.radians(self.fov_deg) / 2)
        return np.column_stack(
            [(rel @ self.right) / (depth * t * self.aspect), (rel @ self.up) / (depth * t)]
        )

    def pixels(self, points: ArrayLike, width: int, height: int) -> FloatArray:
        """``(N, 2)`` pixel coordinates (column, row) on a ``width`` x ``height`` page."""
        ndc = self.project(points)
        return np.column_stack([(ndc[:, 0] + 1) * width / 2, (1 - ndc[:, 1]) * height / 2])


def _box_corners(geometry: Any) -> FloatArray:
    """The 8 corners of a coal geometry's local bounding box (its origin if it has none)."""
    try:
        geometry.computeLocalAABB()
        lo = np.asarray(geometry.aabb_local.min_, dtype=float)
        hi = np.asarray(geometry.aabb_local.max_, dtype=float)
    except (AttributeError, RuntimeError):
        return np.zeros((1, 3))
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        return np.zeros((1, 3))
    return _corners(lo, hi)


def _corners(lo: FloatArray, hi: FloatArray) -> FloatArray:
    """The 8 corners of the box ``[lo, hi]``."""
    return np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )


def subsample_frames(configurations: FloatArray, k: int) -> FloatArray:
    """At most ``k`` rows of an animation's configurations, evenly spaced, first and last
    kept."""
    if len(configurations) <= k:
        return configurations
    idx = np.unique(np.round(np.linspace(0, len(configurations) - 1, k)).astype(int))
    return configurations[idx]


def html_output_path(field: str, path: str | os.PathLike[str]) -> Path:
    """``path`` as a page to write, or an :class:`InputError` naming ``field`` when its folder
    does not exist or it is a folder itself (checked before any work is done)."""
    out = Path(path)
    if out.is_dir():
        raise InputError(field, f"'{out}' is a folder; expected a file name such as scene.html")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        what = "is not a folder" if parent.exists() else "does not exist"
        raise InputError(field, f"cannot write '{out}': the folder '{parent}' {what}")
    return out


def _fit_distance(
    corners: FloatArray, target: FloatArray, direction: FloatArray, fill: float, aspect: float
) -> float:
    """The smallest camera distance along ``direction`` from ``target`` at which every corner is
    in front of the camera and projects inside ``[-fill, fill]^2`` (bisection, 60 steps); 1 m
    for a scene of a single point (or nothing drawn). The camera comes no nearer than 1 % of
    the scene's size to any corner: where the corners lie nearly along the line of sight, that
    closest approach, not the border of ``fill``, is what binds."""
    size = float(np.linalg.norm(corners.max(axis=0) - corners.min(axis=0)))
    if size < 1e-9:
        return 1.0
    scale = size

    def fits(d: float) -> bool:
        view = CameraView(target, target + d * direction, aspect=aspect)
        if np.any(view.depths(corners) <= 0.01 * scale):
            return False
        return bool(np.all(np.abs(view.project(corners)) <= fill))

    lo, hi = 0.0, scale
    while not fits(hi):  # the projected box shrinks as the camera backs away
        lo, hi = hi, 2.0 * hi
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if fits(mid) else (mid, hi)
    return hi


def _rotation_y_to(d: FloatArray) -> FloatArray:
    """A rotation mapping +Y onto the unit vector ``d``."""
    y = np.array([0.0, 1.0, 0.0])
    v = np.cross(y, d)
    c = float(np.dot(y, d))
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    from armhand.core.frames import skew

    K = skew(v)
    return np.eye(3) + K + K @ K * (1.0 / (1.0 + c))


def build_scene(
    robot: Any,
    q: np.ndarray,
    object_path: str | None = None,
    object_at: list[float] | None = None,
    live: bool = False,
    mu: float | None = None,
) -> Any:
    """A :class:`Scene` with the robot at ``q``, its fingertip contacts (with
    friction cones of coefficient ``mu``, if given) and frames, optionally an object resting on
    the ``z = 0`` plane below the home palm, a ground grid at the robot base (``z = 0``) and the
    camera framing robot and object."""
    scene = Scene(live=live)
    scene.add_robot("robot", robot.model, robot.visual_model, q)
    fk = robot.forward_kinematics(q)
    scene.add_contacts("fingertips", fk.positions, fk.normals, mu=mu, length=0.04)
    scene.add_frame("palm", fk.palm, scale=0.06)
    scene.add_frame("base", np.eye(4), scale=0.15)
    if object_path is not None:
        from armhand.core.objects import resolve_object

        obj = resolve_object(object_path, field="--object")
        if object_at is None:
            home_palm = robot.palm_pose(robot.q_home)[:3, 3]
            obj = obj.resting_at(home_palm[:2], 0.0)
        else:
            obj = obj.translated(np.asarray(object_at) - obj.centroid)
        if obj.faces is not None:
            scene.add_mesh("object", obj.points, obj.faces, color=0x3070D0)
        else:
            scene.add_points("object", obj.points, color=(0.2, 0.45, 0.85))
    scene.add_ground(z=0.0)
    scene.set_camera()
    return scene
