"""The hand's opposition widths (armhand.ik.aperture): the reported extremes re-checked by forward
kinematics with the formula written out here, and no seeded random hand configuration within
the cone holds a narrower or wider object."""

from __future__ import annotations

import json

import numpy as np
import pytest

import robots
from armhand.cli import main
from armhand.core.errors import InputError
from armhand.ik.aperture import opposition_widths
from armhand.ik.contact import PAD_CONE


@pytest.fixture(scope="module")
def kuka():  # type: ignore[no-untyped-def]
    return robots.load("kuka_barrett")


@pytest.fixture(scope="module")
def widths(kuka):  # type: ignore[no-untyped-def]
    return opposition_widths(kuka, PAD_CONE, starts=6, seed=0)


def _width(robot, q, i, j, cone):  # type: ignore[no-untyped-def]
    """w = |c_j - c_i| - r_i - r_j with c = p - r n, and the two cone margins."""
    fk = robot.forward_kinematics(q)
    r = np.array([f.pad_radius for f in robot.fingers])
    c = fk.positions - r[:, None] * fk.normals
    v = c[j] - c[i]
    d = v / np.linalg.norm(v)
    return (np.linalg.norm(v) - r[i] - r[j], fk.normals[i] @ d - np.cos(cone),
            -fk.normals[j] @ d - np.cos(cone))  # fmt: skip


def test_the_extremes_hold_up_to_forward_kinematics(kuka, widths):  # type: ignore[no-untyped-def]
    names = [f.name for f in kuka.fingers]
    assert [p.fingers for p in widths] == [(names[0], names[1]), (names[0], names[2]),
                                           (names[1], names[2])]  # fmt: skip
    for p in widths:
        i, j = names.index(p.fingers[0]), names.index(p.fingers[1])
        assert 0.0 < p.min_m < p.max_m
        for q, w in ((p.q_min, p.min_m), (p.q_max, p.max_m)):
            assert np.all(q >= kuka.lower - 1e-12) and np.all(q <= kuka.upper + 1e-12)
            np.testing.assert_array_equal(q[:7], kuka.q_home[:7])  # the arm stays home
            w_fk, m_i, m_j = _width(kuka, q, i, j, PAD_CONE)
            assert w_fk == pytest.approx(w, abs=1e-9)
            assert min(m_i, m_j) >= -1e-6


def test_no_sampled_configuration_beats_the_extremes(kuka, widths):  # type: ignore[no-untyped-def]
    """4000 seeded configurations of the hand: those with both pads in the cone hold widths
    within the reported [min, max]."""
    names = [f.name for f in kuka.fingers]
    rng = np.random.default_rng(1)
    cols = list(range(7, kuka.model.nq))
    seen = {p.fingers: [] for p in widths}
    for _ in range(4000):
        q = kuka.q_home.copy()
        q[cols] = rng.uniform(kuka.lower[cols], kuka.upper[cols])
        for p in widths:
            i, j = names.index(p.fingers[0]), names.index(p.fingers[1])
            w, m_i, m_j = _width(kuka, q, i, j, PAD_CONE)
            if min(m_i, m_j) >= 0.0:
                seen[p.fingers].append(w)
    for p in widths:
        ws = np.array(seen[p.fingers])
        assert ws.size > 0, p.fingers
        assert ws.min() >= p.min_m - 1e-9 and ws.max() <= p.max_m + 1e-9, p.fingers


def test_the_extremes_stay_inside_a_wider_cone(kuka, widths):  # type: ignore[no-untyped-def]
    """A configuration inside the 30-degree cone is inside the 45-degree one, and the wider
    cone's search returns widths that hold up to forward kinematics in its own cone."""
    cone = np.radians(45.0)
    wide = opposition_widths(kuka, cone, starts=4, seed=0)
    names = [f.name for f in kuka.fingers]
    for a, b in zip(widths, wide):
        i, j = names.index(a.fingers[0]), names.index(a.fingers[1])
        assert min(_width(kuka, a.q_min, i, j, cone)[1:]) >= -1e-6
        for q, w, ok in ((b.q_min, b.min_m, b.converged[0]), (b.q_max, b.max_m, b.converged[1])):
            if not ok:
                assert np.isnan(w)
                continue
            w_fk, m_i, m_j = _width(kuka, q, i, j, cone)
            assert w_fk == pytest.approx(w, abs=1e-9) and w >= -1e-6
            assert min(m_i, m_j) >= -1e-6


def test_bad_input_names_the_field(kuka):  # type: ignore[no-untyped-def]
    with pytest.raises(InputError, match="cone"):
        opposition_widths(kuka, np.radians(95.0))
    with pytest.raises(InputError, match="starts"):
        opposition_widths(kuka, PAD_CONE, starts=0)


def test_the_command_prints_the_pairs(capsys):  # type: ignore[no-untyped-def]
    assert main(["aperture", "--starts", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["robot"] == "kuka_barrett" and out["pad_cone_rad"] == pytest.approx(PAD_CONE)
    assert len(out["pairs"]) == 3
    for p in out["pairs"]:
        assert set(p) == {"fingers", "min_m", "max_m", "q_min", "q_max", "starts", "converged"}
        assert p["min_m"] is None or p["min_m"] < p["max_m"]
    assert main(["aperture", "--starts", "1"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 3 and lines[0].startswith("thumb-finger2: ")


@pytest.mark.parametrize("argv, field", [(["--pad-cone", "95"], "--pad-cone"),
                                         (["--starts", "0"], "--starts"),
                                         (["--robot", "nope"], "robot")])  # fmt: skip
def test_bad_options_are_one_line(argv, field, capsys):  # type: ignore[no-untyped-def]
    assert main(["aperture", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith(f"armhand: error: {field}"), err
