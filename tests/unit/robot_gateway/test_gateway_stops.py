"""The robot gateway's stops: a stop for one motion never stops another one; the deadman
stops a motion the moment the supervisor's heartbeat turns `deadman_s` old."""

from __future__ import annotations

import asyncio
import logging
from typing import Any, cast

import numpy as np
import pytest

from services.robot_gateway.app import Gateway
from services.robot_gateway.drivers.base import PathCommand, RobotDriver, RobotSample
from services.robot_gateway.settings import Settings
from shared.bus import BusCounters, RateLimitedLog, Subscription, ZenohBus
from shared.clock import Clock, SystemClock
from shared.messages import (
    CommandStatus,
    Health,
    Message,
    MotionOutcome,
    MotionRequest,
    OutcomeCause,
    StopCommand,
)
from shared.runtime import ServiceContext


class _Bus:
    """Records what the gateway publishes."""

    def __init__(self) -> None:
        self.sent: list[Message] = []

    def publish(self, key: str, message: Message, *, reliable: bool = True) -> Message:
        del key, reliable
        self.sent.append(message)
        return message


class _Driver:
    """Records commands."""

    def __init__(self) -> None:
        self.calls: list[str] = []

    async def follow(self, path: PathCommand) -> None:
        self.calls.append(f"follow {path.motion_id}")

    async def halt(self) -> None:
        self.calls.append("halt")

    async def set_gripper(self, opening_m: float, max_force_n: float) -> None:
        self.calls.append("gripper")

    def __getattr__(self, name: str) -> Any:
        raise AttributeError(name)


class _Clock:
    """A clock that moves only when the test moves it; sleepers wake once it passes their
    deadline."""

    def __init__(self) -> None:
        self.now_s = 1000.0
        self._moved = asyncio.Event()

    def monotonic(self) -> float:
        return self.now_s

    def time_ns(self) -> int:
        return int(self.now_s * 1e9)

    async def sleep_until(self, deadline: float) -> None:
        while self.now_s < deadline:
            self._moved.clear()
            await self._moved.wait()

    async def advance_to(self, now_s: float) -> None:
        """Move to `now_s`, then let the woken tasks run up to their next wait."""
        self.now_s = now_s
        self._moved.set()
        for _ in range(10):
            await asyncio.sleep(0)


def _beat(gw: Gateway, clock: Clock) -> None:
    gw.supervisor_heartbeat.inject(
        Health(service="routing_supervisor", pid=1, state="ready", healthy=True, uptime_s=1),
        clock.monotonic(),
    )


def _gateway(clock: Clock | None = None) -> tuple[Gateway, _Bus, _Driver]:
    bus, driver, clock = _Bus(), _Driver(), clock or SystemClock()
    ctx = ServiceContext(
        "robot_gateway", Settings(cell="t"), cast(ZenohBus, bus), clock, clock.monotonic()
    )
    beat: Subscription[Health] = Subscription(
        "beat", Health, True, 1, BusCounters(), RateLimitedLog(logging.getLogger(__name__))
    )
    gw = Gateway(ctx, cast(RobotDriver, driver), Settings(cell="t"), beat)
    _beat(gw, clock)
    gw.sample = RobotSample(
        stamp_ns=clock.time_ns(),
        tcp_position_m=np.array([0.4, 0.0, 0.1]),
        tcp_orientation_wxyz=np.array([1.0, 0.0, 0.0, 0.0]),
        gripper_opening_m=0.01,
        moving=False,
    )
    gw.sample_s = clock.monotonic()
    return gw, bus, driver


def _motion(motion_id: int, clock: Clock | None = None) -> MotionRequest:
    return MotionRequest(
        motion_id=motion_id,
        positions_m=np.array([[0.405, 0.0, 0.1], [0.41, 0.0, 0.1]]),
        orientations_wxyz=np.array([[1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]]),
        speed_limit_m_s=0.05,
        data_stamp_ns=(clock or SystemClock()).time_ns(),
    )


def _outcomes(bus: _Bus) -> list[tuple[int, CommandStatus, OutcomeCause]]:
    return [(m.command_id, m.status, m.cause) for m in bus.sent if isinstance(m, MotionOutcome)]


