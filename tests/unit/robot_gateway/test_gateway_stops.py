"""The robot gateway's stops: a stop for one motion never stops another one; the deadman
stops a motion the moment the supervisor's heartbeat turns `deadman_s` old."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest

from services.robot_gateway.app import Gateway
from services.robot_gateway.drivers.base import PathCommand, RobotSample
from services.robot_gateway.settings import Settings
from shared import keys
from shared.bus_endpoints import Subscription
from shared.messages import (
    CommandStatus,
    Health,
    MotionOutcome,
    MotionRequest,
    OutcomeCause,
    StopCommand,
)
from shared.runtime import ServiceContext
from shared.testing.fake_clock import FakeClock
from shared.testing.memory_bus import InMemoryBus

CELL = "t"
BEAT_KEY = keys.heartbeat(keys.ROUTING_SUPERVISOR).key(CELL)


class _Driver:
    """Records commands; yields the samples the test queues."""

    def __init__(self) -> None:
        self.calls: list[str] = []
        self.samples: asyncio.Queue[RobotSample] = asyncio.Queue()

    async def open(self) -> None:
        self.calls.append("open")

    async def close(self) -> None:
        self.calls.append("close")

    async def next_sample(self) -> RobotSample:
        return await self.samples.get()

    async def follow(self, path: PathCommand) -> None:
        self.calls.append(f"follow {path.motion_id}")

    async def halt(self) -> None:
        self.calls.append("halt")

    async def set_gripper(self, opening_m: float, max_force_n: float) -> None:
        self.calls.append("gripper")


class _Cell:
    """The gateway on an in-memory bus and a fake clock, with its outcomes gathered."""

    def __init__(self) -> None:
        self.clock = FakeClock()
        self.bus = InMemoryBus(self.clock)
        self.driver = _Driver()
        settings = Settings(cell=CELL)
        ctx = ServiceContext("robot_gateway", settings, self.bus, self.clock, 0.0)
        beat = self.bus.subscribe(BEAT_KEY, Health, latest_only=True)
        self.gw = Gateway(ctx, self.driver, settings, beat)
        self._outcomes: Subscription[MotionOutcome] = self.bus.subscribe(
            keys.topic("robot.outcome").key(CELL), MotionOutcome, latest_only=False
        )
        self.sent: list[MotionOutcome] = []

    async def beat(self) -> None:
        """The supervisor's heartbeat, received now."""
        health = Health(
            service="routing_supervisor", pid=1, state="ready", healthy=True, uptime_s=1
        )
        self.bus.peer().publish(BEAT_KEY, health)
        await self.bus.settled()

    async def advance_to(self, now_s: float) -> None:
        """Move the clock to `now_s` and let the woken tasks run."""
        self.clock.advance_to(now_s)
        await self.bus.settled()

    async def outcomes(self) -> list[tuple[int, CommandStatus, OutcomeCause]]:
        """(command_id, status, cause) of every outcome published so far."""
        await self.bus.settled()
        while (m := self._outcomes.try_recv()) is not None:
            self.sent.append(m)
        return [(m.command_id, m.status, m.cause) for m in self.sent]


async def _gateway() -> tuple[Gateway, _Cell, _Driver]:
    cell = _Cell()
    gw = cell.gw
    await cell.beat()
    gw.sample = RobotSample(
        stamp_ns=cell.clock.time_ns(),
        tcp_position_m=np.array([0.4, 0.0, 0.1]),
        tcp_orientation_wxyz=np.array([1.0, 0.0, 0.0, 0.0]),
        gripper_opening_m=0.01,
        moving=False,
    )
    gw.sample_s = cell.clock.monotonic()
    return gw, cell, cell.driver


def _motion(motion_id: int, cell: _Cell) -> MotionRequest:
    return MotionRequest(
        motion_id=motion_id,
        positions_m=np.array([[0.405, 0.0, 0.1], [0.41, 0.0, 0.1]]),
        orientations_wxyz=np.array([[1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]]),
        speed_limit_m_s=0.05,
        data_stamp_ns=cell.clock.time_ns(),
    )


async def test_a_stop_for_the_running_motion_stops_it() -> None:
    gw, cell, driver = await _gateway()
    await gw.on_motion(_motion(3, cell))
    await gw.on_stop(StopCommand(reason="held", source="routing_supervisor", motion_id=3))
    assert driver.calls == ["follow 3", "halt"]
    assert (await cell.outcomes())[-1] == (3, CommandStatus.STOPPED, OutcomeCause.STOP_COMMAND)


