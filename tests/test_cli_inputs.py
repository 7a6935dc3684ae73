"""Issue 19 item 4, the input side: strict JSON on every --json, every numeric option checked
(one line naming it, exit 2; the Python API refuses the same values), the start configuration
checked (planning.start.check_start), Ctrl-C ending with one line and status 130, and an
interrupted benchmark keeping its finished batches."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from armhand.cli import main
from armhand.core.errors import InputError

#: ``armhand calib points`` on the packaged example point sets (the options under test follow)
CALIB_POINTS = ["calib", "points", "--camera", "camera_points", "--base", "base_points"]


def _strict(text: str):
    """Parse ``text`` refusing NaN and +-Infinity (RFC 8259 JSON)."""

    def refuse(name):
        raise ValueError(f"not strict JSON: {name}")

    return json.loads(text, parse_constant=refuse)


# ------------------------------------------------------------------------------ strict JSON
def test_strict_parser_can_fail():
    with pytest.raises(ValueError, match="Infinity"):
        _strict('{"min_distance_m": Infinity}')
    with pytest.raises(ValueError, match="NaN"):
        _strict("[NaN]")
    assert _strict('{"a": null}') == {"a": None}


def test_dumps_turns_non_finite_floats_into_null():
    from armhand.core.output import dumps

    obj = {
        "inf": math.inf,
        "nan": float("nan"),
        "np": [np.float64(-np.inf), np.int64(3), np.array([1.5, np.nan]), np.bool_(True)],
        "tuple": (1.0, 2),
        "ok": 0.25,
    }
    assert "Infinity" in json.dumps({"inf": math.inf})  # what json.dumps alone gives
    text = dumps(obj)
    assert _strict(text) == {
        "inf": None,
        "nan": None,
        "np": [None, 3, [1.5, None], True],
        "tuple": [1.0, 2],
        "ok": 0.25,
    }
    json.dumps(_strict(text), allow_nan=False)


def test_failed_plan_json_is_strict(monkeypatch, capsys):
    """A failed plan has no clearance (min_distance_m = inf): --json prints null, not
    Infinity (the planner is stubbed: the record's serialisation is what is checked)."""
    import planning.planner
    from planning.result import PlanResult

    def failed(robot, obj, **kw):
        return PlanResult(
            False, "max_time", "nothing", "ours", robot.name, obj.name, np.eye(4),
            min_distances={"object": math.inf, "table": math.inf},
        )  # fmt: skip

    assert PlanResult(False, "max_time", "", "ours", "r", "o", np.eye(4)).min_distance_m == math.inf
    monkeypatch.setattr(planning.planner, "plan_grasp", failed)
    assert main(["plan", "--object", "can", "--position", "0.6,0", "--json"]) == 0
    rec = _strict(capsys.readouterr().out)
    assert rec["success"] is False and rec["min_distance_m"] is None
    assert rec["min_distances"] == {"object": None, "table": None}


def test_failed_ik_and_aperture_json_are_strict(capsys, tmp_path):
    """An unreachable IK target (exit 1) and the aperture run print strict JSON."""
    targets = tmp_path / "far.json"
    far = [[5.0, 0.0, 0.5], [5.0, 0.1, 0.5], [5.0, -0.1, 0.5]]
    normals = [[0.0, -1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]]
    targets.write_text(json.dumps({"points": far, "normals": normals}))
    assert main(["ik", "--targets", str(targets), "--max-restarts", "0", "--json"]) == 1
    rec = _strict(capsys.readouterr().out)
    assert rec["results"][0]["success"] is False
    assert main(["aperture", "--starts", "1", "--json"]) == 0
    assert _strict(capsys.readouterr().out)["pad_cone_rad"] == pytest.approx(np.radians(30.0))
    # without --pad-cone, the robot's own cone, the one its planner uses
    from robots.panda_allegro import PAD_CONE

    assert main(["aperture", "--robot", "panda_allegro", "--starts", "1", "--json"]) == 0
    assert _strict(capsys.readouterr().out)["pad_cone_rad"] == PAD_CONE


# ------------------------------------------------------------------------ numeric options
#: (argv, option): each is refused at parse time with one line naming the option, exit 2.
BAD_VALUES = [
    (["plan", "--object", "can", "--position", "0.6,0", "--seed", "-1"], "--seed"),
    (["plan", "--object", "can", "--position", "0.6,0", "--seed", "2.5"], "--seed"),
    (["plan", "--object", "can", "--position", "0.6,0", "--time-budget", "nan"], "--time-budget"),
    (["plan", "--object", "can", "--position", "0.6,0", "--time-budget", "-3"], "--time-budget"),
    (["plan", "--object", "can", "--position", "0.6,0", "--workers", "2.5"], "--workers"),
    (["plan", "--object", "can", "--position", "0.6", "--json"], "--position"),
    (["plan", "--object", "can", "--position", "0.6,x"], "--position[1]"),
    (["plan", "--object", "can", "--position", "0.6,0", "--yaw", "inf"], "--yaw"),
    (["plan", "--object", "can", "--position", "0.6,0", "--q0", "0,1"], "--q0"),
    (["ik", "--targets", "kuka_barrett_targets", "--seed", "-1"], "--seed"),
    (["ik", "--targets", "kuka_barrett_targets", "--max-restarts", "2.5"], "--max-restarts"),
    (["ik", "--targets", "kuka_barrett_targets", "--max-restarts", "-1"], "--max-restarts"),
    (["ik", "--targets", "kuka_barrett_targets", "--time-budget", "0"], "--time-budget"),
    (["ik", "--targets", "kuka_barrett_targets", "--tol-position", "nan"], "--tol-position"),
    (["ik", "--targets", "kuka_barrett_targets", "--table-height", "inf"], "--table-height"),
    (["ik", "--targets", "kuka_barrett_targets", "--d-min", "abc"], "--d-min"),
    (["ik", "--targets", "kuka_barrett_targets", "--mu", "-0.5"], "--mu"),
    (["aperture", "--starts", "0"], "--starts"),
    (["aperture", "--starts", "1.5"], "--starts"),
    (["aperture", "--seed", "-2"], "--seed"),
    (["aperture", "--pad-cone", "nan"], "--pad-cone"),
    ([*CALIB_POINTS, "--max-iterations", "2.5"], "--max-iterations"),
    ([*CALIB_POINTS, "--seed", "-1"], "--seed"),
    ([*CALIB_POINTS, "--tol", "inf"], "--tol"),
    (["bench", "ik", "--workers", "0"], "--workers"),
    (["bench", "ik", "--n", "2.5"], "--n"),
    (["view", "--mu", "-1", "--html", "x.html"], "--mu"),
    (["quality", "--grasp", "box_grasp", "--edges", "2.5"], "--edges"),
    (["quality", "--grasp", "box_grasp", "--time-budget", "nan"], "--time-budget"),
    (["fk", "--q", "0,1,2"], "--q"),
]


def _run(argv, capsys):
    try:
        rc = main(argv)
    except SystemExit as exc:
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize(
    "argv,option", BAD_VALUES, ids=lambda v: " ".join(v) if isinstance(v, list) else v
)
def test_bad_numeric_value_is_one_line_naming_the_option(
    argv, option, capsys, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    rc, out, err = _run(argv, capsys)
    assert rc == 2, (rc, err)
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert option in lines[0] and "Traceback" not in err


@pytest.mark.parametrize(
    "argv",
    [
        ["aperture", "--starts", "1", "--seed", "3", "--json"],
        [*CALIB_POINTS, *"--method hi --seed 0 --max-iterations 5 --tol 1e-6 --json".split()],
        ["fk", "--q", ",".join(["0"] * 14), "--json"],
    ],
    ids=["aperture", "calib", "fk"],
)
def test_good_values_still_pass(argv, capsys):
    rc, out, err = _run(argv, capsys)
    assert rc == 0, err
    _strict(out)


def test_validation_helpers():
    from armhand.core.validation import as_count, as_float, as_int, as_seed

    assert as_seed("seed", 0) == 0 and as_seed("seed", "7") == 7 and as_seed("s", np.int64(3)) == 3
    for bad in (-1, 2.5, 2.0, "2.5", "x", True, None, float("nan")):
        with pytest.raises(InputError, match="^seed: expected an integer >= 0"):
            as_seed("seed", bad)
    assert as_int("n", "-3") == -3 and as_int("n", 0, 0) == 0
    with pytest.raises(InputError, match="^n: expected an integer >= 0"):
        as_int("n", -1, 0)
    assert as_count("k", "4") == 4
    with pytest.raises(InputError, match="^k: expected a positive integer"):
        as_count("k", 0)
    assert as_float("x", "-0.5") == -0.5
    for bad in ("nan", "inf", "abc", [1.0, 2.0]):
        with pytest.raises(InputError, match="^x: "):
            as_float("x", bad)


def test_the_api_refuses_bad_seeds_and_counts():
    """The seed of every planning method enters contact_point_analysis; the IK and the aperture
    check theirs: each refuses with an InputError naming the parameter."""
    import robots
    from armhand.core.objects import builtin_object
    from armhand.ik import solve_ik
    from armhand.ik.aperture import opposition_widths
    from planning import plan_grasp
    from planning.candidates import contact_point_analysis

    can = builtin_object("can").placed(0.6, 0.0)
    assert len(contact_point_analysis(can, seed=3)) >= 4
    for bad in (-1, 2.5):
        with pytest.raises(InputError, match="^seed: "):
            contact_point_analysis(can, seed=bad)
    kb = robots.load("kuka_barrett")
    for method in ("ours", "thesis", "brute"):
        with pytest.raises(InputError, match="^seed: "):
            plan_grasp(kb, can, method=method, seed=-1, approach=False)
    target = {
        "points": kb.fingertip_positions(kb.q_home),
        "normals": kb.fingertip_normals(kb.q_home),
    }
    assert solve_ik(kb, target, seed=1, max_restarts=0).success
    for kwargs, field in (({"seed": -1}, "seed"), ({"max_restarts": 2.5}, "max_restarts"),
                          ({"max_iterations": 0}, "max_iterations")):  # fmt: skip
        with pytest.raises(InputError, match=f"^{field}: "):
            solve_ik(kb, target, **kwargs)
    with pytest.raises(InputError, match="^seed: "):
        opposition_widths(kb, starts=1, seed=-1)
    with pytest.raises(InputError, match="^starts: "):
        opposition_widths(kb, starts=1.5)


# ------------------------------------------------------------------------- the start q0
#: kuka_barrett starts (found by search, checked below): the proximal link of finger 2 20 mm
#: inside the can at CAN_XY; an arm turned down so that link a5 is ~99 mm under the table top.
Q_IN_CAN = [-0.217, -1.078, -0.072, 1.185, -0.074, -1.145, -0.235,
            0.6, 0.3, 0.35, 0.6, 0.3, 0.6, 0.3]  # fmt: skip
CAN_XY = (0.563, -0.222)
Q_IN_TABLE = [1.3, -2.03, 1.53, 0.05, 2.55, -1.82, 2.03, 0.16, 0.29, 1.35, 2.36, 0.47, 0.63, 0.2]


@pytest.fixture(scope="module")
def kuka():
    import robots

    return robots.load("kuka_barrett")


@pytest.fixture(scope="module")
def can():
    from armhand.core.objects import builtin_object

    return builtin_object("can").placed(*CAN_XY)


def test_a_good_start_passes(kuka, can):
    from planning.start import check_start

    q = check_start(kuka, kuka.q_home, can)
    np.testing.assert_array_equal(q, kuka.q_home)
    assert check_start(kuka, Q_IN_CAN, None).shape == (kuka.nq,)  # clear without the can
    check_start(kuka, Q_IN_TABLE, can, table_height=None)  # clear without the table


def test_a_start_beyond_a_limit_is_named(kuka, can):
    from planning.start import check_start

    q = kuka.q_home.copy()
    q[3] = kuka.upper[3] + 0.2
    with pytest.raises(InputError, match=r"^q0: outside the joint limits: a4 = 2\.294 is outside"):
        check_start(kuka, q, can)


def test_a_start_in_the_table_is_named(kuka, can):
    from planning.start import check_start

    with pytest.raises(InputError, match=r"^q0: .*collides with the table .*below its top") as e:
        check_start(kuka, Q_IN_TABLE, None)
    assert "object" not in str(e.value) and "itself" not in str(e.value)
    with pytest.raises(InputError, match="table"):  # the hand under a raised table top
        check_start(kuka, kuka.q_home, None, table_height=0.30)


def test_a_start_in_the_object_is_named(kuka, can):
    from planning.start import check_start

    with pytest.raises(InputError, match=r"^q0: .*the object 'can' \(its convex hull\): \S+ is "):
        check_start(kuka, Q_IN_CAN, can)


def test_plan_refuses_a_bad_q0_in_one_line(capsys, monkeypatch):
    """Refused before planning (the planner is replaced by one that fails the test)."""
    import planning.planner

    def never(*a, **kw):
        raise AssertionError("planned with a bad start")

    monkeypatch.setattr(planning.planner, "plan_grasp", never)
    base = ["plan", "--object", "can", "--position", ",".join(map(str, CAN_XY)), "--json"]
    for q0, what in ((Q_IN_CAN, "object 'can'"), (Q_IN_TABLE, "table")):
        rc, out, err = _run([*base, "--q0", ",".join(map(str, q0))], capsys)
        assert rc == 2 and out == ""
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("armhand: error: --q0: ") and what in err
    bad = list(Q_IN_CAN)
    bad[0] = 3.5
    rc, out, err = _run([*base, "--q0", ",".join(map(str, bad))], capsys)
    assert rc == 2 and "--q0: outside the joint limits: a1 = 3.5" in err
    with pytest.raises(AssertionError, match="bad start"):  # a good q0 gets to the planner
        main([*base, "--q0", ",".join(["0.1"] * 14)])


@pytest.mark.slow
def test_ik_refuses_a_q0_in_the_object(capsys):
    argv = ["ik", "--targets", "kuka_barrett_targets", "--object", "can", "--object-pose",
            f"{CAN_XY[0]},{CAN_XY[1]},0.0575,0", "--q0", ",".join(map(str, Q_IN_CAN))]  # fmt: skip
    rc, out, err = _run(argv, capsys)
    assert rc == 2 and err.startswith("armhand: error: --q0: ") and "object 'can'" in err
    rc, out, err = _run([*argv, "--method", "dls", "--json"], capsys)  # no limits, no obstacles
    assert rc in (0, 1) and _strict(out)["results"]


# ----------------------------------------------------------------------------- Ctrl-C
def test_ctrl_c_is_one_line_and_status_130(monkeypatch, capsys):
    import armhand.cli.robots

    def interrupted(name):
        raise KeyboardInterrupt

    monkeypatch.setattr(armhand.cli.robots, "load_robot", interrupted)
    rc, out, err = _run(["fk", "--json"], capsys)
    assert rc == 130 and out == "" and err == "armhand: interrupted\n"
    monkeypatch.undo()
    assert _run(["fk", "--json"], capsys)[0] == 0


_CALLS = {"n": 0}


def _interrupt_after_first(batch):
    """A batch function: the first batch gives its records, the next raises Ctrl-C (one worker
    process runs the batches in order; its count lives in that process)."""
    _CALLS["n"] += 1
    if _CALLS["n"] > 1:
        raise KeyboardInterrupt
    return [{"batch": batch, "value": math.inf}]


def _doubled(batch):
    return [2 * v for v in batch]


def test_run_batches_keeps_the_finished_batches():
    from armhand.core.batches import BatchesInterrupted, run_batches

    assert run_batches(_doubled, [[1], [2, 3]], workers=1) == [[2], [4, 6]]
    with pytest.raises(BatchesInterrupted) as e:
        run_batches(_interrupt_after_first, [0, 1, 2, 3], workers=1)
    assert isinstance(e.value, KeyboardInterrupt)
    assert e.value.total == 4 and e.value.finished == {0: [{"batch": 0, "value": math.inf}]}


def test_an_interrupted_bench_writes_its_finished_batches(monkeypatch, capsys, tmp_path):
    """`armhand bench ik` interrupted after its first batch: status 130, one line naming the
    partial file, which holds that batch's records (strict JSON), marked interrupted."""
    import armhand.ik.bench

    monkeypatch.setattr(armhand.ik.bench, "solve_batch", _interrupt_after_first)
    out_dir = tmp_path / "out"
    rc, out, err = _run(["bench", "ik", "--quick", "--workers", "1", "--out", str(out_dir)], capsys)
    assert rc == 130, err
    partial = out_dir / "ik.partial.json"
    assert err.strip().splitlines()[-1] == (
        f"armhand: interrupted; 1 of {_strict(partial.read_text())['batches_total']} batches "
        f"finished before it, their records are in {partial}"
    )
    data = _strict(partial.read_text())
    assert data["interrupted"] is True and data["batches_done"] == 1
    assert data["batches_total"] > 1 and len(data["records"]) == 1
    assert data["records"][0]["value"] is None and data["_meta"]["benchmark"] == "ik"
    assert not (out_dir / "ik.json").exists()


# ------------------------------------------------------------------------ malformed files
@pytest.mark.parametrize(
    "argv,option",
    [
        (["ik", "--targets", "{missing}"], "--targets"),
        (["ik", "--targets", "{empty}"], "--targets"),
        (["quality", "--grasp", "{missing}"], "--grasp"),
        (["quality", "--grasp", "{empty}"], "--grasp"),
        (["calib", "points", "--camera", "{empty}", "--base", "base_points"], "--camera"),
        (["calib", "axxb", "--poses", "{empty}"], "--poses"),
        (["plan", "--object", "{empty_ply}", "--position", "0.6,0"], "--object"),
        (["view", "--object", "{empty_ply}", "--html", "{tmp}/v.html"], "--object"),
    ],
    ids=lambda v: " ".join(v) if isinstance(v, list) else v,
)
def test_missing_and_empty_files_are_one_line(argv, option, capsys, tmp_path):
    (tmp_path / "empty.json").write_text("")
    (tmp_path / "empty.ply").write_text("")
    subs = {
        "{missing}": str(tmp_path / "missing.json"),
        "{empty}": str(tmp_path / "empty.json"),
        "{empty_ply}": str(tmp_path / "empty.ply"),
        "{tmp}": str(tmp_path),
    }
    argv = [subs.get(a, a).replace("{tmp}", str(tmp_path)) for a in argv]
    rc, out, err = _run(argv, capsys)
    assert rc == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert option in err or "missing.json" in err or "empty" in err, err
    assert Path(tmp_path).is_dir()
