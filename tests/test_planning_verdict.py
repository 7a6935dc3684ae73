"""Tests of planning/verdict.py: the true-surface verdict, on cases where the hull and the mesh
disagree (a pocket, a hole, a thin-walled cup), against closed forms on a box, and on a cloud.

The known-good grasp is our planner's on the built-in box at (0.6, 0) (thumb on the +y face
pushing -y, fingers 2 and 3 on the -y face pushing +y). Moving the object by ``d`` along y
changes each pad's gap by exactly ``-+d``; the cases' surfaces are built by hand here.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from armhand.core.errors import InputError
from armhand.core.objects import ObjectModel
from armhand.core.objects.catalogue import builtin_object
from armhand.ik.contact import PAD_CONE
from planning.final_check import check_configuration
from planning.planner import plan_ours
from planning.qualification import MU
from planning.verdict import TOL_NORMAL, judge_grasp
from quality.exact import exact_quality
from quality.grasp import Grasp

R_PAD = 0.01  # the KUKA-Barrett's pad radius


def _pads(kb: Any, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pad centres ``p - r n`` and tip normals (forward kinematics)."""
    fk = kb.forward_kinematics(q)
    return fk.positions - R_PAD * fk.normals, fk.normals


def _quad_mesh(name: str, quads: list[tuple[list[list[float]], list[float]]]) -> ObjectModel:
    """A mesh of quads ``(4 corners, outward normal)``: each split in two triangles wound
    counter-clockwise about its outward normal, shared vertices merged."""
    pts, faces = [], []
    for corners, out in quads:
        c = np.asarray(corners, dtype=float)
        for tri in ((0, 1, 2), (0, 2, 3)):
            t = c[list(tri)]
            if np.cross(t[1] - t[0], t[2] - t[0]) @ np.asarray(out) < 0:
                t = t[[0, 2, 1]]
            faces.append([len(pts), len(pts) + 1, len(pts) + 2])
            pts.extend(t)
    P, inverse = np.unique(np.round(np.array(pts), 12), axis=0, return_inverse=True)
    return ObjectModel(name, P, inverse.reshape(-1)[np.array(faces)])


def _rect(axis: int, value: float, lo: list[float], hi: list[float]) -> list[list[float]]:
    """The rectangle ``x_axis = value`` over ``[lo, hi]`` in the two other axes (in order)."""
    a, b = [k for k in range(3) if k != axis]
    out = []
    for u, v in ((lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1])):
        p = [0.0, 0.0, 0.0]
        p[axis], p[a], p[b] = value, u, v
        out.append(p)
    return out


def _box_quads(lo: np.ndarray, hi: np.ndarray, skip: tuple[int, int] | None = None) -> list:
    """The six faces of the box ``[lo, hi]`` as quads (``skip``: leave out ``(axis, side)``)."""
    quads = []
    for axis in range(3):
        o = [k for k in range(3) if k != axis]
        for side, value in ((-1, lo[axis]), (1, hi[axis])):
            if skip == (axis, side):
                continue
            n = [0.0, 0.0, 0.0]
            n[axis] = float(side)
            quads.append((_rect(axis, value, [lo[o[0]], lo[o[1]]], [hi[o[0]], hi[o[1]]]), n))
    return quads


def _frame(y: float, outer: tuple, inner: tuple, out_y: float) -> list:
    """Four quads filling the rectangle ``outer`` minus ``inner`` (``(x0, x1, z0, z1)``) in the
    plane ``y``, outward ``out_y`` along y."""
    (X0, X1, Z0, Z1), (x0, x1, z0, z1) = outer, inner
    n = [0.0, out_y, 0.0]
    return [
        ([[X0, y, Z0], [X1, y, Z0], [x1, y, z0], [x0, y, z0]], n),
        ([[X1, y, Z0], [X1, y, Z1], [x1, y, z1], [x1, y, z0]], n),
        ([[X1, y, Z1], [X0, y, Z1], [x0, y, z1], [x1, y, z1]], n),
        ([[X0, y, Z1], [X0, y, Z0], [x0, y, z0], [x0, y, z1]], n),
    ]


