"""Streaming a solve to a scene (issue 11: ``Scene(live=True)`` can stream a solve): the
solve_ik callback, checked offline on the scene's own record and live on what a meshcat
server hands a newly connected viewer (a websocket client, no browser)."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from armhand.ik.evaluate import fk_targets
from armhand.ik.solve import solve_ik
from armhand.viewer import Scene


@pytest.fixture(scope="module")
def kuka():
    return robots.load("kuka_barrett")


def _placements(robot, q):
    """World poses of the visual geometry at ``q`` by Pinocchio on fresh data (reference)."""
    import pinocchio as pin

    data, gdata = robot.model.createData(), pin.GeometryData(robot.visual_model)
    pin.forwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, robot.visual_model, gdata)
    names = [f"{k:03d}_{o.name}" for k, o in enumerate(robot.visual_model.geometryObjects)]
    return dict(zip(names, (M.homogeneous for M in gdata.oMg)))


def _streamed_solve(robot, scene):
    """A solve with ``scene`` as its callback; returns (result, every q the scene sent, the
    phases seen, how many times the solver called back)."""
    sent, phases, calls = [], [], [0]

    def callback(c, phase):
        calls[0] += 1
        before = scene.streamed
        scene(c, phase)
        if scene.streamed > before:
            sent.append(np.array(c.physical_q))
            phases.append(phase)

    target = fk_targets(robot, 1, 3)[0]
    return solve_ik(robot, target, callback=callback), sent, phases, calls[0]


def test_a_solve_streams_its_configurations_to_the_scene(kuka):
    scene = Scene(stream_interval_s=0.0)  # every call a frame
    scene.add_robot("robot", kuka.model, kuka.visual_model, kuka.q_home)
    result, sent, phases, calls = _streamed_solve(kuka, scene)
    assert result.success
    assert len(sent) == calls >= result.iterations  # one per iteration, plus each phase's start
    assert phases[0] == "thumb_first" and phases[-1] == "closed_chain"
    np.testing.assert_allclose(sent[-1], result.q, atol=1e-12)  # the solve's last state
    import umsgpack

    record = {
        umsgpack.unpackb(c)["path"]: umsgpack.unpackb(c)
        for c in scene._window.commands()
        if umsgpack.unpackb(c)["type"] == "set_transform"
    }
    for name, M in _placements(kuka, sent[-1]).items():
        got = np.array(record[f"/meshcat/robot/{name}"]["matrix"]).reshape(4, 4).T
        np.testing.assert_allclose(got, M, atol=1e-6)  # meshcat sends float32


def test_the_stream_is_throttled_within_a_phase(kuka):
    scene = Scene(stream_interval_s=3600.0)
    scene.add_robot("robot", kuka.model, kuka.visual_model, kuka.q_home)
    _, sent, phases, calls = _streamed_solve(kuka, scene)
    assert calls > 2
    assert phases == ["thumb_first", "closed_chain"]  # each phase's first frame only


def _received(url: str, timeout: float = 2.0) -> dict[str, dict]:
    """What the server at ``url`` sends a newly connected viewer: path -> last set_transform."""
    import umsgpack
    from tornado import ioloop, websocket

    ws_url = "ws://" + url.split("://", 1)[1].split("/", 1)[0] + "/"
    out: dict[str, dict] = {}

    async def read() -> None:
        conn = await websocket.websocket_connect(ws_url)
        while True:
            try:
                import asyncio

                msg = await asyncio.wait_for(conn.read_message(), timeout=timeout)
            except Exception:  # noqa: BLE001 - no more messages: the scene is sent
                break
            if msg is None:
                break
            cmd = umsgpack.unpackb(msg)
            if cmd.get("type") == "set_transform":
                out[cmd["path"]] = cmd
        conn.close()

    ioloop.IOLoop.current().run_sync(read, timeout=30)
    return out


def test_a_live_scene_streams_the_solve_to_the_meshcat_server(kuka):
    try:
        scene = Scene(live=True, stream_interval_s=0.0)
    except Exception as exc:  # noqa: BLE001 - no server possible in this sandbox
        pytest.skip(f"a meshcat server cannot start here: {exc}")
    try:
        scene.add_robot("robot", kuka.model, kuka.visual_model, kuka.q_home)
        home = _placements(kuka, kuka.q_home)
        result, sent, _, _ = _streamed_solve(kuka, scene)
        assert result.success and len(sent) > 2
        try:
            got = _received(scene.url or "")
        except Exception as exc:  # noqa: BLE001
            pytest.skip(f"cannot connect to the meshcat server: {exc}")
        moved = 0
        for name, M in _placements(kuka, sent[-1]).items():
            T = np.array(got[f"/meshcat/robot/{name}"]["matrix"]).reshape(4, 4).T
            np.testing.assert_allclose(T, M, atol=1e-6)  # the server holds the last frame
            moved += not np.allclose(M, home[name], atol=1e-6)
        assert moved > 0  # and it is not the home pose it was first given
    finally:
        scene.close()
