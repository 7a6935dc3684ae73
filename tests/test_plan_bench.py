"""``armhand bench plan``: the quick run writes the documented keys, its figures are those of
its per-problem records (recomputed here with the standard library, and checked on hand-made
records whose figures are known), the problem set follows the protocol, and a Dask cluster runs
the same problems as the process pool. No timing is asserted; the planners' outcomes under
small time budgets depend on the machine's speed, so only the structure is compared across
executors."""

from __future__ import annotations

import json
import math
import statistics as pystats

import pytest

from planning import bench


def _p(x, q):
    """Linear-interpolation percentile, by hand."""
    s = sorted(x)
    pos = q / 100 * (len(s) - 1)
    lo = math.floor(pos)
    hi = min(lo + 1, len(s) - 1)
    return s[lo] + (pos - lo) * (s[hi] - s[lo])


def _same(a, b):
    if a != a:  # NaN
        return b != b
    return b == pytest.approx(a)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    from armhand.bench import run_benchmark

    out = tmp_path_factory.mktemp("plan")
    run_benchmark("plan", out, quick=True, options={"workers": 2})
    return json.loads((out / "plan.json").read_text())


@pytest.mark.slow
def test_quick_run_writes_the_documented_keys(quick):
    assert set(quick) == set(bench.JSON_KEYS) | {"_meta"}
    probs, _ = bench.problems(quick=True)
    assert quick["n_problems"] == len(probs) == 2
    assert set(quick["methods"]) == {s.label for s in bench.methods(quick=True)}
    for label, m in quick["methods"].items():
        assert set(m) == set(bench.METHOD_KEYS)
        assert set(m["figures"]) == set(bench.FIGURE_KEYS)
        assert m["time_budget_s"] == bench.QUICK_BUDGET_S
        for r in m["per_problem"]:
            assert set(r) == set(bench.RECORD_KEYS)
            # the strict success implies the thesis' own (5.3) acceptance
            assert r["accepted_53"] or not r["success"]
            if r["accepted_53"] and not r["success"]:
                assert r["status"] == "local_minimum" and r["reason"].startswith(
                    "accepted by (5.3)"
                )
        assert (m["figures"]["examined_total"] is not None) == (label == "brute")
    # the brute force ran the thesis' objects at the first placement only
    brute = quick["methods"]["brute"]["per_problem"]
    assert [r["object"] for r in brute] == ["apple"]
    assert quick["speed_ratio"]["problems"] == [r["index"] for r in brute]
    text = bench.render(quick)
    assert all(f"| {label} |" in text for label in quick["methods"])
    assert "Table 5.3" in text and "Table 5.4" in text


def test_figures_are_those_of_the_records(quick):
    for m in quick["methods"].values():
        recs = m["per_problem"]
        for f, rs in [(m["figures"], recs)] + [
            (g, [r for r in recs if r["group"] == name]) for name, g in m["groups"].items()
        ]:
            times = [r["time_s"] for r in rs]
            ok = [r for r in rs if r["success"]]
            assert f["n"] == len(rs)
            assert f["success_rate"] == pytest.approx(len(ok) / len(rs))
            assert f["accepted_53_rate"] == pytest.approx(
                sum(r["accepted_53"] for r in rs) / len(rs)
            )
            assert f["time_median_s"] == pytest.approx(pystats.median(times))
            assert f["time_p95_s"] == pytest.approx(_p(times, 95))
            assert f["time_max_s"] == pytest.approx(max(times))
            solved = [r["time_s"] for r in ok]
            assert _same(
                float("nan") if not solved else pystats.median(solved), f["solved_time_median_s"]
            )
            to_grasp = [r["time_s"] - r["phases"].get("approach", 0.0) for r in ok]
            assert _same(
                float("nan") if not ok else pystats.median(to_grasp),
                f["solved_grasp_time_median_s"],
            )
            assert _same(
                float("nan") if not ok else sum(t < 1.0 for t in to_grasp) / len(ok),
                f["solved_grasp_under_1s_rate"],
            )
            summed: dict[str, int] = {}
            for r in rs:
                for k, v in r["rejections"].items():
                    summed[k] = summed.get(k, 0) + v
            assert f["rejections"] == summed
            assert sum(f["statuses"].values()) == len(rs)
        ratio = quick["speed_ratio"]
        ours = {r["index"]: r for r in quick["methods"]["ours"]["per_problem"]}
        for i, x, g, b in zip(ratio["problems"], ratio["ratios"], ratio["grasp_ratios"],
                              ratio["lower_bound"]):  # fmt: skip
            rb = next(r for r in quick["methods"]["brute"]["per_problem"] if r["index"] == i)
            assert x == pytest.approx(rb["time_s"] / ours[i]["time_s"])
            to_grasp = ours[i]["time_s"] - ours[i]["phases"].get("approach", 0.0)
            assert g == pytest.approx(rb["time_s"] / to_grasp) and g >= x
            assert b == (not rb["success"] and rb["status"] == "max_time")


