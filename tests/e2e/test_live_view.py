"""`route --view`: a Foxglove client connected to the live view during a route of the cell."""

from __future__ import annotations

import asyncio
import contextlib
from pathlib import Path

import numpy as np
import pytest

from services.commands.live_view import view_url, with_view
from services.commands.packaged import default_graph
from services.commands.route import route_once
from shared.bus import ZenohBus
from shared.deployment.launcher import Launcher, free_port
from shared.gripper import GripperGeometry
from shared.scene import load_scene
from shared.testing_foxglove import FoxgloveClient, Received

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
WANTED = {"/scene", "/sim/hose", "/tf", "/gripper"}
READY_TIMEOUT_S = 120.0  # a service's start on a loaded 2-core machine: sim_cell took 30 s


@pytest.mark.timeout(420)
async def test_a_foxglove_client_sees_the_scene_and_the_hose_during_a_route(
    tmp_path: Path,
) -> None:
    scene = load_scene(REPO / "deploy" / "scenarios" / "default.yaml")
    port = free_port()
    graph, env = with_view(default_graph(), {"RECORDER_OUTPUT_DIR": str(tmp_path)}, port)
    seen: dict[str, list[Received]] = {}
    all_seen = asyncio.Event()
    subscribed = asyncio.Event()
    watching: list[asyncio.Task[None]] = []

    async def watch(client: FoxgloveClient) -> None:
        async with client:
            await client.wait_advertised(WANTED)
            await client.subscribe(sorted(WANTED))
            subscribed.set()
            while True:
                received = await client.next_message()
                seen.setdefault(received.topic, []).append(received)
                if set(seen) >= WANTED and _hose_after_scene(seen):
                    all_seen.set()

    async def on_up(launcher: Launcher, bus: ZenohBus) -> None:
        watching.append(asyncio.create_task(watch(FoxgloveClient(view_url(port)))))
        await asyncio.wait_for(subscribed.wait(), 30)  # subscribed before the route starts

    route = asyncio.create_task(
        route_once(
            scene,
            "field",
            timeout_s=300,
            cell="e2e-view",
            env=env,
            graph=graph,
            on_up=on_up,
            ready_timeout_s=READY_TIMEOUT_S,
        )
    )
    saw = asyncio.create_task(all_seen.wait())
    done, _ = await asyncio.wait({route, saw}, return_when=asyncio.FIRST_COMPLETED)
    saw.cancel()
    if route in done:
        await _cancel(watching)
        route.result()  # raises why the route could not run
        pytest.fail("the route ended before the client saw the scene and the hose")
    await _cancel(watching)  # before the cell goes down and the server closes the connection
    route.cancel()  # seen during the route; the rest of it is the route tests' business
    with contextlib.suppress(asyncio.CancelledError):
        await route  # the cell is down once this returns: route_once stops every service
    (update,) = seen["/scene"][:1]
    ids = {e["id"] for e in update.message["entities"]}
    assert ids >= {f"clip{i + 1}" for i in range(len(scene.clips))}
    hose = seen["/sim/hose"][-1].message["entities"][0]["lines"][0]
    points = np.array([[p["x"], p["y"], p["z"]] for p in hose["points"]])
    assert hose["thickness"] == scene.cable.outer_diameter_m  # drawn after the scene came
    first_clip = np.asarray(scene.clips[0].position_m)
    assert np.linalg.norm(points - first_clip, axis=1).min() < scene.clips[0].radius_m
    gripper = seen["/gripper"][-1].message["entities"][0]
    g = GripperGeometry()  # the simulated cell's: pads, fingers and every block above them
    bodies = len(g.blocks) + 4
    assert (gripper["frameId"], len(gripper["cubes"]) + len(gripper["cylinders"])) == (
        "tcp",
        bodies,
    )


async def _cancel(tasks: list[asyncio.Task[None]]) -> None:
    for task in tasks:
        task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await task


def _hose_after_scene(seen: dict[str, list[Received]]) -> bool:
    scene_ns = seen["/scene"][0].log_time_ns
    return any(r.log_time_ns > scene_ns for r in seen["/sim/hose"])