async def test_a_late_stop_for_an_earlier_motion_does_not_stop_the_next() -> None:
    gw, cell, driver = await _gateway()
    await gw.on_motion(_motion(4, cell))
    await gw.on_stop(StopCommand(reason="held", source="routing_supervisor", motion_id=3))
    assert driver.calls == ["follow 4"]
    assert gw.motion is not None
    assert gw.motion.motion_id == 4


async def test_a_stop_that_overtakes_its_motion_keeps_that_motion_from_starting() -> None:
    gw, cell, driver = await _gateway()
    await gw.on_stop(StopCommand(reason="held", source="routing_supervisor", motion_id=5))
    await gw.on_motion(_motion(5, cell))
    assert "follow 5" not in driver.calls
    assert (await cell.outcomes())[-1] == (5, CommandStatus.REJECTED, OutcomeCause.CANCELLED)


async def test_an_operator_stop_stops_whatever_runs() -> None:
    gw, cell, driver = await _gateway()
    await gw.on_motion(_motion(6, cell))
    await gw.on_stop(StopCommand(reason="button", source="operator"))
    assert driver.calls[-1] == "halt"
    assert (await cell.outcomes())[-1] == (6, CommandStatus.STOPPED, OutcomeCause.STOP_COMMAND)
    last = cell.sent[-1]
    assert last.stopped_by == "operator"


async def test_the_deadman_stops_a_motion_as_the_heartbeat_turns_deadman_s_old() -> None:
    gw, cell, driver = await _gateway()
    clock = cell.clock  # heartbeat at t0; deadman_s 0.1 s; no sample after
    t0 = clock.monotonic()
    await gw.on_motion(_motion(7, cell))
    watch = asyncio.create_task(gw.watch_deadman())
    try:
        await cell.advance_to(t0 + 0.0999)
        assert driver.calls == ["follow 7"]
        await cell.advance_to(t0 + 0.1)
        assert driver.calls == ["follow 7", "halt"]
        assert (await cell.outcomes())[-1] == (7, CommandStatus.STOPPED, OutcomeCause.DEADMAN)
        last = cell.sent[-1]
        assert last.reason == "deadman: supervisor silent for 0.100 s"
    finally:
        watch.cancel()


async def test_a_newer_heartbeat_moves_the_deadman_on() -> None:
    gw, cell, driver = await _gateway()
    clock = cell.clock
    t0 = clock.monotonic()
    await gw.on_motion(_motion(8, cell))
    watch = asyncio.create_task(gw.watch_deadman())
    try:
        await cell.advance_to(t0 + 0.06)
        await cell.beat()
        await cell.advance_to(t0 + 0.1)
        await cell.advance_to(t0 + 0.1599)
        assert driver.calls == ["follow 8"]
        await cell.advance_to(t0 + 0.16)
        assert driver.calls == ["follow 8", "halt"]
    finally:
        watch.cancel()


async def test_a_motion_started_on_a_stale_heartbeat_stops_at_its_first_sample() -> None:
    gw, cell, driver = await _gateway()
    clock = cell.clock
    watch = asyncio.create_task(gw.watch_deadman())
    try:
        await cell.advance_to(clock.monotonic() + 0.13)  # stale, nothing moving: nothing to stop
        assert driver.calls == []
        assert gw.sample is not None
        gw.sample_s = clock.monotonic()
        await gw.on_motion(_motion(9, cell))
        await gw.on_sample(gw.sample, clock.monotonic())
        assert driver.calls == ["follow 9", "halt"]
        assert (await cell.outcomes())[-1] == (9, CommandStatus.STOPPED, OutcomeCause.DEADMAN)
    finally:
        watch.cancel()


def _faulted(gw: Gateway, fault: str, link_lost: bool) -> RobotSample:
    assert gw.sample is not None
    return RobotSample(
        stamp_ns=gw.sample.stamp_ns,
        tcp_position_m=gw.sample.tcp_position_m,
        tcp_orientation_wxyz=gw.sample.tcp_orientation_wxyz,
        gripper_opening_m=0.01,
        moving=False,
        fault=fault,
        link_lost=link_lost,
    )


@pytest.mark.parametrize(
    ("link_lost", "cause"), [(True, OutcomeCause.LINK_LOST), (False, OutcomeCause.ROBOT_FAULT)]
)
async def test_a_fault_says_whether_the_link_was_lost(link_lost: bool, cause: OutcomeCause) -> None:
    gw, cell, _ = await _gateway()
    await gw.on_motion(_motion(7, cell))
    now = cell.clock.monotonic()
    await gw.on_sample(_faulted(gw, "the controller says so", link_lost), now)
    await gw.on_motion(_motion(8, cell))
    assert (await cell.outcomes())[-2:] == [
        (7, CommandStatus.STOPPED, cause),
        (8, CommandStatus.REJECTED, cause),
    ]
