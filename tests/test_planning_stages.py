"""The planner's stages one by one (planning.clock, planning.screens, planning.search): each
checked alone against a closed form or a brute-force recount, and the budget's edge cases."""

from __future__ import annotations

import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armhand.core.errors import InputError
from armhand.core.objects.catalogue import builtin_object
from armhand.core.status import MAX_TIME
from planning.candidates import contact_point_analysis
from planning.clock import Clock
from planning.planner import PlannerSettings, plan_grasp, plan_ours
from planning.screens import CREASE_ANGLE, WALL_ANGLE, accessible, near_crease, screen_points


def test_the_clock_charges_each_stage_and_knows_its_deadline() -> None:
    clock = Clock(10.0)
    assert not clock.expired() and 9.0 < clock.remaining() <= 10.0
    with clock.stage("a"):
        time.sleep(0.01)
    with clock.stage("a"):
        time.sleep(0.01)
    assert clock.phases["a"] >= 0.02
    assert clock.cap(1.0) == 1.0 and Clock(0.0).cap(1.0) == 1e-3
    assert Clock(0.0).expired()
    later = Clock.until(clock.deadline)
    assert later.deadline == clock.deadline and later.remaining() <= clock.remaining() + 1e-3


@given(
    z=st.floats(-0.05, 0.2),
    nz=st.floats(-1.0, 1.0),
    r=st.floats(0.002, 0.02),
    reach=st.floats(0.0, 0.01),
)
def test_the_table_screen_is_its_closed_form(z: float, nz: float, r: float, reach: float) -> None:
    """A contact at height z with inward normal (sqrt(1 - nz^2), 0, nz): the height screen
    keeps it iff z >= 1.5 r and nz <= 0.9; the pad screen iff its pad centre z - r nz, raised
    by the reach, clears the table by a pad radius and 2 mm."""
    n = np.array([[np.sqrt(max(0.0, 1.0 - nz * nz)), 0.0, nz]])
    p = np.array([[0.6, 0.0, z]])
    height = bool(screen_points(p, n, r, 0.0)[0])
    pad = bool(screen_points(p, n, r, 0.0, d_min=0.002, reach=reach)[0])
    assert height == (z >= 1.5 * r and nz <= 0.9)
    assert pad == (z - r * nz + reach >= r + 0.002 and nz <= 0.9)


def test_the_access_screen_drops_a_cups_inner_wall() -> None:
    """The built-in cup: a contact on its inner wall comes in across the cavity (the line
    p - s n meets the opposite wall within 6 cm); one on the outer wall does not. Recounted
    here by brute force over every cloud point."""
    cup = builtin_object("cup").placed(0.6, 0.0)
    c = contact_point_analysis(cup, seed=0)
    kept = accessible(c, 0.01)
    s = np.arange(0.02, 0.06 + 1e-12, 0.005)
    for i in range(len(c)):
        probes = c.points[i] - s[:, None] * c.normals[i]
        d = np.linalg.norm(c.cloud[None, :, :] - probes[:, None, :], axis=2)
        assert kept[i] == (not (d <= 0.01).any())
    assert kept.any() and not kept.all()


@settings(max_examples=20, deadline=None)
@given(st.floats(0.004, 0.02), st.floats(0.0, 175.0))
def test_the_crease_screen_is_its_closed_form(radius: float, bend_deg: float) -> None:
    # two half-planes meeting along the y axis, the second turned by `bend` about it (their
    # normals `bend` apart): a point is near the crease iff a point of the other half lies
    # within `radius` (brute force) and the bend lies between the crease and the wall angles
    from scipy.spatial.distance import cdist

    step = 0.002
    U, Y = np.meshgrid(np.arange(step / 2, 0.05, step), np.arange(0.0, 0.04, step), indexing="ij")
    u, y, zero = U.ravel(), Y.ravel(), np.zeros(U.size)
    b = np.deg2rad(bend_deg)
    a_pts = np.column_stack([-u, y, zero])
    b_pts = np.column_stack([u * np.cos(b), y, u * np.sin(b)])
    n_a = np.tile([0.0, 0.0, 1.0], (U.size, 1))
    n_b = np.tile([-np.sin(b), 0.0, np.cos(b)], (U.size, 1))
    flags = near_crease(np.vstack([a_pts, b_pts]), np.vstack([n_a, n_b]), radius)
    d_other = cdist(a_pts, b_pts).min(axis=1)
    sharp = CREASE_ANGLE + 1e-9 < b < WALL_ANGLE - 1e-9
    if abs(b - WALL_ANGLE) < 1e-6 or abs(b - CREASE_ANGLE) < 1e-6:
        return  # on a threshold: either answer is right
    assert not flags[: U.size][d_other > radius * (1 + 1e-9)].any()
    assert np.all(flags[: U.size][d_other < radius * (1 - 1e-9)] == sharp)
    assert not near_crease(a_pts, n_a, radius).any()  # a plane alone has no crease