def _box_with_window(box: Any, centre: np.ndarray, half: float, depth: float | None) -> Any:
    """The box with a square ``2 half`` window in its -y face around ``centre``'s (x, z): a
    pocket ``depth`` deep (the hull is still the box) or, for ``None``, a hole."""
    lo, hi = box.bounds
    quads = _box_quads(lo, hi, skip=(1, -1))
    y = lo[1]
    inner = (centre[0] - half, centre[0] + half, centre[2] - half, centre[2] + half)
    quads += _frame(y, (lo[0], hi[0], lo[2], hi[2]), inner, -1.0)
    if depth is not None:
        x0, x1, z0, z1 = inner
        pocket_lo, pocket_hi = np.array([x0, y, z0]), np.array([x1, y + depth, z1])
        for axis, side, value in ((0, 1, x0), (0, -1, x1), (2, 1, z0), (2, -1, z1)):
            o = [k for k in range(3) if k != axis]
            n = [0.0, 0.0, 0.0]
            n[axis] = float(side)  # the walls face into the pocket
            rect = _rect(axis, value, [pocket_lo[o[0]], pocket_lo[o[1]]],
                         [pocket_hi[o[0]], pocket_hi[o[1]]])  # fmt: skip
            quads.append((rect, n))
        quads.append((_rect(1, y + depth, [x0, z0], [x1, z1]), [0.0, -1.0, 0.0]))
    return _quad_mesh("window", quads)


def test_box_grasp_is_judged_by_its_closed_form(kb: Any, box_grasp: Any) -> None:
    box, q = box_grasp
    v = judge_grasp(kb, q, box, pad_cone=PAD_CONE)
    assert v.success and v.failed is None and v.reason == ""
    c, n = _pads(kb, q)
    face_y = np.array([box.b, -box.b, -box.b])
    inward = np.array([[0, -1.0, 0], [0, 1.0, 0], [0, 1.0, 0]])
    for i, f in enumerate(v.fingers):
        assert f.finger == kb.fingers[i].name and f.ok
        expected = np.array([c[i, 0], face_y[i], c[i, 2]])  # the centre projected on its face
        np.testing.assert_allclose(f.touch_point, expected, atol=1e-7)
        np.testing.assert_allclose(f.normal, inward[i], atol=1e-9)
        assert f.gap_m == pytest.approx(abs(c[i, 1] - face_y[i]) - R_PAD, abs=1e-7)
        assert f.angle_rad == pytest.approx(np.arccos(n[i] @ inward[i]), abs=1e-9)
    P = np.array([f.touch_point for f in v.fingers])
    ref = exact_quality(Grasp.create(P, inward, mu=MU, center=box.centroid)).q
    assert v.q_exact == pytest.approx(ref, rel=1e-6)
    assert v.link_distance_m > 0 and v.table_distance_m >= 0 and v.self_distance_m > 0
    js = v.to_json()
    assert js["success"] is True and len(js["fingers"]) == 3
    # the box's 12 triangles as a plain mesh (the numpy closest-point path): the same verdict
    m = judge_grasp(kb, q, ObjectModel("box mesh", box.points, box.faces), pad_cone=PAD_CONE)
    assert m.success
    for a, b in zip(m.fingers, v.fingers):
        np.testing.assert_allclose(a.touch_point, b.touch_point, atol=1e-9)
        assert a.gap_m == pytest.approx(b.gap_m, abs=1e-9)
    assert m.link_distance_m == pytest.approx(v.link_distance_m, abs=1e-7)


def test_moving_the_box_changes_the_gaps_by_the_move(kb: Any, box_grasp: Any) -> None:
    box, q = box_grasp
    base = [f.gap_m for f in judge_grasp(kb, q, box, pad_cone=PAD_CONE).fingers]
    d = 0.003
    v = judge_grasp(kb, q, box.translated([0.0, d, 0.0]), pad_cone=PAD_CONE)
    gaps = [f.gap_m for f in v.fingers]
    assert gaps == pytest.approx([base[0] - d, base[1] + d, base[2] + d], abs=1e-9)
    assert not v.success and v.failed == "gap"
    assert v.reason.startswith("finger2's pad is") and f"{(base[1] + d) * 1e3:.1f} mm" in v.reason
    assert [f.failed for f in v.fingers] == ["penetration", "gap", "gap"]


