"""The simulated cell's control cycle: a command that comes while the physics steps is in
the state that same cycle publishes (one world of the 60-edge hose, about 1 s of CPU)."""

from __future__ import annotations

import asyncio
import logging
from pathlib import Path
from typing import TypeVar, cast

import numpy as np
import pytest

from services.sim_cell.app import SimCell
from services.sim_cell.settings import Settings
from services.sim_cell.world import SimWorld
from shared.bus import BusCounters, RateLimitedLog, Subscription, ZenohBus
from shared.clock import SystemClock
from shared.gripper import GripperGeometry
from shared.messages import Message, SimCommand, SimFaults, SimRobotState
from shared.runtime import ServiceContext

from .cells import straight_scene

M = TypeVar("M", bound=Message)


class _Bus:
    """Records what the cell publishes."""

    def __init__(self) -> None:
        self.sent: list[Message] = []

    def publish(self, key: str, message: Message, *, reliable: bool = True) -> Message:
        del key, reliable
        self.sent.append(message)
        return message


def _queue(model: type[M]) -> Subscription[M]:
    log = RateLimitedLog(logging.getLogger(__name__))
    return Subscription("q", model, False, 64, BusCounters(), log)


@pytest.fixture
def cell() -> tuple[SimCell, _Bus]:
    scene = straight_scene()
    world = SimWorld(
        scene, GripperGeometry(), rng=None, n_edges=60, tcp_start_m=(0.3, 0.2, 0.3), settle_s=0
    )
    settings = Settings(scene_file=Path("scene.yaml"), cell="t")
    bus, clock = _Bus(), SystemClock()
    ctx = ServiceContext("sim_cell", settings, cast(ZenohBus, bus), clock, clock.monotonic())
    return SimCell(ctx, settings, scene, world), bus


def _last_state(bus: _Bus) -> SimRobotState:
    return [m for m in bus.sent if isinstance(m, SimRobotState)][-1]


async def test_a_halt_that_comes_during_the_step_is_in_that_cycles_state(
    cell: tuple[SimCell, _Bus], monkeypatch: pytest.MonkeyPatch
) -> None:
    sim, bus = cell
    commands, faults = _queue(SimCommand), _queue(SimFaults)
    start, q = sim.world.tcp_pose()
    follow = SimCommand(
        kind="follow",
        motion_id=3,
        positions_m=(start + np.array([0.0, 0.05, 0.0]))[None, :],
        orientations_wxyz=q[None, :],
        speed_m_s=0.1,
    )
    commands.inject(follow, 0.0)
    await sim.cycle(commands, faults, 4)
    assert _last_state(bus).moving
    assert _last_state(bus).motion_id == 3

    loop = asyncio.get_running_loop()
    step = sim.world.step

    def step_while_a_halt_comes(n: int) -> None:  # runs in the worker thread, as on the bus
        step(n)
        loop.call_soon_threadsafe(commands.inject, SimCommand(kind="halt"), 0.0)

    monkeypatch.setattr(sim.world, "step", step_while_a_halt_comes)
    await sim.cycle(commands, faults, 4)
    assert not _last_state(bus).moving