def _rec(i, obj, group, ok, acc, t, q=None, free=False, appr=None, rej=None, status=None):
    return {
        "index": i, "object": obj, "group": group, "x": 0.6, "y": 0.0, "yaw": 0.0,
        "success": ok, "accepted_53": acc,
        "status": status or ("converged" if ok else "max_time"), "reason": "",
        "time_s": t, "q_unscaled": q, "q_scaled": q, "rejections": rej or {},
        "candidates": {}, "phases": {}, "iterations": 0, "collision_free": free,
        "min_distances": {}, "approach_success": appr, "examined": None,
    }  # fmt: skip


def test_figures_of_hand_made_records():
    """Five problems, three successes (times 1, 2, 4 s; Q 0.1, 0.3, 0.2), two failures
    charged 10 s, one imprecise (5.3) acceptance: figures worked out by hand."""
    recs = [
        _rec(0, "a", "g", True, True, 1.0, 0.1, True, True, {"QT.2": 2}),
        _rec(1, "a", "g", True, True, 4.0, 0.2, False, False, {"QT.2": 1, "ik": 3}),
        _rec(2, "b", "g", False, True, 10.0, 0.5, True, None, {}, "local_minimum"),
        _rec(3, "b", "g", False, False, 10.0, None, False, None, {"ik": 1}),
        _rec(4, "b", "g", True, True, 2.0, 0.3, True, True),
    ]
    f = bench.figures(recs)
    assert f["n"] == 5
    assert f["success_rate"] == pytest.approx(0.6)
    assert f["accepted_53_rate"] == pytest.approx(0.8)
    assert f["time_median_s"] == pytest.approx(4.0)
    # sorted 1, 2, 4, 10, 10: position 3.8 -> 10
    assert f["time_p95_s"] == pytest.approx(10.0)
    assert f["solved_time_median_s"] == pytest.approx(2.0)
    # sorted 1, 2, 4: position 1.9 -> 2 + 0.9 * 2
    assert f["solved_time_p95_s"] == pytest.approx(3.8)
    assert f["solved_time_mean_s"] == pytest.approx(7.0 / 3)
    assert f["q_unscaled_median"] == pytest.approx(0.2)
    assert f["rejections"] == {"QT.2": 3, "ik": 4}
    assert f["collision_free_rate"] == pytest.approx(2 / 3)
    assert f["accepted_53_collision_free_rate"] == pytest.approx(3 / 4)
    assert f["approach_success_rate"] == pytest.approx(2 / 3)
    assert f["statuses"] == {"converged": 3, "local_minimum": 1, "max_time": 1}
    # to the grasp: no approach phases recorded here, so the successes' own times 1, 4, 2 s
    assert f["solved_grasp_time_median_s"] == pytest.approx(2.0)
    assert f["solved_grasp_under_1s_rate"] == pytest.approx(0.0)
    recs[0]["phases"] = {"approach": 0.5}  # 1 s with 0.5 s of approach: 0.5 s to the grasp
    g = bench.figures(recs)
    assert g["solved_grasp_time_median_s"] == pytest.approx(2.0)
    assert g["solved_grasp_under_1s_rate"] == pytest.approx(1 / 3)
    none = bench.figures([recs[3]])
    assert math.isnan(none["solved_time_median_s"]) and math.isnan(none["collision_free_rate"])


