"""``armhand ik``: target files, bad input named in one line (exit 2), the exit status of failed
targets (1), the JSON record against an independent forward-kinematics check, the packaged
example regenerated from its documented recipe, and the --html page."""

from __future__ import annotations

import json

import numpy as np
import pytest

from armhand.cli import main
from armhand.core.examples import example_path


@pytest.fixture(scope="module")
def kuka():
    import robots

    return robots.load("kuka_barrett")


def _write(tmp_path, data, name="t.json"):
    p = tmp_path / name
    p.write_text(data if isinstance(data, str) else json.dumps(data))
    return str(p)


def test_packaged_targets_are_their_documented_recipe(kuka):
    """The packaged file is target_file(example_configurations(kuka)) (files.py's docstring)."""
    from armhand.ik.files import example_configurations, target_file

    packaged = json.loads(example_path("kuka_barrett_targets").read_text())
    again = target_file(kuka, example_configurations(kuka))
    assert len(packaged["targets"]) == len(again["targets"]) == 3
    for a, b in zip(packaged["targets"], again["targets"]):
        np.testing.assert_allclose(a["points"], b["points"], atol=1e-12)
        np.testing.assert_allclose(a["normals"], b["normals"], atol=1e-12)


def test_json_results_match_forward_kinematics(kuka, capsys):
    """Each record's q, run through FK independently, meets its target within the tolerances,
    lies within the limits, and the reported errors are those of that q."""
    from armhand.ik.files import load_targets

    assert main(["ik", "--targets", "kuka_barrett_targets", "--json", "--no-table"]) == 0
    out = json.loads(capsys.readouterr().out)
    targets = load_targets(example_path("kuka_barrett_targets"))
    assert out["robot"] == "kuka_barrett" and out["method"] == "qp"
    assert len(out["results"]) == len(targets)
    for rec, t in zip(out["results"], targets):
        fk = kuka.forward_kinematics(rec["q"])
        pos = np.linalg.norm(fk.positions - t.points, axis=1)
        n = fk.normals / np.linalg.norm(fk.normals, axis=1, keepdims=True)
        ang = np.arccos(np.clip(np.sum(n * t.normals, axis=1), -1, 1))
        assert rec["success"] and rec["status"] == "converged"
        assert np.all(pos <= 0.005) and np.all(ang <= np.radians(3.0))
        np.testing.assert_allclose(rec["position_errors_m"], pos, atol=1e-9)
        np.testing.assert_allclose(rec["normal_errors_rad"], ang, atol=1e-6)
        assert np.all(np.array(rec["q"]) >= kuka.lower) and np.all(np.array(rec["q"]) <= kuka.upper)
        assert rec["min_distances"] == {}


def test_table_and_object_distances_are_rechecked_by_coal(kuka, capsys, tmp_path):
    """With the mug and the table, every reported minimum distance is >= d_min and equals an
    independent all-pairs coal query at the returned q (the robot's own pairs by
    ``pin.computeDistances``)."""
    import coal
    import pinocchio as pin

    from armhand.core.objects import load_object
    from armhand.ik.files import object_pose

    argv = ["ik", "--targets", "kuka_barrett_targets", "--object", "mug",
            "--object-pose", "0.3,0.3,0,0.5", "--json"]  # fmt: skip
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    mug = load_object(example_path("mug"))
    T = object_pose([0.3, 0.3, 0.0, 0.5])
    hull = coal.StdVec_Vec3s()
    hull.extend(list(mug.points))
    mug_geo = coal.Convex.convexHull(hull, False, "Qt")
    pads = set(kuka.fingertip_geometries)
    for rec in out["results"]:
        assert set(rec["min_distances"]) == {"mug", "table", "self"}
        gm = kuka.collision_model
        data, gdata = kuka.model.createData(), pin.GeometryData(gm)
        pin.forwardKinematics(kuka.model, data, np.array(rec["q"]))
        pin.updateGeometryPlacements(kuka.model, data, gm, gdata)
        d_mug = np.inf
        for k, obj in enumerate(gm.geometryObjects):
            if obj.name in pads:
                continue
            M = gdata.oMg[k]
            req, res = coal.DistanceRequest(), coal.DistanceResult()
            d = coal.distance(obj.geometry, coal.Transform3s(M.rotation, M.translation),
                              mug_geo, coal.Transform3s(T[:3, :3], T[:3, 3]), req, res)  # fmt: skip
            d_mug = min(d_mug, d)
        assert rec["min_distances"]["mug"] >= 0.005 - 1e-9
        assert rec["min_distances"]["mug"] == pytest.approx(d_mug, abs=1e-5)
        assert rec["min_distances"]["table"] >= 0.005 - 1e-9
        pin.computeDistances(kuka.model, data, gm, gdata, np.array(rec["q"]))
        d_self = min(r.min_distance for r in gdata.distanceResults)
        assert rec["min_distances"]["self"] == pytest.approx(d_self, abs=1e-5)
        if rec["success"]:
            assert d_self >= 0.005 - 1e-5


