"""Robot gateway, tactile gateway and sim cell as separate processes over real Zenoh.

A motion request is executed; robot state (250 Hz nominal, like EGM) and tactile frames
(100 Hz nominal) are received and their measured rates printed (run with -s). The rates
are not asserted: these machines are shared, and the simulation falls behind real time
when the CPU is busy (it then slows its clock rather than burst), which shows in the
printed figures; `benchmarks/sim_cell.py` measures the real-time factor.
"""

from __future__ import annotations

import asyncio
import time
from pathlib import Path

import numpy as np
import pytest

from services.commands.packaged import default_graph
from shared import keys
from shared.bus import ZenohBus
from shared.deployment.launcher import Launcher, running_cell
from shared.messages import (
    CommandStatus,
    Health,
    MotionKeepAlive,
    MotionOutcome,
    MotionRequest,
    RobotState,
    TactileFrame,
)
from shared.zenoh_config import client_config

pytestmark = [pytest.mark.integration, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
CELL = "simgw"


async def _heartbeat(bus: ZenohBus, stop: asyncio.Event) -> None:
    """Stand in for the supervisor's heartbeat and motion 1's keep-alive, which the robot
    gateway's deadmen need."""
    key = keys.heartbeat(keys.ROUTING_SUPERVISOR).key(CELL)
    alive_key = keys.topic("routing.keepalive").key(CELL)
    while not stop.is_set():
        bus.publish(
            key,
            Health(service="test", pid=0, state="ready", healthy=True, uptime_s=0.0),
            reliable=False,
        )
        bus.publish(alive_key, MotionKeepAlive(motion_id=1), reliable=False)
        try:
            await asyncio.wait_for(stop.wait(), 0.02)
        except TimeoutError:
            continue


@pytest.mark.timeout(240)
async def test_motion_executed_and_streams_at_rate() -> None:
    specs = [default_graph().service(n) for n in ("sim_cell", "tactile_gateway", "robot_gateway")]
    env = {"CABLEROUTE_SCENE_FILE": str(REPO / "deploy" / "scenarios" / "default.yaml")}
    async with running_cell(specs, cell=CELL, extra_env=env) as launcher:
        await _run(launcher)


async def _run(launcher: Launcher) -> None:
    bus = await ZenohBus.open(client_config([launcher.endpoint]))
    beating = asyncio.Event()
    beat = asyncio.create_task(_heartbeat(bus, beating))
    try:
        states = bus.subscribe(
            keys.topic("robot.state").key(CELL), RobotState, latest_only=False, depth=4096
        )
        frames = bus.subscribe(
            keys.topic("tactile.frame").key(CELL), TactileFrame, latest_only=False, depth=4096
        )
        outcomes = bus.subscribe(
            keys.topic("robot.outcome").key(CELL), MotionOutcome, latest_only=False
        )
        await asyncio.wait_for(states.wait_received(1), 30)
        await asyncio.wait_for(frames.wait_received(1), 30)
        t0, s0, f0 = time.monotonic(), states.received, frames.received
        await asyncio.sleep(2.0)  # a measurement window, not a wait for readiness
        dt = time.monotonic() - t0
        state_hz = (states.received - s0) / dt
        frame_hz = (frames.received - f0) / dt
        print(
            f"\nrobot state {state_hz:.0f} Hz (nominal 250), "
            f"tactile frames {frame_hz:.0f} Hz (nominal 100)"
        )
        assert state_hz > 0
        assert frame_hz > 0
        assert all(np.all(np.isfinite(m.forces_n)) for m in [frames.last] if m is not None)

        start = states.last
        assert start is not None
        goal = start.tcp.position_m + np.array([0.0, 0.0, 0.02])
        steps = np.linspace(start.tcp.position_m, goal, 4)[1:]
        quats = np.tile(start.tcp.orientation_wxyz, (len(steps), 1))
        key = keys.topic("robot.cmd.motion").key(CELL)
        await bus.wait_for_subscribers(key, MotionRequest)
        bus.publish(
            key,
            MotionRequest(
                motion_id=1,
                positions_m=steps,
                orientations_wxyz=quats,
                speed_limit_m_s=0.05,
                data_stamp_ns=time.time_ns(),
            ),
        )
        final = None
        while final is None:
            out = await asyncio.wait_for(outcomes.recv(), 30)
            if out.command_id == 1 and out.status is not CommandStatus.ACCEPTED:
                final = out
        assert final.status is CommandStatus.COMPLETED, final.reason
        assert final.final_tcp is not None
        assert np.linalg.norm(final.final_tcp.position_m - goal) < 0.003
    finally:
        beating.set()
        await beat
        bus.close()