def test_the_angle_test_is_the_pad_cone_plus_the_tolerance(kb: Any, box_grasp: Any) -> None:
    box, q = box_grasp
    _, n = _pads(kb, q)
    theta = float(np.arccos(-n[0, 1]))  # the thumb's axis against the +y face's inward -y
    past = judge_grasp(kb, q, box, pad_cone=theta - TOL_NORMAL - 1e-3)
    assert past.failed == "angle" and past.fingers[0].failed == "angle"
    assert past.fingers[0].angle_rad == pytest.approx(theta, abs=1e-9)
    assert past.reason.startswith("thumb pushes")
    within = judge_grasp(kb, q, box, pad_cone=theta - TOL_NORMAL + 1e-3)
    assert within.fingers[0].ok
    # the box turned by beta about its vertical axis turns the face normal to (sin b, -cos b, 0)
    beta = 0.2
    from armhand.core.frames import make_transform, rotation_about

    centre = box.centroid
    T = make_transform(rotation_about([0, 0, 1.0], beta), centre) @ make_transform(t=-centre)
    turned = judge_grasp(kb, q, box.transformed(T), pad_cone=PAD_CONE)
    m = np.array([np.sin(beta), -np.cos(beta), 0.0])
    assert turned.fingers[0].angle_rad == pytest.approx(np.arccos(n[0] @ m), abs=1e-7)


def test_a_pad_over_a_pocket_is_a_gap_the_hull_does_not_see(kb: Any, box_grasp: Any) -> None:
    box, q = box_grasp
    base = judge_grasp(kb, q, box, pad_cone=PAD_CONE)
    touch = base.fingers[1].touch_point
    depth = 0.004
    pocket = _box_with_window(box, touch, 0.015, depth)
    v = judge_grasp(kb, q, pocket, pad_cone=PAD_CONE)
    assert v.failed == "gap" and v.fingers[1].failed == "gap"
    assert v.fingers[1].gap_m == pytest.approx(base.fingers[1].gap_m + depth, abs=1e-9)
    np.testing.assert_allclose(v.fingers[1].touch_point, touch + [0.0, depth, 0.0], atol=1e-9)
    assert v.fingers[0].gap_m == pytest.approx(base.fingers[0].gap_m, abs=1e-9)
    # the convex hull (today's final check) is the box: finger2 seems to touch
    md, _ = check_configuration(kb, q, pocket)
    assert md["pads"] < 1e-3


def test_a_pad_over_a_hole_is_a_gap(kb: Any, box_grasp: Any) -> None:
    box, q = box_grasp
    base = judge_grasp(kb, q, box, pad_cone=PAD_CONE)
    touch, half = base.fingers[1].touch_point, 0.015
    holed = _box_with_window(box, touch, half, None)
    v = judge_grasp(kb, q, holed, pad_cone=PAD_CONE)
    assert not v.success and v.fingers[1].failed == "gap"
    D = base.fingers[1].gap_m + R_PAD  # the pad centre's height over the face's plane
    assert v.fingers[1].gap_m == pytest.approx(np.hypot(half, D) - R_PAD, abs=1e-9)


def _cup(box: Any, wall: float) -> ObjectModel:
    """The box as a cup: open top, walls ``wall`` thick (outer, inner and rim faces)."""
    lo, hi = box.bounds
    ilo, ihi = lo + wall, hi - wall
    ihi[2] = hi[2]
    quads = _box_quads(lo, hi, skip=(2, 1))
    quads += [(c, [-v for v in n]) for c, n in _box_quads(ilo, ihi, skip=(2, 1))]
    outer = [(lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1])]
    inner = [(ilo[0], ilo[1]), (ihi[0], ilo[1]), (ihi[0], ihi[1]), (ilo[0], ihi[1])]
    for k in range(4):  # the rim: four trapezoids in the plane of the top, facing up
        j = (k + 1) % 4
        ring = [outer[k], outer[j], inner[j], inner[k]]
        quads.append(([[x, y, hi[2]] for x, y in ring], [0.0, 0.0, 1.0]))
    return _quad_mesh("cup", quads)


