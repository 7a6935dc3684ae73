"""Named objects (armhand.core.objects.catalogue), exact coal primitives, degenerate clouds.

Independent references: the table plane ``z = 0`` and the exact surfaces of the primitives for
the placements; closed-form volumes of revolved profiles (frustums of regular polygons, and the
smooth integral for a fine discretisation); trimesh (a peer) for watertightness; closed-form
signed distance functions (sphere, box, cylinder) and the ellipsoid's Lagrange condition for
coal's distances; hand-made degenerate clouds for the input checks.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from armhand.core.errors import InputError
from armhand.core.objects import (
    BUILTIN_OBJECTS,
    Box,
    Cylinder,
    Ellipsoid,
    ObjectModel,
    Primitive,
    Sphere,
    builtin_object,
    describe_objects,
    load_object,
    resolve_object,
    write_ply,
)
from armhand.core.objects.catalogue import cup, wine_bottle

THESIS_OBJECTS = ("apple", "speaker", "bottle", "cup")  # Section 5.3, Fig. 5.7


def _polygon_factor(segments: int) -> float:
    """Area of the regular ``segments``-gon inscribed in the unit circle, over pi."""
    return segments / (2 * np.pi) * np.sin(2 * np.pi / segments)


def _frustum(h: float, r1: float, r2: float) -> float:
    return np.pi * h / 3 * (r1 * r1 + r1 * r2 + r2 * r2)


# ------------------------------------------------------------------ the registry
def test_registry_holds_the_thesis_objects_and_the_plain_shapes():
    for name in THESIS_OBJECTS + ("box", "can", "sphere", "ellipsoid", "mug"):
        assert name in BUILTIN_OBJECTS
        obj = builtin_object(name)
        assert isinstance(obj, ObjectModel) and obj.name == name and obj.faces is not None
        assert obj.volume > 0
        # a fingertip grasp of a Barrett hand (span up to ~0.2 m): some horizontal width fits
        lo, hi = obj.bounds
        assert 0.02 <= min(hi[:2] - lo[:2]) <= 0.15, name
        assert builtin_object(name) is not obj  # a fresh object each call


@pytest.mark.parametrize("name", list(BUILTIN_OBJECTS))
def test_meshes_are_closed_and_outward(name):
    import trimesh

    obj = builtin_object(name)
    peer = trimesh.Trimesh(obj.points, obj.faces, process=False)
    assert peer.is_watertight and peer.is_winding_consistent, name
    assert obj.volume == pytest.approx(abs(peer.volume), rel=1e-9)


def test_cup_volume_against_the_frustum_closed_form():
    R, r, H, w, b, n = 0.04, 0.03, 0.10, 0.003, 0.005, 32
    obj = cup(R, r, H, w, b, n)
    r_in = r - w + (R - r) / H * b  # the inner wall at the floor, parallel to the outer one
    expected = _polygon_factor(n) * (_frustum(H, r, R) - _frustum(H - b, r_in, R - w))
    assert obj.volume == pytest.approx(expected, rel=1e-12)
    lo, hi = obj.bounds
    np.testing.assert_allclose(lo, [-R, -R, 0.0], atol=1e-15)
    np.testing.assert_allclose(hi, [R, R, H], atol=1e-15)


@pytest.mark.slow
def test_bottle_volume_converges_to_the_smooth_profile_integral():
    R, body, sh, rn, H = 0.038, 0.19, 0.045, 0.0145, 0.30
    # int_0^1 ((1 + cos pi s) / 2) ds = 1/2, int_0^1 ((1 + cos pi s) / 2)^2 ds = 3/8
    shoulder = sh * (rn**2 + rn * (R - rn) + (R - rn) ** 2 * 3 / 8)
    smooth = np.pi * (R**2 * body + shoulder + rn**2 * (H - body - sh))
    fine = wine_bottle(R, body, sh, rn, H, segments=1024, shoulder_steps=512)
    assert fine.volume == pytest.approx(smooth, rel=1e-4)
    coarse = wine_bottle()  # the default: within the polygon factor of the smooth shape
    assert coarse.volume == pytest.approx(smooth * _polygon_factor(32), rel=2e-3)
    lo, hi = coarse.bounds
    assert lo[2] == 0.0 and hi[2] == pytest.approx(H) and hi[0] == pytest.approx(R)


@given(
    name=st.sampled_from(sorted(BUILTIN_OBJECTS)),
    x=st.floats(-1.0, 1.0),
    y=st.floats(-1.0, 1.0),
    yaw=st.floats(-2 * np.pi, 2 * np.pi),
)
def test_every_builtin_placed_rests_upright_on_the_table(name, x, y, yaw):
    obj = builtin_object(name)
    placed = obj.placed(x, y, yaw)
    lo, hi = placed.bounds
    assert abs(lo[2]) <= 1e-9  # on the table top z = 0
    np.testing.assert_allclose(placed.object_in_base[:3, 2], [0.0, 0.0, 1.0], atol=1e-12)
    # the height is kept (upright, not tipped)
    assert hi[2] - lo[2] == pytest.approx(np.ptp(obj.points[:, 2]), abs=1e-12)
    # the model-frame box centre over (x, y)
    model_lo, model_hi = obj.bounds
    c = placed.object_in_base @ np.r_[(model_lo + model_hi) / 2, 1.0]
    np.testing.assert_allclose(c[:2], [x, y], atol=1e-9)
    if isinstance(obj, Primitive):  # the exact surface does not dip below the table either
        p, _ = placed.sample(200, np.random.default_rng(0))
        assert p[:, 2].min() >= -1e-9


# ------------------------------------------------------------------ resolving names
def test_resolve_builtin_names_and_files(tmp_path):
    for name in BUILTIN_OBJECTS:
        assert resolve_object(name).name == name
    box = builtin_object("box").placed(0.1, 0.2, 0.3)
    write_ply(tmp_path / "thing.ply", box)
    got = resolve_object(str(tmp_path / "thing.ply"))
    assert got.name == "thing"
    np.testing.assert_allclose(got.points, box.points, atol=1e-6)


def test_resolve_ycb_scans_from_a_shared_folder(tmp_path):
    ycb = tmp_path / "data" / "objects" / "ycb"
    ycb.mkdir(parents=True)
    write_ply(ycb / "widget.ply", builtin_object("can"))
    write_ply(ycb / "apple.ply", builtin_object("box"))  # a scan named like a built-in
    got = resolve_object("widget", shared_dir=tmp_path)
    assert got.name == "widget" and len(got.faces) == len(builtin_object("can").faces)
    assert isinstance(resolve_object("apple", shared_dir=tmp_path), Primitive)  # built-in first
    scan = resolve_object("ycb:apple", shared_dir=tmp_path)
    assert not isinstance(scan, Primitive) and len(scan.points) == 8
    with pytest.raises(InputError, match=r"no YCB scan 'nothing.ply'"):
        resolve_object("ycb:nothing", shared_dir=tmp_path)


def test_resolve_ycb_from_the_environment(tmp_path, monkeypatch):
    ycb = tmp_path / "data" / "objects" / "ycb"
    ycb.mkdir(parents=True)
    write_ply(ycb / "widget.ply", builtin_object("can"))
    monkeypatch.setenv("ARMHAND_SHARED", str(tmp_path))
    assert resolve_object("widget").name == "widget"


@pytest.mark.shared
def test_resolve_the_real_ycb_scans(shared_data):
    index = json.loads((shared_data / "objects" / "ycb" / "index.json").read_text())
    shared = shared_data.parent
    banana = resolve_object("banana", shared_dir=shared)
    np.testing.assert_allclose(
        np.ptp(banana.points, axis=0), index["banana"]["extents_m"], atol=1e-4
    )
    scan = resolve_object("ycb:apple", shared_dir=shared)
    np.testing.assert_allclose(np.ptp(scan.points, axis=0), index["apple"]["extents_m"], atol=1e-4)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("aple", r"'aple' is not a built-in object.*did you mean 'apple'\?"),
        ("teapot", r"'teapot' is not a built-in object, a YCB scan or a file \(built-in: apple"),
        ("missing.ply", r"file 'missing.ply' not found"),
        ("no/such/dir/x.obj", r"file 'no/such/dir/x.obj' not found"),
        ("", r"expected a name or a file path"),
    ],
)
def test_unknown_objects_give_one_line_errors_listing_the_names(tmp_path, text, message):
    with pytest.raises(InputError, match=message) as info:
        resolve_object(text, shared_dir=tmp_path)
    assert info.value.field == "object" and "\n" not in str(info.value)
    if text:
        assert all(name in str(info.value) for name in BUILTIN_OBJECTS)


def test_a_folder_is_not_an_object(tmp_path):
    with pytest.raises(InputError, match=r"is a folder"):
        resolve_object(str(tmp_path), shared_dir=tmp_path)
    with pytest.raises(InputError, match=r"'cube' is not a built-in object \(built-in: apple"):
        builtin_object("cube")


# ------------------------------------------------------------------ the listing
def test_describe_objects_lists_what_resolves_with_its_size(tmp_path):
    ycb = tmp_path / "data" / "objects" / "ycb"
    ycb.mkdir(parents=True)
    write_ply(ycb / "widget.ply", builtin_object("can").placed(0.3, 0.0, 0.4))  # no index.json
    write_ply(ycb / "mug.ply", builtin_object("speaker"))
    listed = describe_objects(tmp_path)
    names = [d["name"] for d in listed]
    assert names == list(BUILTIN_OBJECTS) + ["ycb:mug", "widget"]
    assert json.loads(json.dumps(listed)) == listed  # plain JSON types
    for d in listed:
        assert set(d) == {"name", "kind", "description", "size_m"} and d["description"]
        assert d["kind"] == ("builtin" if d["name"] in BUILTIN_OBJECTS else "ycb")
        obj = resolve_object(d["name"], shared_dir=tmp_path)
        np.testing.assert_allclose(d["size_m"], np.ptp(obj.points, axis=0), atol=1e-6)


# ------------------------------------------------------------------ exact coal primitives
def _sdf_box(p: np.ndarray, half: np.ndarray) -> np.ndarray:
    q = np.abs(p) - half
    return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)


def _sdf_cylinder(p: np.ndarray, r: float, h: float) -> np.ndarray:
    dr, dz = np.hypot(p[:, 0], p[:, 1]) - r, np.abs(p[:, 2]) - h
    return np.hypot(np.maximum(dr, 0), np.maximum(dz, 0)) + np.minimum(np.maximum(dr, dz), 0)


def _sdf_ellipsoid(p: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """The closest point ``x = a^2 p / (t + a^2)`` (Lagrange), ``t`` the one root of the
    decreasing ``F(t) = sum (a_i p_i / (t + a_i^2))^2 - 1`` on ``(-min a^2, inf)``, by bisection."""
    out = np.empty(len(p))
    a2 = axes**2
    for k, q in enumerate(p):
        lo, hi = -a2.min(), 1.0
        for _ in range(200):
            t = 0.5 * (lo + hi)
            lo, hi = (t, hi) if np.sum((axes * q / (t + a2)) ** 2) > 1 else (lo, t)
        x = a2 * q / (0.5 * (lo + hi) + a2)
        out[k] = np.linalg.norm(q - x) * (1 if np.sum((q / axes) ** 2) > 1 else -1)
    return out


_PRIMITIVES = {
    "sphere": lambda d: (Sphere(d[0]), lambda p: np.linalg.norm(p, axis=1) - d[0], d[0]),
    "box": lambda d: (Box(*d), lambda p: _sdf_box(p, np.asarray(d)), d[2]),
    "cylinder": lambda d: (Cylinder(d[0], d[1]), lambda p: _sdf_cylinder(p, d[0], d[1]), d[1]),
    "ellipsoid": lambda d: (Ellipsoid(*d), lambda p: _sdf_ellipsoid(p, np.asarray(d)), d[2]),
}


def _point_distances(obstacle, points: np.ndarray, query) -> np.ndarray:
    import coal

    from robots.environment import distance_request

    request = distance_request()
    out = []
    for p in points:
        result = coal.DistanceResult()
        tf = coal.Transform3s(np.eye(3), p)
        out.append(
            coal.distance(query, tf, obstacle.geometry, obstacle._transform, request, result)
        )
    return np.array(out)


@given(
    kind=st.sampled_from(sorted(_PRIMITIVES)),
    dims=st.tuples(*[st.floats(0.01, 0.08)] * 3),
    x=st.floats(-0.8, 0.8),
    y=st.floats(-0.8, 0.8),
    yaw=st.floats(-np.pi, np.pi),
    seed=st.integers(0, 2**16),
)
def test_obstacles_of_primitives_have_the_exact_signed_distance(kind, dims, x, y, yaw, seed):
    """A point (coal's zero capsule, run by GJK/EPA like the robot's capsules) against the
    obstacle of a placed primitive: coal's signed distance equals the closed form in the frame
    of the placement ``(x, y, half height)``, turned by ``yaw``, inside points included."""
    import coal

    from robots.environment import Obstacle

    obj, sdf, half_height = _PRIMITIVES[kind](dims)
    placed = obj.placed(x, y, yaw)
    rng = np.random.default_rng(seed)
    half = np.ptp(obj.points, axis=0) / 2  # the shape's half extents
    local = rng.uniform(-1.6, 1.6, size=(40, 3)) * half
    local[:20] *= 0.4  # inside (or mostly, for the round shapes)
    Rz = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    centre = np.array([x, y, half_height])
    points = local @ Rz.T + centre
    expected = sdf(local)
    assert (expected < 0).any()
    by_pose = Obstacle.from_object(obj, placed.object_in_base)
    for obstacle in (
        Obstacle.from_object(placed),
        by_pose,
        Obstacle.from_object(placed, None, False),
    ):
        got = _point_distances(obstacle, points, coal.Capsule(0.0, 0.0))
        np.testing.assert_allclose(got, expected, atol=1e-6)
    if kind != "cylinder":  # coal 3.0: a sphere centre inside a cylinder (Cylinder.coal_shape)
        got = _point_distances(by_pose, points, coal.Sphere(0.0))
        np.testing.assert_allclose(got, expected, atol=1e-6)


# ------------------------------------------------------------------ degenerate clouds
def _tilted(points: np.ndarray) -> np.ndarray:
    """Turned off the axes and moved, so that no check can rely on a zero coordinate."""
    from armhand.core.frames import rotation_about

    R = rotation_about(np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0), 0.7)
    return points @ R.T + np.array([0.4, -0.2, 0.1])


_RNG = np.random.default_rng(5)
_DEGENERATE = {
    "same": (np.tile([0.1, 0.2, 0.3], (20, 1)), r"all 20 points are the same point"),
    "line": (_tilted(np.outer(np.linspace(0, 0.1, 20), [1.0, 0.0, 0.0])), r"all lie on one line"),
    "sheet": (
        _tilted(np.column_stack([_RNG.uniform(0, 0.1, (50, 2)), np.zeros(50)])),
        r"all lie in one plane \(a flat sheet",
    ),
    "tiny": (_RNG.uniform(0, 5e-4, (30, 3)), r"span only 0.000\d+ m \(< 0.001 m\): too small"),
}


@pytest.mark.parametrize("case", sorted(_DEGENERATE))
def test_degenerate_clouds_are_rejected_from_arrays_and_files(tmp_path, case):
    points, message = _DEGENERATE[case]
    with pytest.raises(InputError, match=message) as info:
        ObjectModel("c", points)
    assert info.value.field == "object 'c' points" and "\n" not in str(info.value)
    for suffix in (".xyz", ".npy"):
        path = tmp_path / f"{case}{suffix}"
        np.save(path, points) if suffix == ".npy" else np.savetxt(path, points)
        with pytest.raises(InputError, match=message) as info:
            load_object(path)
        assert info.value.field == "object" and f"{case}{suffix}" in str(info.value)
        assert "\n" not in str(info.value)


def test_a_flat_mesh_is_rejected_and_thin_objects_are_kept():
    square = np.array([[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0], [0, 0.1, 0]], float)
    with pytest.raises(InputError, match=r"all lie in one plane"):
        ObjectModel("sheet", _tilted(square), np.array([[0, 1, 2], [0, 2, 3]]))
    card = Box(0.043, 0.027, 0.0004)  # a credit card, 0.8 mm thick: a real object
    assert card.volume == pytest.approx(0.086 * 0.054 * 0.0008)
    bead = ObjectModel("bead", Sphere(0.0006).sample(40, np.random.default_rng(0))[0])
    assert bead.outward_normals.shape == (40, 3)  # 1.2 mm across: kept


def test_non_finite_and_too_few_points(tmp_path):
    pts = _RNG.normal(scale=0.05, size=(30, 3))
    for bad in (np.nan, np.inf):
        arr = pts.copy()
        arr[7, 1] = bad
        with pytest.raises(InputError, match=r"object 'c' points: contains NaN or infinite"):
            ObjectModel("c", arr)
        np.savetxt(tmp_path / "bad.xyz", arr)
        with pytest.raises(InputError, match=r"bad.xyz': points\[7\] is not finite"):
            load_object(tmp_path / "bad.xyz")
    few = ObjectModel("few", pts[:6])  # a convex obstacle of 6 points is fine ...
    assert few.coal_geometry()[0] is not None
    with pytest.raises(InputError, match=r"needs >= 10 distinct points, got 6; give the normals"):
        few.sample(5, np.random.default_rng(0))  # ... but its normals cannot be estimated
    given_normals = ObjectModel("few", pts[:6], normals=pts[:6])
    assert given_normals.sample(3, np.random.default_rng(0))[0].shape == (3, 3)
    repeated = np.repeat(pts[:5], 6, axis=0)  # 30 points, 5 distinct
    with pytest.raises(InputError, match=r"needs >= 10 distinct points, got 5"):
        ObjectModel("rep", repeated).sample(5, np.random.default_rng(0))
    np.savetxt(tmp_path / "rep.xyz", repeated)
    with pytest.raises(InputError, match=r"rep.xyz': .*>= 10 distinct points, got 5 \(30 in all\)"):
        load_object(tmp_path / "rep.xyz")


def test_repeated_points_get_the_normals_of_the_distinct_cloud():
    """Each point repeated 12 times (k = 12) used to fill its neighbourhood with copies of
    itself (zero scatter, arbitrary normals: a mean error of 62 degrees measured); now the
    estimate runs on the distinct points, whose normals are the sphere's radial ones."""
    p, _ = Sphere(0.05).sample(200, np.random.default_rng(0))
    single = ObjectModel("s", p).outward_normals
    repeated = ObjectModel("r", np.repeat(p, 12, axis=0)).outward_normals
    np.testing.assert_allclose(repeated, np.repeat(single, 12, axis=0), atol=1e-12)
    radial = p / np.linalg.norm(p, axis=1, keepdims=True)
    assert np.degrees(np.arccos(np.clip(np.sum(single * radial, 1), -1, 1))).mean() < 6.0
