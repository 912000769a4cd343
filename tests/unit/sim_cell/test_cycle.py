"""The simulated cell's control cycle: a command that comes while the physics steps is in
the state that same cycle publishes (one world of the 60-edge hose, about 1 s of CPU)."""

from __future__ import annotations

import asyncio
from pathlib import Path

import numpy as np
import pytest

from services.sim_cell.app import SimCell
from services.sim_cell.settings import Settings
from services.sim_cell.world import SimWorld
from shared import keys
from shared.bus_endpoints import Subscription
from shared.gripper import GripperGeometry
from shared.messages import SimCommand, SimFaults, SimRobotState
from shared.runtime import ServiceContext
from shared.testing.fake_clock import FakeClock
from shared.testing.memory_bus import InMemoryBus

from .cells import straight_scene

CELL = "t"
CMD_KEY = keys.topic("sim.cmd").key(CELL)


@pytest.fixture
def cell() -> tuple[SimCell, InMemoryBus]:
    scene = straight_scene()
    world = SimWorld(
        scene, GripperGeometry(), rng=None, n_edges=60, tcp_start_m=(0.3, 0.2, 0.3), settle_s=0
    )
    settings = Settings(scene_file=Path("scene.yaml"), cell=CELL)
    clock = FakeClock()
    bus = InMemoryBus(clock)
    ctx = ServiceContext("sim_cell", settings, bus, clock, clock.monotonic())
    return SimCell(ctx, settings, scene, world), bus


def _states(bus: InMemoryBus) -> Subscription[SimRobotState]:
    return bus.subscribe(keys.topic("sim.robot").key(CELL), SimRobotState, latest_only=True)


async def _last_state(bus: InMemoryBus, states: Subscription[SimRobotState]) -> SimRobotState:
    await bus.settled()
    assert states.last is not None
    return states.last


async def test_a_halt_that_comes_during_the_step_is_in_that_cycles_state(
    cell: tuple[SimCell, InMemoryBus], monkeypatch: pytest.MonkeyPatch
) -> None:
    sim, bus = cell
    commands = bus.subscribe(CMD_KEY, SimCommand, latest_only=False)
    faults = bus.subscribe(keys.topic("sim.fault").key(CELL), SimFaults, latest_only=False)
    states = _states(bus)
    start, q = sim.world.tcp_pose()
    follow = SimCommand(
        kind="follow",
        motion_id=3,
        positions_m=(start + np.array([0.0, 0.05, 0.0]))[None, :],
        orientations_wxyz=q[None, :],
        speed_m_s=0.1,
    )
    bus.publish(CMD_KEY, follow)
    await bus.settled()
    await sim.cycle(commands, faults, 4)
    state = await _last_state(bus, states)
    assert state.moving
    assert state.motion_id == 3

    loop = asyncio.get_running_loop()
    step = sim.world.step

    def step_while_a_halt_comes(n: int) -> None:  # runs in the worker thread, as on the bus
        step(n)
        loop.call_soon_threadsafe(bus.publish, CMD_KEY, SimCommand(kind="halt"))

    monkeypatch.setattr(sim.world, "step", step_while_a_halt_comes)
    await sim.cycle(commands, faults, 4)
    assert not (await _last_state(bus, states)).moving
