"""robots/pad_cone.py against closed forms: a box's support function is its farthest corner's,
a capsule's its farther end's plus the radius, and the Allegro thumb's free cone about its
palmar axis solves ``hx cos t + sqrt(hy^2 + L^2) sin t = r + allowance`` (the box's corner on
the far edge of its base face, ``L`` behind the pad centre)."""

from __future__ import annotations

import functools
import itertools
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from armhand.core.errors import InputError
from robots.pad_cone import free_pad_cone, pad_body, pad_protrusion


@pytest.fixture(scope="module")
def pa() -> Any:
    return _load("panda_allegro")


@functools.cache
def _load(name: str) -> Any:
    import robots

    return robots.load(name)


def _tip_from_joint(robot: Any, finger: int) -> Any:
    f = robot.fingers[finger]
    return robot.model.frames[robot.model.getFrameId(f.tip_frame)]


def _geometries(robot: Any, finger: int) -> list[Any]:
    frame = _tip_from_joint(robot, finger)
    return [g for g in robot.collision_model.geometryObjects
            if g.parentJoint == frame.parentJoint]  # fmt: skip


def _closed_form(robot: Any, finger: int, u: np.ndarray) -> float:
    """Support of each non-pad geometry along ``u`` (corners of a box, ends of a capsule plus
    its radius) less the pad plane's offset, everything moved into the tip frame."""
    to_tip = _tip_from_joint(robot, finger).placement.inverse()
    worst, offset = -np.inf, None
    for g in _geometries(robot, finger):
        M = to_tip.act(g.placement)
        kind = type(g.geometry).__name__
        if g.name in robot.fingertip_geometries:
            offset = float(u @ M.translation) + g.geometry.radius
            continue
        if kind == "Box":
            h = np.asarray(g.geometry.halfSide)
            local = np.array(list(itertools.product(*[(-v, v) for v in h])))
            s = float(np.max((local @ M.rotation.T + M.translation) @ u))
        elif kind == "Capsule":
            ends = np.array([[0, 0, -g.geometry.halfLength], [0, 0, g.geometry.halfLength]])
            s = float(np.max((ends @ M.rotation.T + M.translation) @ u)) + g.geometry.radius
        else:
            pytest.skip(f"no closed form for a {kind}")
        worst = max(worst, s)
    assert offset is not None
    return worst - offset


@settings(max_examples=60, deadline=None)
@given(
    which=st.sampled_from(
        [("panda_allegro", f) for f in range(4)] + [("kuka_barrett", f) for f in range(3)]
    ),
    v=st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda t: np.linalg.norm(t) > 0.1),
)
def test_the_protrusion_is_the_farthest_corner_or_capsule_end(which: Any, v: Any) -> None:
    """The Allegro's distal boxes (corners) and the Barrett's distal capsules (ends + radius)."""
    robot = _load(which[0])
    u = np.asarray(v) / np.linalg.norm(v)
    got = pad_protrusion(robot, which[1], u)
    assert got == pytest.approx(_closed_form(robot, which[1], u), abs=1e-7)


def test_the_free_cone_solves_the_thumbs_corner_equation(pa: Any) -> None:
    """About the palmar axis (+x of the tip frame) with the box's long axis along z."""
    from robots import panda_allegro
    from robots.composed import compose

    palmar = compose(panda_allegro.spec(pad_tilt=0.0, pad_cone=None))
    body = pad_body(palmar, 0)
    np.testing.assert_allclose(body.axis, [1.0, 0.0, 0.0])
    box = next(g for g in _geometries(palmar, 0) if type(g.geometry).__name__ == "Box")
    hx, hy, hz = np.asarray(box.geometry.halfSide)
    pad = next(g for g in _geometries(palmar, 0) if g.name in palmar.fingertip_geometries)
    # how far the box's base face lies behind the pad centre along the finger (joint frame)
    far = float(pad.placement.translation[2] - (box.placement.translation[2] - hz))
    allowance = 0.0008
    t = brentq(lambda a: hx * np.cos(a) + np.hypot(hy, far) * np.sin(a) - body.radius - allowance,
               0.0, 0.5)  # fmt: skip
    step = 0.25
    cone = free_pad_cone(palmar, allowance, step_deg=step)
    # the rings sample the azimuth every 5 deg: the sampled cone is at most a little wider
    assert np.degrees(t) - step - 1e-9 <= np.degrees(cone) <= np.degrees(t) + 0.5


def test_the_allegros_pad_cone_is_free_of_its_distal_links(pa: Any) -> None:
    """The cone the planner uses about the tilted pad axes keeps every distal box within the
    IK's bound on a fingertip link's body (its contact rows' ``-CONTACT_D_MIN - margin``),
    checked by the box's corners on a finer ring than free_pad_cone's."""
    from armhand.ik.limits import CONTACT_D_MIN, CONTACT_MARGIN

    allowance = -CONTACT_D_MIN - CONTACT_MARGIN
    assert pa.pad_cone is not None and pa.pad_cone >= np.radians(20.0)
    assert free_pad_cone(pa, allowance) >= pa.pad_cone
    for finger in range(4):
        a = np.asarray(pa.fingers[finger].normal_axis)
        e1 = np.cross(a, [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(a, e1)
        for az in np.linspace(0.0, 2 * np.pi, 360, endpoint=False):
            u = np.cos(pa.pad_cone) * a + np.sin(pa.pad_cone) * (np.cos(az) * e1 + np.sin(az) * e2)
            assert _closed_form(pa, finger, u) <= allowance + 2e-5


def test_bad_input_names_the_field(pa: Any) -> None:
    with pytest.raises(InputError, match="direction"):
        pad_protrusion(pa, 0, [0.0, 0.0, 0.0])
    with pytest.raises(InputError, match="finger"):
        pad_body(pa, 7)
    with pytest.raises(InputError, match="allowance"):
        free_pad_cone(pa, -1.0)