def test_a_thin_wall_is_no_crease_but_its_rim_is() -> None:
    """A wall 2 mm thick (x in [0, 0.002]), 40 mm high, its two faces sampled every 2 mm with
    inward normals facing each other's backs (+x on the outer face x = 0, -x on the inner face
    x = 0.002), and its rim (z = 0.04) with the inward normal -z: the outer face's points within
    the radius of the rim are near a crease, those farther down are not, though the inner face
    lies 2 mm behind every one of them."""
    radius, step = 0.015, 0.002
    Y, Z = np.meshgrid(
        np.arange(0.0, 0.04, step), np.arange(0.0, 0.04 + 1e-12, step), indexing="ij"
    )
    y, z = Y.ravel(), Z.ravel()
    outer = np.column_stack([np.zeros_like(y), y, z])
    inner = outer + [0.002, 0.0, 0.0]
    rim = np.column_stack([np.full(len(Y[:, 0]), 0.001), Y[:, 0], np.full(len(Y[:, 0]), 0.04)])
    cloud = np.vstack([outer, inner, rim])
    normals = np.vstack([np.tile([1.0, 0, 0], (len(y), 1)), np.tile([-1.0, 0, 0], (len(y), 1)),
                         np.tile([0.0, 0, -1.0], (len(rim), 1))])  # fmt: skip
    flags = near_crease(cloud, normals, radius)[: len(y)]
    d_rim = np.linalg.norm(outer[:, None, :] - rim[None, :, :], axis=2).min(axis=1)
    assert np.all(flags[d_rim < radius * (1 - 1e-9)]) and not flags[d_rim > radius].any()
    assert not near_crease(cloud[: 2 * len(y)], normals[: 2 * len(y)], radius).any()
    # without the wall angle opposite faces count: every point has one 2 mm away
    assert near_crease(cloud[: 2 * len(y)], normals[: 2 * len(y)], radius, wall=None).all()


@pytest.mark.parametrize("slope_deg", [20.0, 70.0])
def test_the_far_side_angles_of_a_ramp_are_its_slope_and_order_the_thumbs(slope_deg) -> None:  # type: ignore[no-untyped-def]
    """A prism whose cross-section is the right triangle (0, 0), (L, 0), (0, H) in x, z, its
    hypotenuse rising at ``s`` (``H = L tan s``), inward normal ``-(H, 0, L) / |.|``. A thumb
    on the vertical face pushes along +x and leaves through the hypotenuse: its far-side angle
    is ``acos(sin s) = 90 deg - s``; one on the base pushes along +z: ``acos(cos s) = s``. With
    ``mu = 0.5`` (26.6 deg) the thumbs within it come first, each group in its given order."""
    from armhand.core.objects import ObjectModel
    from planning.candidates import antipodal_first, far_side_angles

    s = np.deg2rad(slope_deg)
    L, W = 0.10, 0.08
    H = L * np.tan(s)
    tri = [(0.0, 0.0), (L, 0.0), (0.0, H)]
    pts = np.array([(x, y, z) for y in (0.0, W) for x, z in tri])
    faces = np.array([[0, 2, 1], [3, 4, 5], [0, 1, 4], [0, 4, 3], [0, 3, 5], [0, 5, 2],
                      [1, 2, 5], [1, 5, 4]])  # fmt: skip
    c = contact_point_analysis(ObjectModel("ramp", pts, faces, orient="centroid"), 0.01, seed=0)
    inner_y = (c.points[:, 1] > 0.2 * W) & (c.points[:, 1] < 0.8 * W)
    wall = np.flatnonzero(inner_y & (c.normals[:, 0] > 0.99) & (c.points[:, 2] > 0.2 * H)
                          & (c.points[:, 2] < 0.8 * H))  # fmt: skip
    base = np.flatnonzero(inner_y & (c.normals[:, 2] > 0.99) & (c.points[:, 0] > 0.2 * L)
                          & (c.points[:, 0] < 0.8 * L))  # fmt: skip
    assert wall.size >= 2 and base.size >= 2
    np.testing.assert_allclose(np.degrees(far_side_angles(c, wall)), 90.0 - slope_deg, atol=0.5)
    np.testing.assert_allclose(np.degrees(far_side_angles(c, base)), slope_deg, atol=0.5)
    given = np.concatenate([wall, base])
    good, bad = (base, wall) if slope_deg < 26.6 else (wall, base)
    assert antipodal_first(c, given, mu=0.5).tolist() == [*good.tolist(), *bad.tolist()]


