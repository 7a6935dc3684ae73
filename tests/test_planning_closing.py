"""Tests of planning/closing.py: the fingers closed on the true surface, checked against the
closed form of the built-in box (a pad's gap is its centre's distance to the face plane less
the pad radius).

The grasp is our planner's on the built-in box at (0.6, 0) (thumb on the +y face, fingers 2 and
3 on the -y face, as in tests/test_planning_verdict.py); moving the box by ``d`` along y opens
a gap of ``d`` at one side and presses the other side ``d`` deep.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from armhand.ik.contact import PAD_CONE, PadContact
from planning.closing import TRAVEL_M, close_fingers
from planning.verdict import judge_grasp


def _closed_form_gaps(kb: Any, q: np.ndarray, box: Any, radii: np.ndarray) -> np.ndarray:
    """Each pad's gap to the box's face it pushes (thumb +y, fingers -y), by the closed form."""
    fk = kb.forward_kinematics(q)
    c = fk.positions - radii[:, None] * fk.normals
    y0 = box.centroid[1]
    face = np.array([y0 + box.b, y0 - box.b, y0 - box.b])
    return np.abs(c[:, 1] - face) - radii


@pytest.mark.parametrize("d", [0.003, -0.002])
def test_closing_touches_the_moved_box(kb: Any, box_grasp: Any, d: float) -> None:
    box, q = box_grasp
    radii = np.asarray(PadContact.of(kb, PAD_CONE).radii)
    moved = box.translated([0.0, d, 0.0])
    before = _closed_form_gaps(kb, q, moved, radii)
    assert np.all(np.abs(before) > 0.0015)  # a gap on one side, pressed in on the other
    cl = close_fingers(kb, q, moved, radii)
    assert cl.status == ("touched",) * 3 and all(cl.touched)
    after = _closed_form_gaps(kb, cl.q, moved, radii)
    np.testing.assert_allclose(after, 0.0, atol=2e-4)
    # a pad with a gap closed (travel > 0), a pressed one opened, by about the gap
    assert np.all(np.sign(cl.travel_m) == np.sign(before))
    np.testing.assert_allclose(np.abs(cl.travel_m), np.abs(before), atol=0.0015)
    np.testing.assert_array_equal(cl.q[:7], q[:7])  # the arm held still
    np.testing.assert_array_equal(cl.q[9], q[9])  # the Barrett's shared spread too
    assert judge_grasp(kb, cl.q, moved, pad_cone=PAD_CONE).success


def test_a_finger_with_nothing_in_reach_misses(kb: Any, box_grasp: Any) -> None:
    box, q = box_grasp
    radii = np.asarray(PadContact.of(kb, PAD_CONE).radii)
    far = box.translated([0.0, 0.0, 0.5])  # lifted away from the hand
    cl = close_fingers(kb, q, far, radii)
    assert cl.status == ("missed",) * 3 and not any(cl.touched)
    np.testing.assert_array_equal(cl.q, q)
    assert TRAVEL_M > 0


def test_closing_angles_follow_the_closed_form_on_a_small_ball(kb: Any, box_grasp: Any) -> None:
    """A ball of radius ``R`` whose centre lies ``b`` off the thumb's push axis: a pad centre
    ``L`` along that axis from the closest approach meets the ball at the angle
    ``asin(b / sqrt(L^2 + b^2))`` to its axis (the nearest point's normal points at the
    centre), so moving the pad ``d`` along the axis changes ``L`` by ``-d``."""
    from armhand.core.objects.shapes import Sphere
    from planning.search import CLOSING_DEPTH_M, closing_angles

    _, q = box_grasp
    radius = np.asarray(PadContact.of(kb, PAD_CONE).radii)[0]
    fk = kb.forward_kinematics(q)
    n = fk.normals[0]
    c = fk.positions[0] - radius * n
    u = np.cross(n, [0.0, 0.0, 1.0])
    u /= np.linalg.norm(u)
    R, theta = 0.012, np.deg2rad(32.0)  # touching: |o - c| = R + radius, at 32 deg
    b, L = (R + radius) * np.sin(theta), (R + radius) * np.cos(theta)
    ball = Sphere(R).translated(c + L * n + b * u)
    angles, limits = closing_angles(kb, q, ball, PAD_CONE)
    for row, d in enumerate((-CLOSING_DEPTH_M, CLOSING_DEPTH_M)):
        assert angles[row, 0] == pytest.approx(np.arcsin(b / np.hypot(L - d, b)), abs=1e-6)
    assert limits[0, 0] == pytest.approx(PAD_CONE + np.deg2rad(5.0))
    # 32 deg passes the verdict's 35 deg where planned; 3 mm nearer the ball it does not
    assert angles[0, 0] < limits[0, 0] < angles[1, 0]


def test_adjacent_fingers_closer_than_the_floor_are_refused() -> None:
    from types import SimpleNamespace

    from armhand.ik.contact import PadContact
    from planning.search import SPACING_FLOOR, too_close

    sc: Any = SimpleNamespace(spacing=0.05, pads=None)  # point contacts: the contacts' gaps
    floor = SPACING_FLOOR * 0.05
    thumb = [0.0, 0.0, 0.0]
    up = np.tile([0.0, 0.0, 1.0], (3, 1))
    assert too_close(sc, np.array([thumb, [0.1, 0, 0], [0.1, floor * 0.99, 0]]), up)
    assert not too_close(sc, np.array([thumb, [0.1, 0, 0], [0.1, floor * 1.01, 0]]), up)
    # four fingers: only adjacent non-thumb pairs count (the thumb may lie anywhere)
    four = np.array([[0.1, 0.0, 0.0], [0.1, 0.0, 0.0], [0.1, 0.04, 0], [0.1, 0.08, 0]])
    assert not too_close(sc, four, np.tile([0.0, 0.0, 1.0], (4, 1)))
    assert not too_close(sc, np.array([thumb, [0.1, 0, 0]]), up[:2])  # one finger: nothing
    # pads: the gap between the pad centres p - r n; on a ball of radius R they are (R - r) / R
    # of the contacts' gap (R 40 mm, r 12 mm: contacts 1.2 floors apart, pads 0.84)
    R, r = 0.04, 0.012
    sc.pads = PadContact(np.full(3, r), 0.5)
    half = np.arcsin(1.2 * floor / 2 / R)
    n = np.array([[-1.0, 0, 0], [np.cos(half), -np.sin(half), 0], [np.cos(half), np.sin(half), 0]])
    P = R * n
    assert np.linalg.norm(P[2] - P[1]) == pytest.approx(1.2 * floor)
    assert too_close(sc, P, n)
    sc.pads = None
    assert not too_close(sc, P, n)
