"""The viewer service on real Zenoh: a Foxglove WebSocket client sees the scene and the hose."""

from __future__ import annotations

import asyncio
import os
import signal
import sys
from collections.abc import AsyncIterator, Awaitable, Callable

import numpy as np
import pytest

from services.viewer import views as v
from shared import keys
from shared.bus import ZenohBus
from shared.deployment.launcher import free_port
from shared.messages import SceneAnnouncement, SimTruth
from shared.testing import two_clip_scene
from shared.testing_foxglove import FoxgloveClient, Received

pytestmark = [pytest.mark.integration, pytest.mark.timeout(180)]

OpenBus = Callable[[], Awaitable[ZenohBus]]
CELL = "view"
WAIT_S = 60.0


@pytest.fixture
async def viewer(router_endpoint: str) -> AsyncIterator[int]:
    """The viewer process on a free port; its port. It must exit 0 on SIGTERM."""
    port = free_port()
    env = dict(os.environ)
    env.update(
        CABLEROUTE_CELL=CELL,
        CABLEROUTE_ZENOH_CONNECT=f'["{router_endpoint}"]',
        VIEWER_HOST="127.0.0.1",
        VIEWER_PORT=str(port),
    )
    env.pop("NOTIFY_SOCKET", None)
    proc = await asyncio.create_subprocess_exec(sys.executable, "-m", "services.viewer", env=env)
    try:
        yield port
    finally:
        proc.send_signal(signal.SIGTERM)
        assert await asyncio.wait_for(proc.wait(), 30) == 0


async def _until(client: FoxgloveClient, topics: set[str]) -> dict[str, Received]:
    got: dict[str, Received] = {}
    while not topics <= set(got):
        received = await client.next_message()
        got[received.topic] = received
    return got


def _truth(rng: np.random.Generator) -> SimTruth:
    return SimTruth(
        sim_time_s=2.0,
        centreline_m=rng.normal(size=(81, 3)),
        captured=(True, False),
        clip_forces_n=np.zeros((0, 3)),
    )


async def test_a_foxglove_client_receives_the_scene_and_the_hose(
    viewer: int, open_bus: OpenBus, rng: np.random.Generator
) -> None:
    bus = await open_bus()
    presence = bus.watch_alive(keys.alive(CELL, keys.VIEWER))
    async with asyncio.timeout(WAIT_S):
        await presence.wait_for({keys.alive(CELL, keys.VIEWER)})  # serving before ready
    scene = two_clip_scene()
    truth = _truth(rng)
    url = f"ws://127.0.0.1:{viewer}"
    async with FoxgloveClient(url) as client, asyncio.timeout(WAIT_S):
        await client.wait_advertised({"/scene", "/sim/hose"})
        assert client.server_info["name"] == f"cableroute {CELL}"
        await client.subscribe(["/scene", "/sim/hose"])
        scene_key = keys.topic("routing.scene").key(CELL)
        truth_key = keys.topic("sim.truth").key(CELL)
        await bus.wait_for_subscribers(scene_key, SceneAnnouncement)
        await bus.wait_for_subscribers(truth_key, SimTruth, reliable=False)
        bus.publish(scene_key, SceneAnnouncement(scene=scene, route_id="r1"))
        bus.publish(truth_key, truth, reliable=False)
        got = await _until(client, {"/scene", "/sim/hose"})
    entities = {e["id"]: e for e in got["/scene"].message["entities"]}
    (cylinder,) = entities["clip2"]["cylinders"]
    x, y, z = scene.clips[1].position_m
    assert cylinder["pose"]["position"] == {"x": x, "y": y, "z": z / 2}
    assert cylinder["size"]["x"] == 2 * scene.clips[1].radius_m
    (line,) = got["/sim/hose"].message["entities"][0]["lines"]
    points = np.array([[p["x"], p["y"], p["z"]] for p in line["points"]])
    np.testing.assert_array_equal(points, truth.centreline_m)

    # A client that comes after the scene was announced still gets it (it is sent once).
    async with FoxgloveClient(url) as late, asyncio.timeout(WAIT_S):
        await late.wait_advertised({"/scene"})
        await late.subscribe(["/scene"])
        again = await _until(late, {"/scene"})
    assert again["/scene"].message == got["/scene"].message
    assert {e["id"] for e in again["/scene"].message["entities"]} >= {"clip1", "obstacle1"}
    assert got["/scene"].message["entities"][0]["frameId"] == v.WORLD