def test_problems_follow_the_protocol(tmp_path):
    """The thesis' four objects and every YCB scan at the five placements; without shared data
    the stand-ins, and the note says so."""
    from armhand.core.objects.catalogue import ycb_dir

    probs, note = bench.problems(shared=str(tmp_path))
    assert [p.index for p in probs] == list(range(len(probs)))
    assert "stand in" in note
    objs = list(dict.fromkeys(p.object for p in probs))
    assert objs == [*bench.THESIS_OBJECTS, *bench.STANDIN_OBJECTS]
    assert len(probs) == 8 * len(bench.POSITIONS)
    scans = sorted(ycb_dir().glob("*.ply")) if ycb_dir().is_dir() else []
    if scans:
        probs, note = bench.problems()
        assert len(probs) == (4 + len(scans)) * 5
        assert {p.object for p in probs if p.group == "ycb"} == {f"ycb:{s.stem}" for s in scans}
    spec = {s.label: s for s in bench.METHODS}
    brute = bench._runs(spec["brute"], probs)
    assert [p.object for p in brute] == list(bench.THESIS_OBJECTS)
    assert {(p.x, p.y) for p in brute} == {bench.POSITIONS[0]}
    # the point-contact ablation: every object once, at the first placement
    point = bench._runs(spec["ours (point contacts)"], probs)
    assert [p.object for p in point] == list(dict.fromkeys(p.object for p in probs))
    assert {(p.x, p.y) for p in point} == {bench.POSITIONS[0]}
    assert spec["ours (point contacts)"].point_contacts and not spec["ours"].point_contacts


def test_bench_options_are_checked(tmp_path):
    from armhand.bench import run_benchmark
    from armhand.core.errors import InputError

    with pytest.raises(InputError, match="--n"):
        run_benchmark("plan", tmp_path, quick=True, options={"n": 3})
    with pytest.raises(InputError, match="--workers"):
        bench.measure(quick=True, workers=0)


@pytest.mark.slow
def test_dask_runs_the_same_problems():
    """A 2-worker LocalCluster (by its address, as ``--scheduler ADDRESS`` passes it) and the
    process pool plan the same problems in the same order, with the same records' keys."""
    distributed = pytest.importorskip("distributed")
    specs = (bench.PlanSpec("thesis", "thesis", 1.0), bench.PlanSpec("brute", "brute", 1.0, False,
                                                                     "thesis4_first"))  # fmt: skip
    probs = [bench.Problem(0, "apple", "thesis4", 0.6, 0.0),
             bench.Problem(1, "can", "standin", 0.6, 0.0)]  # fmt: skip
    pool = bench.measure(specs=specs, probs=probs, workers=2, batch=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:  # fmt: skip
        dask = bench.measure(specs=specs, probs=probs, scheduler=cluster.scheduler_address,
                             batch=1)  # fmt: skip
    assert dask["executor"] == "dask" and pool["executor"] == "process_pool"
    for label in ("thesis", "brute"):
        a, b = pool["methods"][label]["per_problem"], dask["methods"][label]["per_problem"]
        assert [(r["index"], r["object"]) for r in a] == [(r["index"], r["object"]) for r in b]
        assert all(set(r) == set(bench.RECORD_KEYS) for r in a + b)
    assert [r["object"] for r in dask["methods"]["brute"]["per_problem"]] == ["apple"]