def test_a_built_in_object_is_an_obstacle_checked_by_its_closed_form(kuka, capsys):
    """``--object can`` (a built-in, not a file): the reported distance to the can equals the
    distance of every non-pad geometry to the can's closed-form cylinder (coal's own
    ``Cylinder``, independent of the sampled hull the solver uses, within the hull's facets)."""
    import coal
    import pinocchio as pin

    from armhand.core.objects import builtin_object

    argv = ["ik", "--targets", "kuka_barrett_targets", "--object", "can",
            "--object-pose", "0.3,0.3,0.0575,0", "--json"]  # fmt: skip
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    can = builtin_object("can")  # centred on its own origin: 66 mm across, 115 mm tall
    lo, hi = can.points.min(axis=0), can.points.max(axis=0)
    radius, height = 0.5 * float(hi[0] - lo[0]), float(hi[2] - lo[2])
    centre = np.array([0.3, 0.3, 0.0575])
    cyl = coal.Cylinder(radius, height)
    pads = set(kuka.fingertip_geometries)
    gm = kuka.collision_model
    for rec in out["results"]:
        assert set(rec["min_distances"]) == {"can", "table", "self"}
        data, gdata = kuka.model.createData(), pin.GeometryData(gm)
        pin.forwardKinematics(kuka.model, data, np.array(rec["q"]))
        pin.updateGeometryPlacements(kuka.model, data, gm, gdata)
        d = min(
            coal.distance(o.geometry, coal.Transform3s(gdata.oMg[k].rotation,
                          gdata.oMg[k].translation), cyl,
                          coal.Transform3s(np.eye(3), centre), coal.DistanceRequest(),
                          coal.DistanceResult())
            for k, o in enumerate(gm.geometryObjects) if o.name not in pads
        )  # fmt: skip
        assert rec["min_distances"]["can"] >= 0.005 - 1e-9
        assert rec["min_distances"]["can"] == pytest.approx(d, abs=2e-3)


