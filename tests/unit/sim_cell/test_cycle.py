"""The simulated cell's control cycle: a command that comes while the physics steps is in
the state that same cycle publishes; a disturbance from the bus is applied and published
(one world of the 60-edge hose each, about 1 s of CPU)."""

from __future__ import annotations

import asyncio
from pathlib import Path

import numpy as np
import pytest

from services.sim_cell.app import Inputs, SimCell
from services.sim_cell.settings import Settings
from services.sim_cell.world import SimWorld
from shared import keys
from shared.bus_endpoints import Subscription
from shared.gripper import GripperGeometry
from shared.messages import SimCommand, SimDisturbance, SimEvent, SimRobotState
from shared.runtime import ServiceContext
from shared.testing.fake_clock import FakeClock
from shared.testing.memory_bus import InMemoryBus

from .cells import grasp, straight_scene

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
    inputs = Inputs.subscribe(bus, CELL)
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
    await sim.cycle(inputs, 4)
    state = await _last_state(bus, states)
    assert state.moving
    assert state.motion_id == 3

    loop = asyncio.get_running_loop()
    step = sim.world.step

    def step_while_a_halt_comes(n: int) -> None:  # runs in the worker thread, as on the bus
        step(n)
        loop.call_soon_threadsafe(bus.publish, CMD_KEY, SimCommand(kind="halt"))

    monkeypatch.setattr(sim.world, "step", step_while_a_halt_comes)
    await sim.cycle(inputs, 4)
    assert not (await _last_state(bus, states)).moving


async def test_a_disturbance_from_the_bus_pushes_the_hose_and_is_an_event(
    cell: tuple[SimCell, InMemoryBus],
) -> None:
    sim, bus = cell
    inputs = Inputs.subscribe(bus, CELL)
    events = bus.subscribe(keys.topic("sim.event").key(CELL), SimEvent, latest_only=False)
    disturb_key = keys.topic("sim.disturb").key(CELL)
    # The gripper starts 0.2 m beside the hose: nothing between the pads, refused.
    bus.publish(disturb_key, SimDisturbance(out_of_fingers=True))
    await bus.settled()
    await sim.cycle(inputs, 4)
    assert sim.ctx.counters["bad_disturbances"] == 1
    grasp(sim.world, 0.305, pinch_n=1.0)
    sim.world.events()
    before = sim.world.hose_centreline()
    bus.publish(disturb_key, SimDisturbance(displace_cable_m=np.array([0.0, 0.0, 0.002])))
    await bus.settled()
    sim.take_commands(inputs)  # as the cycle does before it steps
    moved = sim.world.hose_centreline() - before
    assert float(moved[:, 2].max()) == pytest.approx(0.002, abs=1e-9)  # {E} z is world z here
    await sim.cycle(inputs, 4)
    await bus.settled()
    assert sim.ctx.counters["disturbances"] == 1
    got = [e for e in _drain(events) if e.kind == "disturbed"]
    assert len(got) == 1
    assert "(0.0, 0.0, 2.0) mm" in got[0].detail


def _drain(events: Subscription[SimEvent]) -> list[SimEvent]:
    out = []
    while (e := events.try_recv()) is not None:
        out.append(e)
    return out
