"""``armhand plan`` (issue 12, item 7): the JSON record against an independent forward-kinematics
check of its q, the thesis' method through the same command, bad input named in one line
(exit 2), and the --html page (object, table, contacts with cones, robot; the approach animated).
"""

from __future__ import annotations

import base64
import contextlib
import io
import json
import re

import numpy as np
import pytest

from armhand.cli import main

#: measured: the can at (0.6, 0) on kuka_barrett plans in ~6 s (ours, no approach) once the
#: exact-Q kernel is compiled; the budget is a cap (the planner returns at its first grasp), so
#: a generous one costs nothing when it succeeds and absorbs a first-run compile.
_CAN = ["plan", "--robot", "kuka_barrett", "--object", "can", "--position", "0.6,0.0"]
_FAST = ["--no-approach", "--time-budget", "30"]


@pytest.fixture(scope="module")
def kuka():
    import robots

    return robots.load("kuka_barrett")


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    """One planner run for the JSON and the page: (exit status, record, page path)."""
    page = tmp_path_factory.mktemp("plan") / "plan.html"
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        rc = main([*_CAN, *_FAST, "--json", "--html", str(page)])
    return rc, json.loads(out.getvalue()), page


def _commands(page: str) -> list[dict]:
    import umsgpack

    return [umsgpack.unpackb(base64.b64decode(b)) for b in re.findall(r'_b\("([^"]+)"\)', page)]


def test_json_q_reaches_the_grasp_by_forward_kinematics(planned, kuka):
    """The record's q, run through the robot's own FK (not the planner), puts every fingertip
    pad within 5 mm of its contact with the tip normal within the pad cone + 5 deg of it,
    inside the joint limits; the record carries every field issue 12 names."""
    rc, rec, _ = planned
    assert rc == 0
    for key in ("success", "q", "grasp", "q_unscaled", "q_scaled", "object_pose",
                "collision_free", "min_distance_m", "time_s", "phases", "reason"):  # fmt: skip
        assert key in rec
    assert rec["success"] and rec["status"] == "converged" and rec["reason"] == ""
    q = np.array(rec["q"])
    assert q.shape == (kuka.nq,)
    assert np.all(q >= kuka.lower - 1e-9) and np.all(q <= kuka.upper + 1e-9)
    P, N = np.array(rec["grasp"]["points"]), np.array(rec["grasp"]["normals"])
    assert P.shape == N.shape == (len(kuka.fingers), 3)
    # the record's contact model: rolling contacts on the pads (radius r, centre r behind the
    # tip point along the tip normal); each pad's point with the contact normal as outward
    # normal within 5 mm of the contact, the tip normal within the pad cone + 5 deg of it
    cm = rec["contact_model"]
    assert cm["model"] == "pad"
    r = np.array(cm["pad_radii_m"])
    n = kuka.fingertip_normals(q)
    touch = kuka.fingertip_positions(q) - r[:, None] * n + r[:, None] * N
    err = np.linalg.norm(touch - P, axis=1)
    assert np.all(err <= 0.005), err
    cos = np.sum(n * N, axis=1) / np.linalg.norm(n, axis=1) / np.linalg.norm(N, axis=1)
    limit = np.degrees(cm["pad_cone_rad"]) + 5.0
    assert np.all(np.degrees(np.arccos(np.clip(cos, -1, 1))) <= limit + 1e-6)
    pose = np.array(rec["object_pose"])
    assert pose.shape == (4, 4)
    np.testing.assert_allclose(pose[:2, 3], [0.6, 0.0], atol=1e-9)  # --position, yaw 0
    assert np.all(np.linalg.norm(P[:, :2] - [0.6, 0.0], axis=1) <= 0.1)  # on the can
    assert rec["collision_free"] and rec["min_distance_m"] > 0 and rec["q_unscaled"] > 0
    assert rec["approach"] is None  # --no-approach


def test_html_page_holds_the_scene(planned, kuka):
    """The page is meshcat's, with the object mesh, the table, one friction cone per contact
    and the robot's geometries (static: no approach was planned)."""
    _, rec, page_path = planned
    page = page_path.read_text()
    assert page.startswith("<!DOCTYPE html>") and "handle_command_bytearray" in page
    cmds = _commands(page)
    paths = {c.get("path") for c in cmds if c["type"] == "set_object"}
    assert "/meshcat/object" in paths
    assert {"/meshcat/ground/grid", "/meshcat/ground/plane"} <= paths
    F = len(rec["grasp"]["points"])
    assert {f"/meshcat/grasp/cone_{i}" for i in range(F)} <= paths
    n_geoms = len(kuka.visual_model.geometryObjects)
    assert sum(p.startswith("/meshcat/robot/") for p in paths) == n_geoms
    assert not [c for c in cmds if c["type"] == "set_animation"]