def test_a_budget_too_small_for_any_stage_gives_a_clean_status(kb) -> None:  # type: ignore[no-untyped-def]
    """A budget spent before the first grid (it had raised NameError) gives max_time, no
    grasp, the budget in the reason, and the same for the pool and through plan_grasp."""
    can = builtin_object("can").placed(0.6, 0.0)
    for r in (
        plan_ours(kb, can, time_budget_s=1e-9, approach=False),
        plan_grasp(kb, can, time_budget_s=1e-9),
    ):
        assert not r.success and r.status == MAX_TIME and r.grasp is None
        assert "time budget 1e-09 s spent" in r.reason
        assert r.pad_cone_rad == PlannerSettings().pad_cone


def test_the_stages_are_timed_and_the_plan_reads_them(kb) -> None:  # type: ignore[no-untyped-def]
    """A plan's phases are its stages' names, each charged a positive time within the plan's
    own, and its tallies add up: each judged thumb was given one initial solve."""
    box = builtin_object("box").placed(0.55, 0.15)
    r = plan_ours(kb, box, seed=0, time_budget_s=30.0, approach=False)
    assert r.success, r.reason
    assert {"contact_analysis", "initial_grasp", "qualification", "reachability",
            "final_check"} <= set(r.phases)  # fmt: skip
    assert all(v > 0 for v in r.phases.values())
    assert sum(r.phases.values()) <= r.time_s + 1e-6
    assert r.candidates["thumbs"] == r.candidates["initial_grasps"] + r.rejections.get(
        "thumb_unreachable", 0
    )


# ------------------------------------------------------------------ issue 19: verdict, bench
def test_effective_mu_is_the_shrunk_cone_closed_form() -> None:
    """tan(atan(mu) - sigma) per contact: 0.5 with no uncertainty, 0 once sigma reaches the
    cone; and every direction within atan(mu_i) of an estimate whose true normal is sigma_i away
    lies inside the true cone (sampled)."""
    from planning.qualification import effective_mu

    assert effective_mu(0.5, [0.0, 0.0]) == pytest.approx([0.5, 0.5])
    assert effective_mu(0.5, [np.arctan(0.5)]) == pytest.approx([0.0], abs=1e-15)
    assert effective_mu(0.5, [0.05, 0.1]) == pytest.approx(np.tan(np.arctan(0.5) - [0.05, 0.1]))
    assert effective_mu(0.5, [1.0]).tolist() == [0.0]
    rng = np.random.default_rng(3)
    for sigma in (0.05, 0.2, 0.4):
        (mu_i,) = effective_mu(0.5, [sigma])
        # the estimate along z, the true normal sigma away, a push on the shrunk cone's rim
        true = np.array([np.sin(sigma), 0.0, np.cos(sigma)])
        phi = rng.uniform(0, 2 * np.pi, 500)
        a = np.arctan(mu_i)
        push = np.stack(
            [np.sin(a) * np.cos(phi), np.sin(a) * np.sin(phi), np.full(500, np.cos(a))], 1
        )
        assert (np.arccos(np.clip(push @ true, -1, 1)) <= np.arctan(0.5) + 1e-12).all()


def test_placements_reproduce_from_their_seed_in_any_order() -> None:
    from planning.bench_anywhere import X_RANGE, Y_RANGE, placement, problems

    a, _ = problems(3, ("mesh", "side"), objects=["ycb:mug", "can"])
    b, _ = problems(3, ("side", "mesh"), objects=["can", "ycb:mug"])
    key = {(p.track, p.object, p.k): (p.x, p.y, p.yaw) for p in a}
    assert all(key[(p.track, p.object, p.k)] == (p.x, p.y, p.yaw) for p in b)
    xs = np.array([placement("can", k) for k in range(200)])
    assert (xs[:, 0] >= X_RANGE[0]).all() and (xs[:, 0] <= X_RANGE[1]).all()
    assert (
        (np.abs(xs[:, 1]) <= Y_RANGE[1]).all()
        and xs[:, 2].min() >= 0
        and xs[:, 2].max() < 2 * np.pi
    )
    assert placement("can", 5) != placement("mug", 5) and placement("can", 5) != placement("can", 6)