async def test_a_stop_for_the_running_motion_stops_it() -> None:
    gw, bus, driver = _gateway()
    await gw.on_motion(_motion(3))
    await gw.on_stop(StopCommand(reason="held", source="routing_supervisor", motion_id=3))
    assert driver.calls == ["follow 3", "halt"]
    assert _outcomes(bus)[-1] == (3, CommandStatus.STOPPED, OutcomeCause.STOP_COMMAND)


async def test_a_late_stop_for_an_earlier_motion_does_not_stop_the_next() -> None:
    gw, _, driver = _gateway()
    await gw.on_motion(_motion(4))
    await gw.on_stop(StopCommand(reason="held", source="routing_supervisor", motion_id=3))
    assert driver.calls == ["follow 4"]
    assert gw.motion is not None
    assert gw.motion.motion_id == 4


async def test_a_stop_that_overtakes_its_motion_keeps_that_motion_from_starting() -> None:
    gw, bus, driver = _gateway()
    await gw.on_stop(StopCommand(reason="held", source="routing_supervisor", motion_id=5))
    await gw.on_motion(_motion(5))
    assert "follow 5" not in driver.calls
    assert _outcomes(bus)[-1] == (5, CommandStatus.REJECTED, OutcomeCause.CANCELLED)


async def test_an_operator_stop_stops_whatever_runs() -> None:
    gw, bus, driver = _gateway()
    await gw.on_motion(_motion(6))
    await gw.on_stop(StopCommand(reason="button", source="operator"))
    assert driver.calls[-1] == "halt"
    assert _outcomes(bus)[-1] == (6, CommandStatus.STOPPED, OutcomeCause.STOP_COMMAND)
    last = [m for m in bus.sent if isinstance(m, MotionOutcome)][-1]
    assert last.stopped_by == "operator"


async def test_the_deadman_stops_a_motion_as_the_heartbeat_turns_deadman_s_old() -> None:
    clock = _Clock()
    gw, bus, driver = _gateway(clock)  # heartbeat at t0; deadman_s 0.1 s; no sample after
    t0 = clock.now_s
    await gw.on_motion(_motion(7, clock))
    watch = asyncio.create_task(gw.watch_deadman())
    try:
        await clock.advance_to(t0 + 0.0999)
        assert driver.calls == ["follow 7"]
        await clock.advance_to(t0 + 0.1)
        assert driver.calls == ["follow 7", "halt"]
        assert _outcomes(bus)[-1] == (7, CommandStatus.STOPPED, OutcomeCause.DEADMAN)
        last = [m for m in bus.sent if isinstance(m, MotionOutcome)][-1]
        assert last.reason == "deadman: supervisor silent for 0.100 s"
    finally:
        watch.cancel()


async def test_a_newer_heartbeat_moves_the_deadman_on() -> None:
    clock = _Clock()
    gw, _, driver = _gateway(clock)
    t0 = clock.now_s
    await gw.on_motion(_motion(8, clock))
    watch = asyncio.create_task(gw.watch_deadman())
    try:
        await clock.advance_to(t0 + 0.06)
        _beat(gw, clock)
        await clock.advance_to(t0 + 0.1)
        await clock.advance_to(t0 + 0.1599)
        assert driver.calls == ["follow 8"]
        await clock.advance_to(t0 + 0.16)
        assert driver.calls == ["follow 8", "halt"]
    finally:
        watch.cancel()


async def test_a_motion_started_on_a_stale_heartbeat_stops_at_its_first_sample() -> None:
    clock = _Clock()
    gw, bus, driver = _gateway(clock)
    watch = asyncio.create_task(gw.watch_deadman())
    try:
        await clock.advance_to(clock.now_s + 0.13)  # stale, nothing moving: nothing to stop
        assert driver.calls == []
        assert gw.sample is not None
        gw.sample_s = clock.now_s
        await gw.on_motion(_motion(9, clock))
        await gw.on_sample(gw.sample, clock.now_s)
        assert driver.calls == ["follow 9", "halt"]
        assert _outcomes(bus)[-1] == (9, CommandStatus.STOPPED, OutcomeCause.DEADMAN)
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
    gw, bus, _ = _gateway()
    await gw.on_motion(_motion(7))
    now = SystemClock().monotonic()
    await gw.on_sample(_faulted(gw, "the controller says so", link_lost), now)
    await gw.on_motion(_motion(8))
    assert _outcomes(bus)[-2:] == [
        (7, CommandStatus.STOPPED, cause),
        (8, CommandStatus.REJECTED, cause),
    ]
