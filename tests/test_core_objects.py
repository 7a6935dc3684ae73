"""The one object type (armhand.core.objects): loaders, orientation, sampling, normals, pose.

Every check is against something independent of the code under test: closed-form areas and
volumes, trimesh (a peer) for mesh volumes and file writing, Heron's formula for face areas,
point-in-triangle assignment for the sampling histogram, analytic normals of spheres, boxes and
tori, and hypothesis for the rigid-motion equivariance of normal estimation.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from armhand.core.errors import InputError
from armhand.core.frames import rotation_about
from armhand.core.objects import (
    Box,
    Cylinder,
    Ellipsoid,
    ObjectModel,
    Sphere,
    estimate_normals,
    load_object,
)
from armhand.core.objects.normals import pca_normals


def _angles(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.arccos(np.clip(np.einsum("ij,ij->i", a, b), -1.0, 1.0))


def _chi2_bound(dof: int) -> float:
    """A generous upper bound for a chi-square statistic: mean + 6 standard deviations."""
    return dof + 6.0 * np.sqrt(2.0 * dof)


def test_load_object_mesh_and_cloud(tmp_path):
    import trimesh

    from armhand.core.objects import load_object

    box = trimesh.creation.box(extents=[0.1, 0.2, 0.3])
    box.export(tmp_path / "box.ply")
    obj = load_object(tmp_path / "box.ply")
    lo, hi = obj.bounds
    np.testing.assert_allclose(hi - lo, [0.1, 0.2, 0.3], atol=1e-9)
    moved = obj.resting_at(np.array([0.5, 0.0]), 0.0)
    assert moved.bounds[0][2] == pytest.approx(0.0)
    np.testing.assert_allclose((moved.bounds[0] + moved.bounds[1])[:2] / 2, [0.5, 0.0])
    np.savetxt(tmp_path / "c.xyz", np.random.default_rng(0).normal(size=(20, 3)))
    assert load_object(tmp_path / "c.xyz").faces is None
    (tmp_path / "bad.xyz").write_text("1 2\n3 4\n")
    with pytest.raises(InputError, match="object: .*expected N x 3"):
        load_object(tmp_path / "bad.xyz")
    (tmp_path / "x.foo").write_text("")
    with pytest.raises(InputError, match="unsupported file type '.foo'"):
        load_object(tmp_path / "x.foo")


def _closed_and_outward(faces: np.ndarray) -> bool:
    """Every directed edge once and its reverse once: closed, consistently oriented."""
    directed = [(int(f[i]), int(f[(i + 1) % 3])) for f in faces for i in range(3)]
    return len(set(directed)) == len(directed) and set(directed) == {(b, a) for a, b in directed}


def test_packaged_mug_is_the_generated_closed_mesh():
    from armhand.core.examples import example_path
    from armhand.core.objects import load_object, mug

    m, f = mug(), load_object(example_path("mug", "object"))
    np.testing.assert_allclose(f.points, m.points, atol=5e-7)  # 6 decimals in the PLY
    np.testing.assert_array_equal(f.faces, m.faces)
    # two closed components (body, handle), each outward: positive divergence-theorem volume
    in_body = m.faces.max(axis=1) < 2 + 4 * 32  # the body's vertices: 2 on the axis, 4 rings
    body, handle = m.faces[in_body], m.faces[~in_body]
    assert handle.min() >= 2 + 4 * 32  # no triangle joins the two
    assert _closed_and_outward(body) and _closed_and_outward(handle)

    def volume(tris: np.ndarray) -> float:
        a, b, c = (m.points[tris[:, k]] for k in range(3))
        return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6)

    n, R, H, w = 32, 0.04, 0.095, 0.004  # a polygonal cylinder minus its polygonal cavity
    assert volume(body) == pytest.approx(
        n / 2 * np.sin(2 * np.pi / n) * (R**2 * H - (R - w) ** 2 * (H - w)), rel=1e-12
    )
    # Pappus: the tube's 12-gon section area x its centre line's length (an arc inside the wall)
    t0 = np.arccos((0.01 - w / 2) / 0.03)
    section = 12 / 2 * np.sin(2 * np.pi / 12) * 0.006**2
    assert volume(handle) == pytest.approx(section * 0.03 * 2 * t0, rel=0.01)
    lo, hi = m.bounds
    np.testing.assert_allclose(lo[2], 0.0, atol=1e-15)
    np.testing.assert_allclose(hi[2], H)


def test_mesh_files_round_trip_through_trimesh(tmp_path):
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=2, radius=0.05)
    for suffix in (".ply", ".obj", ".stl"):
        ico.export(tmp_path / f"ico{suffix}")
        obj = load_object(tmp_path / f"ico{suffix}")
        assert obj.name == "ico" and obj.faces is not None
        # STL stores each triangle's corners: they are merged back into the shared vertices
        assert len(obj.points) == len(ico.vertices)
        np.testing.assert_allclose(
            np.unique(obj.points.round(6), axis=0), np.unique(ico.vertices.round(6), axis=0)
        )
        assert obj.area == pytest.approx(ico.area, rel=1e-6)  # trimesh as a peer
        assert obj.volume == pytest.approx(ico.volume, rel=1e-6)
        p, n = obj.sample(200, np.random.default_rng(0))
        assert np.all(np.einsum("ij,ij->i", n, p) < 0)  # inward on a sphere: against p


def test_cloud_files_round_trip(tmp_path):
    import trimesh

    rng = np.random.default_rng(3)
    v = rng.normal(size=(50, 3))
    pts = 0.05 * v / np.linalg.norm(v, axis=1, keepdims=True)
    out = pts / 0.05
    np.savetxt(tmp_path / "a.xyz", pts)
    np.savetxt(tmp_path / "a.txt", np.hstack([pts, out]))
    np.savetxt(tmp_path / "a.csv", pts, delimiter=",")
    np.save(tmp_path / "a.npy", pts)
    trimesh.PointCloud(pts).export(tmp_path / "a.ply")
    for name in ("a.xyz", "a.txt", "a.csv", "a.npy", "a.ply"):
        obj = load_object(tmp_path / name)
        assert obj.faces is None, name
        np.testing.assert_allclose(obj.points, pts, atol=1e-7, err_msg=name)
        # given (a.txt: x y z nx ny nz) or estimated, the normals point out of the sphere
        assert np.all(np.einsum("ij,ij->i", obj.outward_normals, out) > 0.9), name
    np.testing.assert_allclose(load_object(tmp_path / "a.txt").outward_normals, out, atol=1e-7)


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        (
            "nan.xyz",
            "0 0 0\n1 0 0\nnan 1 0\n" + "0 1 1\n" * 10,
            r"nan.xyz': points\[2\] is not finite",
        ),
        (
            "few.xyz",
            "0 0 0\n1 0 0\n0 1 0\n0 0 1\n",
            r"few.xyz': a point cloud needs >= 10 points, got 4",
        ),
        ("empty.xyz", "", r"empty.xyz': expected N x 3"),
        ("cols.csv", "1,2\n3,4\n", r"cols.csv': expected N x 3"),
        ("words.txt", "a b c\n", r"cannot read point cloud '.*words.txt'"),
        ("line.xyz", "".join(f"{k} {2 * k} 0\n" for k in range(12)), r"all lie on one line"),
        ("bad.ply", "ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n", r"bad.ply'"),
        ("x.foo", "", r"unsupported file type '.foo'"),
    ],
)
def test_malformed_files_give_one_line_errors_naming_the_file(tmp_path, name, content, message):
    (tmp_path / name).write_text(content)
    with pytest.raises(InputError, match=message) as info:
        load_object(tmp_path / name)
    assert info.value.field == "object" and "\n" not in str(info.value)


def test_bad_fields_are_named():
    cube = Box(0.01, 0.01, 0.01)
    with pytest.raises(InputError, match=r"faces\[1\]: index out of range for 8 points"):
        ObjectModel("m", cube.points, np.array([[0, 1, 2], [0, 1, 8]]))
    with pytest.raises(InputError, match=r"object 'c' points: contains NaN"):
        ObjectModel("c", np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [np.nan, 0, 1]]))
    with pytest.raises(InputError, match=r"expected at least 4 points, got 3"):
        ObjectModel("c", np.eye(3))
    with pytest.raises(InputError, match=r"normals: expected one per point \(8\), got 2"):
        ObjectModel("c", cube.points, normals=np.eye(3)[:2])
    with pytest.raises(InputError, match=r"orient: expected 'winding' or 'centroid'"):
        ObjectModel("c", cube.points, cube.faces, orient="up")
    flat = np.array([[x, y, 0.0] for x in range(3) for y in range(3)])
    with pytest.raises(InputError, match=r"object 'flat' points: all lie in one plane"):
        ObjectModel("flat", flat)
    with pytest.raises(InputError, match=r"k = 12 neighbours needs >= 12 points, got 9"):
        estimate_normals(flat)


# ------------------------------------------------------------------ orientation, area, volume
def test_either_winding_and_each_component_is_turned_outward():
    a, b = Box(0.02, 0.03, 0.04), Box(0.01, 0.01, 0.01).translated([0.2, 0.0, 0.0])
    faces = np.vstack([a.faces, b.faces[:, ::-1] + 8])  # the second cube wound inside out
    both = ObjectModel("two", np.vstack([a.points, b.points]), faces)
    assert both.volume == pytest.approx(8 * (0.02 * 0.03 * 0.04 + 0.01**3), rel=1e-12)
    p, n = both.sample(2000, np.random.default_rng(0))
    centre = np.where((p[:, 0] > 0.1)[:, None], [0.2, 0.0, 0.0], [0.0, 0.0, 0.0])
    assert np.all(np.einsum("ij,ij->i", n, centre - p) > 0)  # inward, towards each centre
    # the centroid rule, face by face, on one cube with scrambled windings
    flip = np.random.default_rng(1).uniform(size=12) < 0.5
    scrambled = np.where(flip[:, None], a.faces[:, ::-1], a.faces)
    obj = ObjectModel("c", a.points, scrambled, orient="centroid")
    p, n = obj.sample(500, np.random.default_rng(0))
    assert np.all(np.einsum("ij,ij->i", n, -p) > 0)
    assert obj.volume == pytest.approx(8 * 0.02 * 0.03 * 0.04, rel=1e-12)


def test_mesh_area_and_volume_against_closed_forms():
    a, b, c = 0.05, 0.03, 0.08
    box = Box(a, b, c)
    assert box.area == pytest.approx(8 * (a * b + a * c + b * c), rel=1e-12)
    assert box.volume == pytest.approx(8 * a * b * c, rel=1e-12)
    # the cylinder's mesh is a regular n-gon prism: exact polygon formulas
    r, h, n = 0.035, 0.06, 24
    cyl = Cylinder(r, h, segments=n)
    polygon = n / 2 * r**2 * np.sin(2 * np.pi / n)
    assert cyl.volume == pytest.approx(polygon * 2 * h, rel=1e-12)
    assert cyl.area == pytest.approx(2 * polygon + n * 2 * r * np.sin(np.pi / n) * 2 * h, rel=1e-12)
    # the UV sphere converges to 4 pi r^2 and 4/3 pi r^3 at second order in the resolution
    errs = []
    for k in (16, 32, 64):
        s = Sphere(0.05, segments=2 * k, rings=k)
        errs.append((4 * np.pi * 0.05**2 - s.area, 4 / 3 * np.pi * 0.05**3 - s.volume))
    e = np.array(errs)
    assert np.all(e > 0)  # inscribed
    np.testing.assert_allclose(e[:-1] / e[1:], 4.0, rtol=0.05)
    assert e[-1, 0] < 1e-3 * 4 * np.pi * 0.05**2
    ell = Ellipsoid(0.06, 0.04, 0.03)
    assert ell.volume == pytest.approx(4 / 3 * np.pi * 0.06 * 0.04 * 0.03, rel=0.02)


# ------------------------------------------------------------------ sampling
def _heron(tri: np.ndarray) -> np.ndarray:
    la, lb, lc = (np.linalg.norm(tri[:, i] - tri[:, (i + 1) % 3], axis=1) for i in range(3))
    s = (la + lb + lc) / 2
    return np.sqrt(np.maximum(s * (s - la) * (s - lb) * (s - lc), 0.0))


def test_mesh_sampling_is_area_uniform():
    """Faces of very different areas (a random convex hull): the count per face matches the
    area fraction (Heron's formula), the four midpoint sub-triangles of every face get a
    quarter each, and the normals are minus the outward face normals."""
    from scipy.spatial import ConvexHull

    rng = np.random.default_rng(11)
    pts = rng.normal(size=(14, 3)) * [0.05, 0.03, 0.02]
    hull = ConvexHull(pts)
    # Qhull winds its facets arbitrarily: the centroid rule (exact on a convex body) orients them
    obj = ObjectModel("hull", pts, hull.simplices.astype(np.int64), orient="centroid")
    n = 120_000
    p, nrm = obj.sample(n, np.random.default_rng(5))
    tri = pts[obj.faces]
    # assign each sample to a face by geometry: on its plane and inside it (barycentric)
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    plane_n = np.cross(e1, e2)
    plane_n /= np.linalg.norm(plane_n, axis=1, keepdims=True)
    dist = np.abs(np.einsum("fj,nfj->nf", plane_n, p[:, None] - tri[None, :, 0]))
    face = np.argmin(dist, axis=1)
    assert np.all(dist[np.arange(n), face] < 1e-12)
    counts = np.bincount(face, minlength=len(tri))
    expected = n * _heron(tri) / _heron(tri).sum()
    chi2 = float(np.sum((counts - expected) ** 2 / expected))
    assert chi2 < _chi2_bound(len(tri) - 1)
    # within faces: barycentric (u, v) of p = a + u e1 + v e2; the sub-triangles are
    # u + v < 1/2 (corner a), u > 1/2, v > 1/2, and the middle one
    d = p - tri[face, 0]
    g = np.stack([e1[face], e2[face]], axis=2)  # (n, 3, 2)
    uv = np.einsum("nij,nj->ni", np.linalg.pinv(g), d)
    u, v = uv[:, 0], uv[:, 1]
    assert np.all((u > -1e-9) & (v > -1e-9) & (u + v < 1 + 1e-9))
    sub = np.select([u + v < 0.5, u > 0.5, v > 0.5], [0, 1, 2], 3)
    sub_counts = np.bincount(sub, minlength=4)
    assert float(np.sum((sub_counts - n / 4) ** 2 / (n / 4))) < _chi2_bound(3)
    # inward: minus the outward normal of the face each sample lies on
    outward = np.where(
        (np.einsum("fj,fj->f", plane_n, tri[:, 0] - pts.mean(axis=0)) > 0)[:, None],
        plane_n,
        -plane_n,
    )
    np.testing.assert_allclose(nrm, -outward[face], atol=1e-12)


def test_exact_shapes_sample_uniformly_by_area():
    rng = np.random.default_rng(2)
    n = 60_000
    # Archimedes: on a sphere, z is uniform on [-r, r]
    p, _ = Sphere(0.05).sample(n, rng)
    counts = np.histogram(p[:, 2], bins=20, range=(-0.05, 0.05))[0]
    assert float(np.sum((counts - n / 20) ** 2 / (n / 20))) < _chi2_bound(19)
    # cylinder: side : each cap = 2 pi r 2h : pi r^2
    r, h = 0.035, 0.06
    p, _ = Cylinder(r, h).sample(n, rng)
    on_cap = np.abs(np.abs(p[:, 2]) - h) < 1e-12
    side, cap = 4 * np.pi * r * h, np.pi * r**2
    assert abs(on_cap.mean() - 2 * cap / (side + 2 * cap)) < 5 * np.sqrt(0.25 / n)
    # ellipsoid: its exact sampler against area-weighted sampling of a fine mesh of it (an
    # independent path), compared by octant-and-band histograms (two-sample chi-square)
    ell = Ellipsoid(0.06, 0.04, 0.03)
    fine = ObjectModel(
        "fine",
        Ellipsoid(0.06, 0.04, 0.03, segments=128, rings=64).points,
        Ellipsoid(0.06, 0.04, 0.03, segments=128, rings=64).faces,
    )
    pa, _ = ell.sample(n, rng)
    pb, _ = fine.sample(n, rng)

    def cells(x: np.ndarray) -> np.ndarray:
        band = np.minimum((np.abs(x[:, 2]) / 0.03 * 4).astype(int), 3)
        return (
            band * 4
            + (x[:, 0] > 0) * 2
            + (np.abs(x[:, 1]) > 0.5 * 0.04 * np.sqrt(1 - (x[:, 2] / 0.03) ** 2))
        )

    ca, cb = np.bincount(cells(pa), minlength=16), np.bincount(cells(pb), minlength=16)
    chi2 = float(np.sum((ca - cb) ** 2 / np.maximum(ca + cb, 1)))
    assert chi2 < _chi2_bound(15)
    # the old, non-uniform parametrisation (x = axes * v) would put far more samples on the
    # small-curvature ends than the mesh does: make sure this test would see it
    v = rng.normal(size=(n, 3))
    pc = v / np.linalg.norm(v, axis=1, keepdims=True) * ell.axes
    cc = np.bincount(cells(pc), minlength=16)
    assert float(np.sum((cc - cb) ** 2 / np.maximum(cc + cb, 1))) > 10 * _chi2_bound(15)


def test_cloud_sampling_draws_points_of_the_cloud_with_inward_normals():
    s = Sphere(0.05)
    pts, inward = s.sample(500, np.random.default_rng(0))
    cloud = ObjectModel("cloud", pts)
    p, n = cloud.sample(100, np.random.default_rng(1))
    assert len(np.unique(p, axis=0)) == 100  # without replacement while it can
    assert np.all(np.isin(p.view([("", p.dtype)] * 3), pts.view([("", pts.dtype)] * 3)))
    assert np.all(np.einsum("ij,ij->i", n, -p / 0.05) > 0.95)


# ------------------------------------------------------------------ normals of raw clouds
def test_pca_normals_on_a_sphere_stay_within_the_neighbourhood_cap():
    """The least-squares plane of points on a sphere cap is tilted from the true normal at the
    centre point by at most the cap's angular radius (measured from the neighbours)."""
    p, inward = Sphere(0.05).sample(2000, np.random.default_rng(4))
    est = estimate_normals(p, k=12)
    err = _angles(est, -inward)
    _, _, idx = pca_normals(p, 12)
    cap = np.max(np.arccos(np.clip(np.einsum("ij,ikj->ik", p, p[idx]) / 0.05**2, -1, 1)), axis=1)
    assert np.all(err <= cap)
    assert np.median(err) < np.radians(2.0)  # measured 1.2 degrees


def test_pca_normals_on_box_faces_are_exact_and_outward():
    box = Box(0.05, 0.03, 0.08)
    p, inward = box.sample(4000, np.random.default_rng(6))
    est = estimate_normals(p)
    _, _, idx = pca_normals(p, 12)
    reach = np.linalg.norm(p[idx] - p[:, None], axis=2).max(axis=1)
    to_edge = np.sort(np.abs(np.abs(p) - box.half), axis=1)[:, 1]
    flat = to_edge > reach  # the whole neighbourhood on one face: the plane fit is exact
    assert flat.sum() > 2000
    assert np.all(_angles(est[flat], -inward[flat]) < 1e-6)
    # near edges the normals blend two faces; still never more than 90 degrees from either
    assert np.mean(np.einsum("ij,ij->i", est, -inward) > 0) > 0.999


def _torus(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Area-uniform points on a torus (R = 0.05, r = 0.02) and its outward normals."""
    R, r = 0.05, 0.02
    u, v = rng.uniform(0, 2 * np.pi, size=(2, 4 * n))
    keep = rng.uniform(size=4 * n) < (R + r * np.cos(v)) / (R + r)  # area element R + r cos v
    u, v = u[keep][:n], v[keep][:n]
    ring = R + r * np.cos(v)
    pts = np.column_stack([ring * np.cos(u), ring * np.sin(u), r * np.sin(v)])
    out = np.column_stack([np.cos(v) * np.cos(u), np.cos(v) * np.sin(u), np.sin(v)])
    return pts, out


def test_propagated_orientation_is_right_where_the_centroid_rule_fails():
    """On a torus the inner ring's outward normals face the centroid: turning normals away from
    it is wrong there, propagation over the neighbour graph is right everywhere."""
    pts, out = _torus(4000, np.random.default_rng(8))
    prop = estimate_normals(pts, orient="propagate")
    cent = estimate_normals(pts, orient="centroid")
    assert np.all(np.einsum("ij,ij->i", prop, out) > 0)
    assert np.median(_angles(prop, out)) < np.radians(3.0)  # measured 2.1 degrees
    assert np.mean(np.einsum("ij,ij->i", cent, out) < 0) > 0.2  # measured 26 % wrong


@given(
    axis=st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda a: np.linalg.norm(a) > 0.1),
    angle=st.floats(-np.pi, np.pi),
    shift=st.tuples(*[st.floats(-1, 1)] * 3),
)
def test_normal_estimation_is_rotation_equivariant(axis, angle, shift):
    pts, _ = _torus(600, np.random.default_rng(9))
    R = rotation_about(np.array(axis), angle)
    moved = estimate_normals(pts @ R.T + np.array(shift))
    np.testing.assert_allclose(moved, estimate_normals(pts) @ R.T, atol=1e-6)


# ------------------------------------------------------------------ built-ins and pose
def test_built_in_shapes_are_the_one_object_type():
    import quality

    for shape in (Box(), Sphere(), Cylinder(), Ellipsoid()):
        assert isinstance(shape, ObjectModel) and shape.faces is not None
        assert shape.volume > 0 and shape.to_coal() is not None
    assert quality.Box is Box and quality.Sphere is Sphere
    assert not hasattr(quality, "MeshObject")


def test_placed_on_the_table_with_a_yaw_reports_its_pose():
    for obj in (Box(0.05, 0.03, 0.08), Cylinder(0.03, 0.05), Ellipsoid()):
        yaw = 0.7
        placed = obj.placed(0.6, -0.2, yaw)
        lo, hi = placed.bounds
        assert lo[2] == pytest.approx(0.0, abs=1e-12)
        T = placed.object_in_base
        # the model frame's x axis turned by yaw about the vertical, its origin over (x, y)
        np.testing.assert_allclose(T[:3, 0], [np.cos(yaw), np.sin(yaw), 0.0], atol=1e-12)
        np.testing.assert_allclose(T[:2, 3], [0.6, -0.2], atol=1e-12)
        np.testing.assert_allclose(placed.points, obj.points @ T[:3, :3].T + T[:3, 3], atol=1e-12)
        # absolute: placing an already moved object gives the same pose
        again = obj.translated([1.0, 2.0, 3.0]).placed(0.6, -0.2, yaw)
        np.testing.assert_allclose(again.object_in_base, T, atol=1e-12)
        # exact sampling moves with it (same draws, rigidly moved)
        p0, n0 = obj.sample(50, np.random.default_rng(1))
        p1, n1 = placed.sample(50, np.random.default_rng(1))
        np.testing.assert_allclose(p1, p0 @ T[:3, :3].T + T[:3, 3], atol=1e-12)
        np.testing.assert_allclose(n1, n0 @ T[:3, :3].T, atol=1e-12)
        np.testing.assert_allclose(placed.centroid, T[:3, 3], atol=1e-12)
    # a box's half height lifts its centre: z = c
    assert Box(0.05, 0.03, 0.08).placed(0.5, 0.0).object_in_base[2, 3] == pytest.approx(0.08)


def test_cloud_normals_move_with_the_cloud():
    pts, out = _torus(800, np.random.default_rng(12))
    cloud = ObjectModel("torus", pts)
    est = cloud.outward_normals
    moved = cloud.placed(0.4, 0.1, 1.2)
    R = moved.object_in_base[:3, :3]
    np.testing.assert_allclose(moved.outward_normals, est @ R.T, atol=1e-12)
    np.testing.assert_allclose(estimate_normals(moved.points), est @ R.T, atol=1e-6)


# ------------------------------------------------------------------ the real YCB meshes
@pytest.mark.shared
def test_ycb_meshes_load_with_outward_normals(shared_data):
    import trimesh

    ycb = shared_data / "objects" / "ycb"
    index = json.loads((ycb / "index.json").read_text())
    assert len(index) == 16
    for name, entry in index.items():
        obj = load_object(ycb / entry["file"])
        assert obj.orient == "winding", name
        np.testing.assert_allclose(np.ptp(obj.points, axis=0), entry["extents_m"], atol=1e-4)
        peer = trimesh.load(ycb / entry["file"], force="mesh")  # merged, trimesh's volume
        assert obj.volume > 0, name
        assert obj.volume == pytest.approx(abs(peer.volume), rel=0.02), name


@pytest.mark.shared
@pytest.mark.parametrize("name", ["banana", "power_drill", "blue_cup", "mustard_bottle"])
def test_ycb_clouds_get_the_meshes_normals_back(shared_data, name):
    """Points sampled on a real scan, their normals estimated as for a raw cloud, against the
    mesh's (wound) face normals. (Thin-walled scans, the mug and the bowl with 1.3-1.6 mm walls,
    need a point spacing well below the wall: at 20,000 points they fail; see normals.py.)"""
    obj = load_object(shared_data / "objects" / "ycb" / f"{name}.ply")
    p, inward = obj.sample(20_000, np.random.default_rng(1))
    est = estimate_normals(p)
    agree = np.einsum("ij,ij->i", est, -inward) > 0
    assert agree.mean() > 0.99  # measured 1.0, 0.9992, 0.9936 and 0.9999


def _l_prism() -> ObjectModel:
    """An L-shaped prism 50 mm high (two boxes' meshes, 80 x 20 and 20 x 80 mm in plan, meeting
    at the origin's corner): concave, its notch bridged by the hull's facet x + y = 0.10."""
    import trimesh

    a = trimesh.creation.box([0.08, 0.02, 0.05])
    a.apply_translation([0.04, 0.01, 0.025])
    b = trimesh.creation.box([0.02, 0.08, 0.05])
    b.apply_translation([0.01, 0.04, 0.025])
    m = trimesh.util.concatenate([a, b])
    return ObjectModel("L", m.vertices, m.faces)


def _l_hull_depth(p: np.ndarray) -> np.ndarray:
    """The depth inside the L's hull by hand: the smallest distance to its 7 facet planes (the
    pentagon (0,0), (0.08,0), (0.08,0.02), (0.02,0.08), (0,0.08), extruded over z in [0, 0.05])."""
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    planes = [x, y, 0.08 - x, 0.08 - y, (0.10 - x - y) / np.sqrt(2.0), z, 0.05 - z]
    return np.min(planes, axis=0)


@given(
    st.floats(0.001, 0.079), st.floats(0.001, 0.079), st.floats(0.001, 0.049),
    st.floats(-np.pi, np.pi), st.floats(0.3, 0.7), st.floats(-0.2, 0.2),
)  # fmt: skip
def test_hull_depths_against_the_hull_by_hand(x, y, z, yaw, px, py) -> None:  # type: ignore[no-untyped-def]
    """The depth inside the convex hull (the geometry the IK's distance rows see) against the
    L's hull written out by hand, inside it (in the notch too) and out; the same after a
    placement on the table with a yaw (the query moved with the object)."""
    obj = _l_prism()
    p = np.array([[x, y, z]])
    inside = x + y <= 0.10
    want = _l_hull_depth(p)
    assert (want[0] >= 0.0) == inside
    if inside:
        np.testing.assert_allclose(obj.hull_depths(p), want, atol=1e-12)
    else:
        assert obj.hull_depths(p)[0] < 0.0
    placed = obj.placed(px, py, yaw)
    T = placed.object_in_base @ np.linalg.inv(obj.object_in_base)
    moved = p @ T[:3, :3].T + T[:3, 3]
    np.testing.assert_allclose(placed.hull_depths(moved), obj.hull_depths(p), atol=1e-12)


def test_hull_depths_names_bad_points() -> None:
    with pytest.raises(InputError, match="points"):
        _l_prism().hull_depths([[0.0, float("nan"), 0.0]])