def test_the_approach_is_animated_once(planned, kuka):
    """With an approach path the robot replays it, once, one frame per state (a short synthetic
    path stands in for a planned approach, so the page's frames can be counted)."""
    from types import SimpleNamespace

    from armhand.core.objects import builtin_object
    from armhand.plan_scene import plan_scene
    from planning.result import PlanResult

    _, rec, _ = planned
    q = np.array(rec["q"])
    path = np.linspace(kuka.q_home, q, 7)
    res = PlanResult(
        True, "converged", "", "ours", "kuka_barrett", "can", np.eye(4), q=q,
        approach=SimpleNamespace(success=True, path=path),
    )  # fmt: skip
    page = plan_scene(kuka, res, builtin_object("can").placed(0.6, 0.0)).html()
    anims = [c for c in _commands(page) if c["type"] == "set_animation"]
    assert len(anims) == 1 and anims[0]["options"]["repetitions"] == 1
    n_frames = {len(a["clip"]["tracks"][0]["keys"]) for a in anims[0]["animations"]}
    assert n_frames == {7}


def _planned_result(rec):
    """The PlanResult of the CLI's record (its grasp and q), for the scene's own tests."""
    from planning.result import PlanResult
    from quality.grasp import Grasp

    g = rec["grasp"]
    grasp = Grasp(np.array(g["points"]), np.array(g["normals"]), mu=0.5)
    return PlanResult(True, "converged", "", "ours", "kuka_barrett", "can", np.eye(4),
                      q=np.array(rec["q"]), grasp=grasp)  # fmt: skip


def test_a_plan_page_opens_on_the_grasp(planned, kuka):
    """Issue 21 item 2: the page's camera frames the object and the contacts (all in view,
    centred, the object at least 40 % of the view's height), looks down on them and from
    across the grasp, on the side away from the palm (the hand does not hide the contacts)."""
    from armhand.core.objects import builtin_object
    from armhand.plan_scene import plan_scene

    _, rec, _ = planned
    obj = builtin_object("can").placed(0.6, 0.0)
    res = _planned_result(rec)
    cam = plan_scene(kuka, res, obj).camera
    P = res.grasp.points
    lo, hi = obj.points.min(axis=0), obj.points.max(axis=0)
    box = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                    for z in (lo[2], hi[2])])  # fmt: skip
    ndc = cam.project(np.vstack([box, P]))
    assert np.all(cam.depths(np.vstack([box, P])) > 0) and np.all(np.abs(ndc) <= 1.0)
    assert np.all(np.abs((ndc.max(axis=0) + ndc.min(axis=0)) / 2) < 0.2)
    assert np.ptp(cam.project(box)[:, 1]) >= 0.8  # 40 % of the height (NDC spans 2)
    view = cam.position - cam.target
    assert view[2] > 0  # from above
    axis = P[0, :2] - P[1:, :2].mean(axis=0)
    assert abs(view[:2] @ axis) < 1e-6 * np.linalg.norm(view) * np.linalg.norm(axis) + 1e-9
    palm = kuka.palm_pose(res.q)[:3, 3] - (lo + hi) / 2
    assert view[:2] @ palm[:2] <= 0


def test_the_approach_path_is_drawn_and_the_robot_can_be_see_through(planned, kuka):
    """The palm's path along the approach is a line through its forward-kinematics positions;
    ``robot_opacity`` makes every robot material transparent."""
    from types import SimpleNamespace

    from armhand.core.objects import builtin_object
    from armhand.plan_scene import plan_scene

    _, rec, _ = planned
    from dataclasses import replace

    res = _planned_result(rec)
    path = np.linspace(kuka.q_home, res.q, 5)
    res = replace(res, approach=SimpleNamespace(success=True, path=path))
    cmds = _commands(plan_scene(kuka, res, builtin_object("can").placed(0.6, 0.0),
                                robot_opacity=0.4).html())  # fmt: skip
    line = next(
        c for c in cmds if c["type"] == "set_object" and c["path"].endswith("approach_path")
    )
    packed = line["object"]["geometries"][0]["data"]["attributes"]["position"]["array"]
    pts = np.frombuffer(packed.data, dtype=np.float32).reshape(-1, 3)
    np.testing.assert_allclose(pts, [kuka.palm_pose(q)[:3, 3] for q in path], atol=1e-6)
    robot = [
        c for c in cmds if c["type"] == "set_object" and c["path"].startswith("/meshcat/robot/")
    ]
    assert robot and all(
        c["object"]["materials"][0]["opacity"] == pytest.approx(0.4) for c in robot
    )


