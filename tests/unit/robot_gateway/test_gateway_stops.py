"""The robot gateway's stops: a stop for one motion never stops another one; the deadman
stops a motion the moment the supervisor's heartbeat turns `deadman_s` old."""

from __future__ import annotations

import asyncio

import pytest

from services.robot_gateway.drivers.base import RobotSample
from services.robot_gateway.gateway import Gateway
from shared.messages import CommandStatus, OutcomeCause, StopCommand

from .gateway_cell import gateway as _gateway
from .gateway_cell import motion as _motion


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
        await cell.keep_alive(8)
        await cell.advance_to(t0 + 0.1)
        await cell.advance_to(t0 + 0.12)
        await cell.keep_alive(8)  # the motion's own deadman is due at t0 + 0.22 s
        await cell.advance_to(t0 + 0.1599)
        assert driver.calls == ["follow 8"]
        await cell.advance_to(t0 + 0.16)
        assert driver.calls == ["follow 8", "halt"]
        await cell.outcomes()
        assert cell.sent[-1].reason == "deadman: supervisor silent for 0.100 s"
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
