"""The KUKA-Barrett model against Tables B.1-B.4 and the symbolic FK of Appendix B.1.

The reference here is written straight from the thesis (standard DH, erratum 3), independently of
``robots.dh`` and of the URDF generator: a product of DH matrices in millimetres.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robots.kuka_barrett import URDF_PATH, kuka_barrett_urdf

PI = np.pi


def T_dh(alpha, a, theta, d):
    ct, st_, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [[ct, -st_ * ca, st_ * sa, a * ct], [st_, ct * ca, -ct * sa, a * st_], [0, sa, ca, d],
         [0, 0, 0, 1]]
    )  # fmt: skip


def reference_fk(q):
    """Base-to-palm and base-to-fingertip transforms from Tables B.1-B.4 (mm -> m)."""
    a1, a2, a3, a4, a5, a6, a7, f11, f12, ab, f22, f23, f32, f33 = q
    arm = [(PI / 2, 0, a1, 310), (-PI / 2, 0, a2, 0), (-PI / 2, 0, a3, 400), (PI / 2, 0, a4, 0),
           (PI / 2, 0, a5, 390), (-PI / 2, 0, a6, 0), (0, 0, a7, 78 + 79.5)]  # fmt: skip
    f1 = [(PI / 2, 50, PI / 2, 0), (0, 70, f11, 0), (0, 58, f12, 0)]
    f2 = [(0, 25, 0, 0), (PI / 2, 50, ab - PI / 2, 0), (0, 70, f22, 0), (0, 58, f23, 0)]
    f3 = [(PI, -25, 0, 0), (-PI / 2, 50, ab + PI / 2, 0), (0, 70, f32, 0), (0, 58, f33, 0)]

    def chain(rows):
        T = np.eye(4)
        for r in rows:
            T = T @ T_dh(*r)
        return T

    def to_metres(T):
        out = T.copy()
        out[:3, 3] *= 1e-3
        return out

    palm = chain(arm)
    tips = [palm @ chain(f) for f in (f1, f2, f3)]
    return to_metres(palm), [to_metres(T) for T in tips]


q_strategy = st.lists(st.floats(-3.0, 3.0), min_size=14, max_size=14).map(np.array)


def test_shipped_urdf_equals_generator():
    assert URDF_PATH.read_text(encoding="utf-8") == kuka_barrett_urdf()


def test_joint_order_and_dofs(kb):
    assert kb.joint_names == ["a1", "a2", "a3", "a4", "a5", "a6", "a7", "f11", "f12", "ab",
                              "f22", "f23", "f32", "f33"]  # fmt: skip
    assert kb.model.nq == kb.model.nv == 14
    assert kb.virtual_model.nq == 15
    assert [f.name for f in kb.fingers] == ["thumb", "finger2", "finger3"]


@given(q=q_strategy)
def test_fk_equals_dh_product(kb, q):
    palm, tips = reference_fk(q)
    fk = kb.forward_kinematics(q)
    np.testing.assert_allclose(fk.palm, palm, atol=1e-12)
    for i, T in enumerate(tips):
        np.testing.assert_allclose(fk.positions[i], T[:3, 3], atol=1e-12)
        np.testing.assert_allclose(fk.normals[i], T[:3, 1], atol=1e-12)  # normal = y-axis


def test_fk_at_zero_is_the_dh_zero(kb):
    fk = kb.forward_kinematics(np.zeros(14))
    # Arm straight up: palm at d1 + d2 + d3 + d4 + d_ep = 1257.5 mm; thumb straight out along +y.
    np.testing.assert_allclose(fk.palm[:3, 3], [0, 0, 1.2575], atol=1e-12)
    np.testing.assert_allclose(fk.positions[0], [0, 0.178, 1.2575], atol=1e-12)
    np.testing.assert_allclose(fk.positions[1], [0.025, -0.178, 1.2575], atol=1e-12)
    np.testing.assert_allclose(fk.positions[2], [-0.025, -0.178, 1.2575], atol=1e-12)


def _symbolic_f1(q):
    """p_f1(3), n_f1(1), n_f1(2), n_f1(3) as printed in Appendix B.1 (mm)."""
    c = {i + 1: np.cos(q[i]) for i in range(7)}
    s = {i + 1: np.sin(q[i]) for i in range(7)}
    cf11, sf11, cf12, sf12 = np.cos(q[7]), np.sin(q[7]), np.cos(q[8]), np.sin(q[8])
    d1, d2, d3, d4dep = 310.0, 400.0, 390.0, 78 + 79.5
    df11, df12, df13 = 50.0, 70.0, 58.0
    c1, c2, c3, c4, c5, c6, c7 = (c[i] for i in range(1, 8))
    s1, s2, s3, s4, s5, s6, s7 = (s[i] for i in range(1, 8))
    A = c7 * (s5 * (c2 * s4 - c3 * c4 * s2) - c5 * s2 * s3) + s7 * (
        c6 * (c5 * (c2 * s4 - c3 * c4 * s2) + s2 * s3 * s5) - s6 * (c2 * c4 + c3 * s2 * s4)
    )
    B = s6 * (c5 * (c2 * s4 - c3 * c4 * s2) + s2 * s3 * s5) + c6 * (c2 * c4 + c3 * s2 * s4)
    p3 = (
        d1 + d3 * (c2 * c4 + c3 * s2 * s4)
        + A * (df11 + df12 * cf11 + df13 * cf11 * cf12 - df13 * sf11 * sf12)
        + d2 * c2
        + B * (df12 * sf11 + df13 * cf11 * sf12 + df13 * cf12 * sf11)
        + d4dep * B
    )  # fmt: skip
    n3 = B * (cf11 * cf12 - sf11 * sf12) - A * (cf11 * sf12 + cf12 * sf11)
    E = s1 * s3 - c1 * c2 * c3
    F = c3 * s1 + c1 * c2 * s3
    n1 = -(c6 * (s4 * E + c1 * c4 * s2) - s6 * (c5 * (c4 * E - c1 * s2 * s4) + s5 * F)) * (
        cf11 * cf12 - sf11 * sf12
    ) - (
        c7 * (s5 * (c4 * E - c1 * s2 * s4) - c5 * F)
        + s7 * (s6 * (s4 * E + c1 * c4 * s2) + c6 * (c5 * (c4 * E - c1 * s2 * s4) + s5 * F))
    ) * (cf11 * sf12 + cf12 * sf11)
    G = c1 * s3 + c2 * c3 * s1
    H = c1 * c3 - c2 * s1 * s3
    n2 = (c6 * (s4 * G - c4 * s1 * s2) - s6 * (c5 * (c4 * G + s1 * s2 * s4) + s5 * H)) * (
        cf11 * cf12 - sf11 * sf12
    ) + (cf11 * sf12 + cf12 * sf11) * (
        c7 * (s5 * (c4 * G + s1 * s2 * s4) - c5 * H)
        + s7 * (s6 * (s4 * G - c4 * s1 * s2) + c6 * (c5 * (c4 * G + s1 * s2 * s4) + s5 * H))
    )
    return p3 * 1e-3, np.array([n1, n2, n3])


@given(q=q_strategy)
def test_fk_matches_appendix_b_symbolic_expressions(kb, q):
    p3, n = _symbolic_f1(q)
    fk = kb.forward_kinematics(q)
    assert fk.positions[0][2] == pytest.approx(p3, abs=1e-12)
    np.testing.assert_allclose(fk.normals[0], n, atol=1e-12)


def test_limits_from_erratum_6(kb):
    np.testing.assert_allclose(kb.upper[:7], np.radians([170, 120, 170, 120, 170, 120, 170]))
    np.testing.assert_allclose(kb.lower[:7], -kb.upper[:7])
    np.testing.assert_allclose(kb.lower[7:], 0.0)
    np.testing.assert_allclose(kb.upper[7:], [2.44, 0.84, PI, 2.44, 0.84, 2.44, 0.84])


def test_spread_is_shared_by_fingers_2_and_3(kb):
    """Changing ab moves both fingers 2 and 3 symmetrically about the palm's y-z plane."""
    q = kb.q_home.copy()
    for ab in (0.0, 0.7, 1.5):
        q[9] = ab
        fk = kb.forward_kinematics(q)
        palm_inv = np.linalg.inv(fk.palm)
        p2 = palm_inv[:3, :3] @ fk.positions[1] + palm_inv[:3, 3]
        p3 = palm_inv[:3, :3] @ fk.positions[2] + palm_inv[:3, 3]
        np.testing.assert_allclose(p2 * [-1, 1, 1], p3, atol=1e-12)