def test_thesis_method_runs_and_returns_a_record(capsys):
    assert main([*_CAN, "--method", "thesis", "--time-budget", "10", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["method"] == "thesis" and isinstance(rec["success"], bool)
    assert rec["status"] and (rec["success"] or rec["reason"])
    assert rec["approach"] is None


def test_text_summary(capsys):
    """Without --json: a few lines naming the outcome; a run that finds nothing still exits 0
    (the thesis' method on a budget too short to finish)."""
    assert main([*_CAN, "--method", "thesis", "--time-budget", "1e-3"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("thesis plan of can with kuka_barrett: ")
    assert "Q unscaled" in out and "time " in out


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"--object": "no_such_object"}, "--object"),
        ({"--position": "0.6"}, "--position"),
        ({"--position": "0.6,abc"}, "--position[1]"),
        ({"--position": "nan,0"}, "--position[0]"),
        ({"--yaw": "nan"}, "--yaw"),
        ({"--method": "fast"}, "--method"),
        ({"--time-budget": "0"}, "--time-budget"),
        ({"--robot": "no_robot"}, "robot"),  # robots.load names it so in every command
        ({"--q0": "1,2"}, "--q0"),
        ({"--html": "/nonexistent/dir/x.html"}, "--html"),
        ({"--pad-cone": "95"}, "--pad-cone"),
        ({"--pad-cone": "wide"}, "--pad-cone"),
        ({"--method": "thesis", "--pad-cone": "30"}, "--pad-cone"),
        ({"--workers": "0"}, "--workers"),
        ({"--workers": "two"}, "--workers"),
        ({"--method": "brute", "--workers": "2"}, "--workers"),
        ({"--robot-opacity": "0"}, "--robot-opacity"),
        ({"--robot-opacity": "1.5"}, "--robot-opacity"),
    ],
)
def test_bad_input_is_one_line_naming_the_field(change, field, capsys):
    args = dict(zip(_CAN[1::2], _CAN[2::2]))
    args.update(change)
    argv = ["plan"] + [t for kv in args.items() for t in kv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"armhand: error: {field}"), err


def test_unparsable_object_file_is_named(tmp_path, capsys):
    bad = tmp_path / "bad.ply"
    bad.write_text("this is not a ply file\n")
    assert main([*_CAN[:3], "--object", str(bad), "--position", "0.6,0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("armhand: error: --object")


def test_negative_position_is_read_as_a_value(capsys):
    """``--position -0.6,0`` is a value, not an option (the shell's negative-number rule)."""
    assert main([*_CAN[:5], "--position", "-0.6,nan"]) == 2
    assert capsys.readouterr().err.startswith("armhand: error: --position[1]")


def test_point_contacts_flag_plans_with_the_tip_points(kuka, capsys):
    """--point-contacts: the thesis' fingertip model; by FK the tip points themselves lie within
    5 mm of the contacts with the tip normals within 5 deg; with --pad-cone too it is refused."""
    assert main([*_CAN, *_FAST, "--point-contacts", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["success"] and rec["contact_model"] == {"model": "point"}
    q = np.array(rec["q"])
    P, N = np.array(rec["grasp"]["points"]), np.array(rec["grasp"]["normals"])
    assert np.all(np.linalg.norm(kuka.fingertip_positions(q) - P, axis=1) <= 0.005)
    cos = np.sum(kuka.fingertip_normals(q) * N, axis=1)
    assert np.all(np.degrees(np.arccos(np.clip(cos, -1, 1))) <= 5.0 + 1e-6)
    assert main([*_CAN, "--point-contacts", "--pad-cone", "20"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("armhand: error: --pad-cone") and "Traceback" not in err