def test_a_pad_pressed_through_a_thin_wall(kb: Any, box_grasp: Any) -> None:
    box, q = box_grasp
    base = judge_grasp(kb, q, box, pad_cone=PAD_CONE)
    wall = 0.003
    cup = _cup(box, wall)
    cavity = (2 * box.a - 2 * wall) * (2 * box.b - 2 * wall) * (2 * box.c - wall)
    assert cup.volume == pytest.approx(box.volume - cavity, rel=1e-9)
    v0 = judge_grasp(kb, q, cup, pad_cone=PAD_CONE)
    assert [f.gap_m for f in v0.fingers] == pytest.approx([f.gap_m for f in base.fingers], abs=1e-9)
    # pressed 5 mm into a 3 mm wall: the pad's front is in the cavity, its centre still outside
    d = 0.005
    v = judge_grasp(kb, q, cup.translated([0.0, -d, 0.0]), pad_cone=PAD_CONE)
    assert v.fingers[1].failed == "penetration"
    assert v.fingers[1].gap_m == pytest.approx(base.fingers[1].gap_m - d, abs=1e-9)
    assert v.fingers[0].failed == "gap"  # the thumb's side moved away by d
    # the centre 1 mm into the wall: the outer face is nearest, the gap is -(1 mm + r)
    D = base.fingers[1].gap_m + R_PAD
    w = judge_grasp(kb, q, cup.translated([0.0, -(D + 0.001), 0.0]), pad_cone=PAD_CONE)
    assert w.fingers[1].gap_m == pytest.approx(-0.001 - R_PAD, abs=1e-9)
    np.testing.assert_allclose(w.fingers[1].normal, [0.0, 1.0, 0.0], atol=1e-12)


def _box_cloud(box: Any, spacing: float) -> ObjectModel:
    """The box's faces sampled on a grid (cell centres, no edge points), exact outward normals."""
    pts, nrm = [], []
    lo, hi = box.bounds
    for axis in range(3):
        a, b = [k for k in range(3) if k != axis]
        ua = np.arange(lo[a] + spacing / 2, hi[a], spacing)
        ub = np.arange(lo[b] + spacing / 2, hi[b], spacing)
        A, B = (g.ravel() for g in np.meshgrid(ua, ub))
        for side, value in ((-1.0, lo[axis]), (1.0, hi[axis])):
            p = np.zeros((len(A), 3))
            p[:, axis], p[:, a], p[:, b] = value, A, B
            n = np.zeros_like(p)
            n[:, axis] = side
            pts.append(p)
            nrm.append(n)
    return ObjectModel("box cloud", np.vstack(pts), normals=np.vstack(nrm))


def test_a_dense_cloud_gives_the_mesh_verdict(kb: Any, box_grasp: Any) -> None:
    box, q = box_grasp
    spacing = 0.002
    cloud = _box_cloud(box, spacing)
    mesh = judge_grasp(kb, q, box, pad_cone=PAD_CONE)
    v = judge_grasp(kb, q, cloud, pad_cone=PAD_CONE)
    assert v.success == mesh.success and v.failed == mesh.failed
    for a, b in zip(v.fingers, mesh.fingers):
        assert np.linalg.norm(a.touch_point - b.touch_point) <= spacing
        assert a.gap_m == pytest.approx(b.gap_m, abs=1e-9)  # a face's tangent plane is exact
        np.testing.assert_allclose(a.normal, b.normal, atol=1e-12)
    assert v.q_exact == pytest.approx(mesh.q_exact, rel=0.1)
    assert v.link_distance_m == pytest.approx(mesh.link_distance_m, abs=spacing)
    # an uncertain normal shrinks the friction cone: mu_eff = tan(atan(mu) - sigma)
    sigma = 0.1
    u = judge_grasp(kb, q, cloud, pad_cone=PAD_CONE, normal_uncertainty=sigma * 0.5)
    P = np.array([f.touch_point for f in u.fingers])
    N = np.array([f.normal for f in u.fingers])
    mu_eff = np.tan(np.arctan(MU) - sigma * 0.5)
    ref = exact_quality(Grasp.create(P, N, mu=mu_eff, center=cloud.centroid)).q
    assert u.q_exact == pytest.approx(ref, rel=1e-6) and u.q_exact < v.q_exact
    # the thumb at the cone's edge is rejected once its normal's uncertainty is counted
    theta = v.fingers[0].angle_rad
    margin = PAD_CONE + TOL_NORMAL - theta
    assert 0 < margin < 0.1
    per_point = np.zeros(len(cloud.points))
    near_thumb = np.linalg.norm(cloud.points - v.fingers[0].touch_point, axis=1) < 0.01
    per_point[near_thumb] = margin + 0.01
    e = judge_grasp(kb, q, cloud, pad_cone=PAD_CONE, normal_uncertainty=per_point)
    assert e.failed == "angle" and e.fingers[0].failed == "angle"
    assert e.fingers[1].ok and e.fingers[2].ok


