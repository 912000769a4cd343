"""The shape estimator and the field planner answer requests over real Zenoh."""

from __future__ import annotations

import asyncio
import os
import signal
import sys
from collections.abc import AsyncIterator, Awaitable, Callable
from pathlib import Path

import numpy as np
import pytest

from shared import keys
from shared.bus import ZenohBus
from shared.errors import RequestError
from shared.gripper import GripperGeometry
from shared.messages import (
    CableShape,
    ErrorCode,
    LocalShapeEstimate,
    PlanRequest,
    PlanResult,
    Pose,
    ShapeRequest,
)
from shared.scene import load_scene

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]
CELL = "svc"
OpenBus = Callable[[], Awaitable[ZenohBus]]


@pytest.fixture
async def services(router_endpoint: str) -> AsyncIterator[None]:
    env = dict(os.environ)
    env.update(CABLEROUTE_CELL=CELL, CABLEROUTE_ZENOH_CONNECT=f'["{router_endpoint}"]')
    env.pop("NOTIFY_SOCKET", None)
    procs = [
        await asyncio.create_subprocess_exec(sys.executable, "-m", f"services.{name}", env=env)
        for name in ("shape_estimator", "field_planner")
    ]
    yield
    for p in procs:
        p.send_signal(signal.SIGTERM)
    codes = [await asyncio.wait_for(p.wait(), 20) for p in procs]
    assert codes == [0, 0]


async def test_shape_then_plan_over_zenoh(services: None, open_bus: OpenBus) -> None:
    bus = await open_bus()
    presence = bus.watch_alive(keys.alive_all(CELL))
    await asyncio.wait_for(
        presence.wait_for({keys.alive(CELL, "shape_estimator"), keys.alive(CELL, "field_planner")}),
        60,
    )
    scene = load_scene(REPO / "deploy" / "scenarios" / "default.yaml")
    ends = (0, len(scene.clips) - 1)
    shape = await bus.request(
        keys.query("shape.request").key(CELL),
        ShapeRequest(request_id=1, scene=scene, clipped=ends),
        CableShape,
        timeout_s=30,
    )
    assert shape.request_id == 1
    assert shape.nodes_m.shape == (scene.planner.shape.n_links + 1, 3)
    assert np.all(np.isfinite(shape.nodes_m))
    # The cable passes through both end clips.
    for i in ends:
        d = np.linalg.norm(shape.nodes_m - np.asarray(scene.clips[i].position_m), axis=1)
        assert d.min() < scene.cable.length_m / scene.planner.shape.n_links

    # A TCP far beyond what the cable can reach is refused with a reason.
    far = Pose.of([2.0, 2.0, 1.0], [1.0, 0.0, 0.0, 0.0])
    with pytest.raises(RequestError) as info:
        await bus.request(
            keys.query("shape.request").key(CELL),
            ShapeRequest(request_id=2, scene=scene, clipped=ends, tcp=far, tcp_arc_m=0.05),
            CableShape,
            timeout_s=30,
        )
    assert info.value.code is ErrorCode.IMPOSSIBLE
    assert "mm" in info.value.detail

    c1 = scene.clips[0]
    start = np.asarray(c1.position_m) + 0.06 * np.asarray(c1.axis)
    plan = await bus.request(
        keys.query("plan.request").key(CELL),
        PlanRequest(
            request_id=3,
            scene=scene,
            tcp=Pose.of(start, [1.0, 0.0, 0.0, 0.0]),
            lookahead_m=0.05,
            local=LocalShapeEstimate(alpha_rad=0.0, q_m=0.0, gamma_rad=0.0),
            shape_nodes_m=shape.nodes_m,
            field=scene.planner.field,
            gripper=GripperGeometry(),
        ),
        PlanResult,
        timeout_s=30,
    )
    assert plan.request_id == 3
    assert plan.outcome in ("reached", "no_progress", "max_steps")
    assert len(plan.goal_positions_m) >= 1
    assert np.linalg.norm(plan.target_m[:2] - start[:2]) > 0.02