def test_virtual_joint_turns_about_the_thumb_normal(kb):
    import pinocchio as pin

    q = kb.q_home
    fk = kb.forward_kinematics(q)
    vm = kb.virtual_model
    vd = vm.createData()
    fid = vm.getFrameId(kb.contact_frame)
    for angle in (-2.0, 0.0, 0.9):
        pin.framesForwardKinematics(vm, vd, kb.to_virtual(q, angle))
        M = vd.oMf[fid]
        np.testing.assert_allclose(M.translation, fk.positions[0], atol=1e-12)
        np.testing.assert_allclose(M.rotation[:, 1], fk.normals[0], atol=1e-12)
        tip_x = kb.frame_pose(q, "thumb_tip")[:3, 0]
        assert np.dot(M.rotation[:, 0], tip_x) == pytest.approx(np.cos(angle), abs=1e-12)
    qq, ang = kb.from_virtual(kb.to_virtual(q, 0.3))
    np.testing.assert_allclose(qq, q)
    assert ang == 0.3


def test_collision_geometry_is_primitives_with_capsules(kb):
    import coal

    kinds = {type(o.geometry) for o in kb.collision_model.geometryObjects}
    assert kinds <= {coal.Capsule, coal.Cylinder, coal.Sphere, coal.Box}
    assert coal.Capsule in kinds
    names = {o.name for o in kb.collision_model.geometryObjects}
    assert set(kb.fingertip_geometries) <= names