def test_a_fresh_seed_draws_fresh_placements_and_clouds() -> None:
    """``armhand bench anywhere --seed S``: seed 0 is the docs' run; another seed moves every
    placement and the clouds' noise, and reproduces itself."""
    from armhand.core.objects.catalogue import resolve_object
    from planning.bench_anywhere import _given, problems, run

    zero, _ = problems(2, ("side",), objects=["can"])
    seven, _ = problems(2, ("side",), objects=["can"], seed=7)
    again, _ = problems(2, ("side",), objects=["can"], seed=7)
    assert [(p.x, p.y, p.yaw) for p in seven] == [(p.x, p.y, p.yaw) for p in again]
    assert all((a.x, a.yaw) != (b.x, b.yaw) for a, b in zip(zero, seven))
    p = seven[0]
    obj = resolve_object("can").placed(p.x, p.y, p.yaw)
    moved = type(p)(p.track, p.object, p.k, p.x, p.y, p.yaw, seed=0)
    c7, c0 = _given(p, obj), _given(moved, obj)
    assert not np.array_equal(c7.points, c0.points)  # the same view, fresh noise
    np.testing.assert_array_equal(_given(p, obj).points, c7.points)
    with pytest.raises(InputError, match="--seed"):
        run(quick=True, seed=-1)


def test_bench_figures_count_a_wrong_answer_on_its_own() -> None:
    """A success that holds neither as planned nor after closing is a wrong answer; one that
    holds only after closing is not as planned (not wrong); one verified as planned whose
    closing fails a test is a closing drift (not wrong). The report follows the records."""
    from planning.bench_anywhere import figures, render

    rec = {"object": "o", "k": 0, "verdict": None, "closed_verdict": None, "track": "mesh",
           "approach_success": True, "time_s": 2.0, "grasp_time_s": 1.0}  # fmt: skip
    recs = [
        dict(rec, success=True, verified=True, held=True, closed_held=False),
        dict(rec, success=True, verified=False, held=False, closed_held=False, k=1),
        dict(rec, success=True, verified=False, held=True, closed_held=True, k=3),
        dict(rec, success=False, verified=False, held=False, k=2, approach_success=None),
    ]
    f = figures(recs)
    assert f["wrong_answers"] == 1 and f["verified_rate"] == pytest.approx(1 / 4)
    assert f["held_rate"] == pytest.approx(2 / 4) and f["not_as_planned"] == 2
    assert f["closing_drift"] == 1
    assert f["success_rate"] == pytest.approx(3 / 4) and f["wrong"][0]["k"] == 1
    text = render({"n_placements": 1, "objects_note": "x", "budget_s": 20.0, "tracks": ["mesh"],
                   "records": recs, "targets": {"mesh": 0.95}})  # fmt: skip
    assert "| KUKA-Barrett, mesh | 4 | 75 % | 25 % (95 %) | 50 % | 1 | 1 |" in text
    assert "| o | 1/2 of 4 (1), 1.00 |" in text


@pytest.mark.parametrize("lift", [0.0, 0.001, 0.003])
def test_a_closed_grasp_must_clear_the_table_as_the_approach_demands(kb, box_grasp, lift) -> None:  # type: ignore[no-untyped-def]
    """planning.search.approachable on the box grasp with the table raised by ``lift``: the
    table is a plane, so every link's distance to it drops by exactly ``lift``; the grasp is
    approachable iff the nearest link still clears ``d_min`` (2 mm), while the coal re-check,
    which asks only ``>= 0`` of the table, passes at every lift here."""
    from planning.final_check import check_configuration
    from planning.search import approachable
    from robots.configuration import Configuration
    from robots.environment import Environment, Table

    box, q = box_grasp
    ground = Environment(Table(0.0), [box]).distances(
        Configuration(kb, q), 0.05, include_pads=False, jacobians=False
    )
    lowest = min(d.distance for d in ground if d.obstacle == "table")
    assert 0.002 < lowest < 0.002 + 0.003  # the grid below straddles d_min
    env = Environment(Table(lift), [box])
    assert approachable(kb, env, q, 0.002) == (lowest - lift >= 0.002)
    assert check_configuration(kb, q, box, lift)[1]