def test_an_unknown_object_name_lists_the_built_ins(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = ["ik", "--targets", "kuka_barrett_targets", "--object", "bottl", "--object-pose",
            "0.3,0.3,0,0"]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("armhand: error: --object")
    assert "built-in object (apple" in err and "did you mean 'bottle'?" in err


def test_text_output_has_one_line_per_target(capsys):
    assert main(["ik", "--targets", "kuka_barrett_targets"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [line.split(":")[0] for line in lines] == ["target 0", "target 1", "target 2"]


def test_a_single_target_object_is_accepted(kuka, capsys, tmp_path):
    from armhand.ik.targets import GraspTarget

    t = GraspTarget.from_configuration(kuka, kuka.q_home)
    path = _write(tmp_path, t.to_dict())
    assert main(["ik", "--targets", path, "--json", "--no-table", "--max-restarts", "0"]) == 0
    assert len(json.loads(capsys.readouterr().out)["results"]) == 1


def test_a_failed_target_exits_1_with_its_record(kuka, capsys, tmp_path):
    """A point 5 m away is beyond the reach: success false, status infeasible, exit 1."""
    t = {"points": [[5.0, 0, 1], [5.0, 0.05, 1], [5.0, -0.05, 1]],
         "normals": [[1.0, 0, 0], [-1.0, 0, 0], [-1.0, 0, 0]]}  # fmt: skip
    assert main(["ik", "--targets", _write(tmp_path, t), "--json"]) == 1
    rec = json.loads(capsys.readouterr().out)["results"][0]
    assert rec["success"] is False and rec["status"] == "infeasible" and rec["reason"]


_GOOD = {"points": [[0.4, 0, 0.5], [0.45, 0.05, 0.5], [0.45, -0.05, 0.5]],
         "normals": [[1.0, 0, 0], [-1.0, 0, 0], [-1.0, 0, 0]]}  # fmt: skip


@pytest.mark.parametrize(
    ("content", "argv", "field"),
    [
        ({"points": _GOOD["points"][:2], "normals": _GOOD["normals"][:2]}, [], "targets.points"),
        ({"points": [[float("nan"), 0, 0], *_GOOD["points"][1:]], "normals": _GOOD["normals"]},
         [], "targets.points"),
        ({"points": _GOOD["points"], "normals": [[0, 0, 0], *_GOOD["normals"][1:]]}, [],
         "targets.normals[0]"),
        ('{"targets": [', [], "--targets"),
        ({"targets": [_GOOD], "robot": "x"}, [], "--targets"),
        ({"targets": [dict(_GOOD, weight=1)]}, [], "targets[0]"),
        ({"targets": []}, [], "targets"),
        (_GOOD, ["--method", "newton"], "--method"),
        (_GOOD, ["--q0", "1,2,3"], "--q0"),
        (_GOOD, ["--object", "mug"], "--object-pose"),
        (_GOOD, ["--object", "mug", "--object-pose", "0,0,0"], "--object-pose"),
        (_GOOD, ["--tol-position", "0"], "--tol-position"),
        (_GOOD, ["--html", "/nonexistent/dir/x.html"], "--html"),
    ],
)  # fmt: skip
def test_bad_input_is_one_line_naming_the_field(content, argv, field, capsys, tmp_path):
    path = _write(tmp_path, content)
    assert main(["ik", "--targets", path, *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert err.startswith(f"armhand: error: {field}"), err


def test_unknown_target_file_lists_the_packaged_ones(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["ik", "--targets", "kuka_targets"]) == 2
    assert "packaged: kuka_barrett_targets" in capsys.readouterr().err


def test_html_replays_the_phases(tmp_path, capsys):
    """The page holds one animation whose robot frames are the trace's phases plus the held
    result, and each target's contacts are in place only during its own solve."""
    import base64
    import re

    import umsgpack

    import robots
    from armhand.ik import solve_ik
    from armhand.ik.files import load_targets
    from armhand.ik_scene import ik_scene

    robot = robots.load("kuka_barrett")
    targets = load_targets(example_path("kuka_barrett_targets"))[:2]
    results = [solve_ik(robot, t, trace=True, max_restarts=0) for t in targets]
    scene = ik_scene(robot, results, targets)
    page = scene.html()
    cmds = [umsgpack.unpackb(base64.b64decode(b)) for b in re.findall(r'_b\("([^"]+)"\)', page)]
    anims = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anims) == 1
    clips = {a["path"]: a["clip"] for a in anims[0]["animations"]}
    n_frames = {len(c["tracks"][0]["keys"]) for c in clips.values()}
    expected = sum(sum(min(len(p.configurations), 40) for p in r.trace) + 10 for r in results)
    assert n_frames == {expected}
    first = [k["value"] for k in clips["/meshcat/targets/t0"]["tracks"][0]["keys"]]
    own = sum(min(len(p.configurations), 40) for p in results[0].trace) + 10
    assert all(v == [0, 0, 0] for v in first[:own]) and all(v != [0, 0, 0] for v in first[own:])
    out = tmp_path / "ik.html"
    assert main(["ik", "--targets", "kuka_barrett_targets", "--html", str(out)]) == 0
    assert out.stat().st_size > 100_000


def test_pad_cone_reaches_pad_targets_checked_by_forward_kinematics(kuka, tmp_path, capsys):
    """--pad-cone: contacts that the pads of a known configuration touch with push directions
    20 deg off the tip normals; each q, through FK, has every pad sphere's point along the push
    direction within 5 mm of its contact and the tip normal within 30 + 3 deg."""
    from armhand.core.frames import rotation_about

    rng = np.random.default_rng(4)
    r = np.array([f.pad_radius for f in kuka.fingers])
    entries = []
    for _ in range(2):
        fk = kuka.forward_kinematics(kuka.random_configuration(rng))
        U = np.array([rotation_about(np.cross(n, [0.3, -0.2, 0.9]), np.radians(20.0)) @ n
                      for n in fk.normals])  # fmt: skip
        P = fk.positions - r[:, None] * fk.normals + r[:, None] * U
        entries.append({"points": P.tolist(), "normals": U.tolist()})
    path = _write(tmp_path, {"targets": entries})
    assert main(["ik", "--targets", path, "--pad-cone", "30", "--json", "--no-table"]) == 0
    for rec, e in zip(json.loads(capsys.readouterr().out)["results"], entries):
        fk = kuka.forward_kinematics(rec["q"])
        U = np.array(e["normals"])
        touch = fk.positions - r[:, None] * fk.normals + r[:, None] * U
        assert np.all(np.linalg.norm(touch - np.array(e["points"]), axis=1) <= 0.005)
        ang = np.degrees(np.arccos(np.clip(np.sum(fk.normals * U, axis=1), -1, 1)))
        assert np.all(ang <= 33.0 + 1e-6)
    for bad, method in (("95", "qp"), ("30", "tfcc")):
        code = main(["ik", "--targets", path, "--pad-cone", bad, "--method", method])
        err = capsys.readouterr().err
        assert code == 2 and "--pad-cone" in err and "Traceback" not in err
