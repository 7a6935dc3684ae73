"""solve_ik_batch and ``armhand ik --workers``: a pool returns one process's results, bit for
bit, in the targets' order (issue 23 item 3)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import robots
from armhand.core.errors import InputError
from armhand.ik import solve_ik, solve_ik_batch
from armhand.ik.batch import chunks
from armhand.ik.evaluate import fk_targets
from robots.environment import Environment


@pytest.fixture(scope="module")
def kb():
    return robots.load("kuka_barrett")


def test_chunks_cover_every_item_once_in_order() -> None:
    for n in (1, 5, 17, 40):
        for w in (1, 2, 3, 8):
            parts = chunks(n, w)
            assert [i for r in parts for i in r] == list(range(n))
            assert all(len(r) >= 1 for r in parts)


def test_a_pool_gives_the_results_of_one_process_bit_for_bit(kb) -> None:
    targets = fk_targets(kb, 6, 2024)
    opts = {"environment": Environment(), "max_restarts": 2, "seed": 3}
    alone = [solve_ik(kb, t, **opts) for t in targets]
    ticks: list[int] = []
    pooled = solve_ik_batch(kb, targets, workers=2, tick=ticks.append, **opts)
    assert sum(ticks) == len(targets)
    assert [r.status for r in pooled] == [r.status for r in alone]
    for a, b in zip(alone, pooled):
        np.testing.assert_array_equal(a.q, b.q)
        assert a.iterations == b.iterations and a.restarts == b.restarts
    assert sum(r.success for r in alone) >= 3  # the comparison covers solved targets


def test_bad_batches_are_refused_naming_the_field(kb) -> None:
    t = fk_targets(kb, 2, 1)
    with pytest.raises(InputError, match="workers"):
        solve_ik_batch(kb, t, workers=0)
    with pytest.raises(InputError, match="callback"):
        solve_ik_batch(kb, t, workers=2, callback=lambda c, phase: None)


def test_the_command_line_solves_on_workers(capsys) -> None:
    from armhand.cli import main

    args = ["ik", "--targets", "kuka_barrett_targets", "--json"]
    assert main(args) == 0
    one = json.loads(capsys.readouterr().out)
    assert main([*args, "--workers", "2"]) == 0
    two = json.loads(capsys.readouterr().out)
    for a, b in zip(one["results"], two["results"]):
        assert a["q"] == b["q"] and a["status"] == b["status"]