def test_a_robot_link_inside_a_closed_mesh_is_negative(kb: Any, box_grasp: Any) -> None:
    _, q = box_grasp
    palm = kb.palm_pose(q)[:3, 3]
    big = builtin_object("box")  # a closed 12-triangle mesh, scaled round the palm
    slab = ObjectModel("slab", (big.model_points * 4.0) + palm, big.faces)
    v = judge_grasp(kb, q, slab, pad_cone=PAD_CONE)
    assert v.link_distance_m < 0.0  # coal's BVH distance alone would say it is clear


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"q": np.zeros(5)}, "q"),
        ({"q": np.full(14, np.nan)}, "q"),
        ({"max_gap": -1e-3}, "max_gap"),
        ({"max_penetration": np.nan}, "max_penetration"),
        ({"pad_cone": 2.0}, "pad_cone"),
        ({"mu": 0.0}, "mu"),
        ({"normal_uncertainty": np.zeros(3)}, "normal_uncertainty"),
    ],
)
def test_bad_input_names_the_field(kb: Any, box_grasp: Any, kwargs: dict, field: str) -> None:
    box, q = box_grasp
    args: dict[str, Any] = {"q": q, "pad_cone": PAD_CONE, **kwargs}
    with pytest.raises(InputError) as err:
        judge_grasp(kb, args.pop("q"), box, **args)
    assert err.value.field == field


def test_point_contacts_judge_the_tip_point(kb: Any, box_grasp: Any) -> None:
    box, q = box_grasp
    fk = kb.forward_kinematics(q)
    v = judge_grasp(kb, q, box, pad_cone=None)
    y = fk.positions[:, 1]
    gaps = [y[0] - box.b, -box.b - y[1], -box.b - y[2]]  # the tip points' heights over the faces
    assert [f.gap_m for f in v.fingers] == pytest.approx(gaps, abs=1e-7)
    assert v.fingers[0].angle_rad == pytest.approx(np.arccos(-fk.normals[0, 1]), abs=1e-9)
    assert not v.success  # a tilted pad's tip point lifts off, and 30 degrees are beyond 5


@pytest.mark.slow
@pytest.mark.shared
def test_the_power_drill_on_its_true_surface(kb: Any, shared_data: Any) -> None:
    from armhand.core.objects.catalogue import resolve_object

    drill = resolve_object("ycb:power_drill", shared_dir=shared_data.parent).placed(0.55, 0.15)
    plan = plan_ours(kb, drill, approach=False)
    if not plan.success:
        pytest.skip(f"no plan: {plan.reason}")
    v = judge_grasp(kb, plan.q, drill, pad_cone=plan.pad_cone_rad)
    js = v.to_json()
    assert js["fingers"] and (v.success or v.reason)
    print("power_drill verdict:", js)


def test_the_plan_carries_its_verdict(kb: Any) -> None:
    """Our planner's stage 7: a plan's verdict (touch point, true normal, gap, angle per finger;
    the exact Q there) is in the result and its JSON, and agrees with judging its q afresh."""
    from armhand.core.output import dumps

    box = builtin_object("box").placed(0.6, 0.05, 0.4)
    plan = plan_ours(kb, box, approach=False)
    assert plan.success and plan.verdict is not None and plan.verdict.success
    again = judge_grasp(kb, plan.q, box, pad_cone=plan.pad_cone_rad)
    assert again.q_exact == pytest.approx(plan.verdict.q_exact)
    js = plan.to_json()["verdict"]
    assert [f["finger"] for f in js["fingers"]] == [f.name for f in kb.fingers]
    assert all(abs(f["gap_m"]) <= 1e-3 for f in js["fingers"])
    assert "Infinity" not in dumps(plan.to_json())
