"""``armhand bench ik``: its figures are those of its per-target records (recomputed here with
numpy and the standard library), the quick run writes the documented keys, and the process pool
and a Dask cluster give the same success vectors for the same seed (iteration caps, generous
time budgets: no timing enters the outcome)."""

from __future__ import annotations

import json
import statistics as pystats

import numpy as np
import pytest

from armhand.ik import bench

#: deterministic settings: iteration caps bind, the time budgets never do
SPECS = (
    bench.MethodSpec("qp_fixed", "qp", {"max_restarts": 0, "time_budget_s": 120.0}),
    bench.MethodSpec("dls", "dls", {"max_restarts": 0, "max_iterations": 200,
                                    "time_budget_s": 120.0}),
)  # fmt: skip


@pytest.fixture(scope="module")
def small():
    return bench.measure(2, specs=SPECS, hands=3, workers=2, batch=2)


def _p95(x):
    """Linear-interpolation percentile, by hand."""
    s = sorted(x)
    pos = 0.95 * (len(s) - 1)
    lo = int(np.floor(pos))
    hi = min(lo + 1, len(s) - 1)
    return s[lo] + (pos - lo) * (s[hi] - s[lo])


def test_figures_are_those_of_the_records(small):
    assert small["n_targets"] == 6 and set(small["methods"]) == {"qp_fixed", "dls"}
    for m in small["methods"].values():
        t = m["per_target"]
        ok = t["success"]
        times = t["time_s"]
        its = t["iterations"]
        assert m["n"] == len(ok) == 6
        assert m["success_rate"] == pytest.approx(sum(ok) / len(ok))
        assert m["time_mean_s"] == pytest.approx(pystats.fmean(times))
        assert m["time_median_s"] == pytest.approx(pystats.median(times))
        assert m["time_p95_s"] == pytest.approx(_p95(times))
        assert m["time_max_s"] == pytest.approx(max(times))
        assert m["iterations_mean"] == pytest.approx(pystats.fmean(its))
        solved = [x for x, s in zip(times, ok) if s]
        if solved:
            assert m["solved_time_mean_s"] == pytest.approx(pystats.fmean(solved))
        counts = {s: t["status"].count(s) for s in set(t["status"])}
        assert m["statuses"] == counts
        assert sum(m["statuses"].values()) == 6
        hands = [sum(ok[2 * h : 2 * h + 2]) / 2 for h in range(3)]
        assert m["hand_success_rates"] == pytest.approx(hands)
        assert all(e >= 0 for e in t["position_error_m"])
        # success is the tolerance test on the reported errors
        for s, pe, ne in zip(ok, t["position_error_m"], t["normal_error_rad"]):
            if s:
                assert pe <= 0.005 and ne <= np.radians(3.0)


def test_targets_follow_the_protocol():
    """Hand-major rows: the hand part is shared within a group, arms differ and lie within the
    limits, and a smaller run's targets are a prefix of a larger one's per hand."""
    import robots

    robot = robots.load("kuka_barrett")
    Q2 = bench.table42_configurations(robot, 2, hands=3)
    Q3 = bench.table42_configurations(robot, 3, hands=3)
    for h in range(3):
        np.testing.assert_array_equal(Q2[2 * h : 2 * h + 2], Q3[3 * h : 3 * h + 2])
        assert np.all(Q3[3 * h : 3 * h + 3, 7:] == Q3[3 * h, 7:])
    assert all(robot.within_limits(q) for q in Q3)
    assert len({tuple(q[:7]) for q in Q3}) == 9


@pytest.mark.slow
def test_quick_run_writes_the_documented_keys(tmp_path):
    from armhand.bench import run_benchmark

    run_benchmark("ik", tmp_path, quick=True, options={"workers": 2})
    data = json.loads((tmp_path / "ik.json").read_text())
    assert set(data) == set(bench.JSON_KEYS) | {"_meta"}
    assert data["n_targets"] == bench.HANDS * bench.QUICK_ARMS
    expected = {s.label for s in bench.METHODS} - set(data["skipped"])
    assert set(data["methods"]) == expected
    for m in data["methods"].values():
        assert set(m) == set(bench.METHOD_KEYS)
        assert set(m["per_target"]) == set(bench.TARGET_KEYS)
    text = bench.render(data)
    assert all(f"| {label} |" in text for label in expected)
    tp = data["throughput"]  # the batch API on the same targets, 1 and 2 processes, and pink
    assert tp["same_answers"] is True
    assert [(r["solver"], r["processes"]) for r in tp["rows"]][:2] == [("qp", 1), ("qp", 2)]
    for r in tp["rows"]:
        assert set(r) == set(bench.THROUGHPUT_KEYS) and r["n"] == data["n_targets"]
        assert r["per_process"] == pytest.approx(r["n"] / r["wall_s"] / r["processes"])
    assert "| qp | 2 |" in text


def test_help_states_the_default_size():
    from tests.test_cli import LEAVES

    text = " ".join(LEAVES[("bench",)].format_help().split())
    assert f"(default: {bench.ARMS}, --quick {bench.QUICK_ARMS};" in text


def test_bench_options_are_checked(tmp_path):
    from armhand.bench import run_benchmark
    from armhand.core.errors import InputError

    with pytest.raises(InputError, match="--scheduler"):
        run_benchmark("robots", tmp_path, quick=True, options={"scheduler": "tcp://x:1"})
    with pytest.raises(InputError, match="--workers"):
        bench.measure(1, specs=SPECS[:1], hands=1, workers=0)


@pytest.mark.slow
def test_pool_and_dask_give_the_same_successes(small):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:  # fmt: skip
        # the address, as `armhand bench ik --scheduler ADDRESS` passes it
        dask = bench.measure(2, specs=SPECS, hands=3, scheduler=cluster.scheduler_address,
                             batch=2)  # fmt: skip
    assert dask["executor"] == "dask"
    for label in ("qp_fixed", "dls"):
        a, b = small["methods"][label]["per_target"], dask["methods"][label]["per_target"]
        assert a["success"] == b["success"]
        assert a["iterations"] == b["iterations"]
        assert a["status"] == b["status"]