def test_self_collision_detects_folded_links(kb):
    q = kb.q_home.copy()
    assert kb.self_collisions(q) == []
    q[1], q[3], q[5] = np.radians(120), np.radians(120), np.radians(120)  # wrist folds onto palm
    assert kb.self_collisions(q) == [("link_a5_0", "palm_0")]
    q = kb.q_home.copy()
    q[7], q[8], q[10], q[11] = 2.44, 0.21, 2.44, 0.21  # thumb and finger 2 closed: they cross
    assert ("f1_distal_0", "f2_distal_0") in kb.self_collisions(q)


def _segment_distance_brute(a0, a1, b0, b1, n=30):
    """Grid search then a bounded local polish of |a(s) - b(t)| (convex in s, t)."""
    from scipy.optimize import minimize

    t = np.linspace(0, 1, n)
    A = a0 + t[:, None] * (a1 - a0)
    B = b0 + t[:, None] * (b1 - b0)
    D = np.linalg.norm(A[:, None, :] - B[None, :, :], axis=2)
    i, j = np.unravel_index(np.argmin(D), D.shape)
    f = lambda x: np.sum((a0 + x[0] * (a1 - a0) - b0 - x[1] * (b1 - b0)) ** 2)  # noqa: E731
    res = minimize(f, [t[i], t[j]], bounds=[(0, 1), (0, 1)], method="L-BFGS-B",
                   options={"ftol": 1e-15, "gtol": 1e-12})  # fmt: skip
    return float(np.sqrt(min(res.fun, D[i, j] ** 2)))


@settings(max_examples=10)
@given(q=q_strategy)
def test_capsule_distances_match_segment_geometry(kb, q):
    """coal's capsule-capsule distance = (brute-force) axis-segment distance - r1 - r2."""
    import coal
    import pinocchio as pin

    q = np.clip(q, kb.lower, kb.upper)
    gm = kb.collision_model
    gdata = pin.GeometryData(gm)
    pin.computeDistances(kb.model, kb.model.createData(), gm, gdata, q)
    placements = kb.geometry_placements(q)
    checked = 0
    for k, cp in enumerate(gm.collisionPairs):
        ga, gb = gm.geometryObjects[cp.first], gm.geometryObjects[cp.second]
        if not (isinstance(ga.geometry, coal.Capsule) and isinstance(gb.geometry, coal.Capsule)):
            continue
        ends = []
        for g, M in ((ga.geometry, placements[cp.first]), (gb.geometry, placements[cp.second])):
            axis = M[:3, 2] * g.halfLength
            ends.append((M[:3, 3] - axis, M[:3, 3] + axis, g.radius))
        (a0, a1, ra), (b0, b1, rb) = ends
        expected = _segment_distance_brute(a0, a1, b0, b1) - ra - rb
        if expected > 0:
            assert gdata.distanceResults[k].min_distance == pytest.approx(expected, abs=1e-6)
            checked += 1
    assert checked > 10
