"""The motion's deadman: the gateway stops a running motion the instant `deadman_s` (0.1 s)
has passed since it started or since the newest keep-alive naming it, in order and sent
after its request, whatever the heartbeat says; and the heartbeat's deadman still holds."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator

import pytest

from services.robot_gateway.gateway import Gateway
from shared.messages import CommandStatus, OutcomeCause, StopCommand

from .gateway_cell import Driver, GatewayCell, gateway, motion

BEAT_S = 0.02  # the supervisor's heartbeat and keep-alive period
DEADMAN_S = 0.1  # the gateway's default deadman_s


@pytest.fixture
async def cell() -> AsyncIterator[tuple[Gateway, GatewayCell, Driver]]:
    """A gateway running its deadman timer and taking keep-alives, with motion 7 started at
    the clock's start."""
    gw, c, driver = await gateway()
    await gw.on_motion(motion(7, c))
    tasks = [asyncio.create_task(gw.watch_deadman()), asyncio.create_task(gw.watch_keepalives())]
    yield gw, c, driver
    for task in tasks:
        task.cancel()


async def _beats(c: GatewayCell, t0: float, ticks: range, alive: int | None = None) -> None:
    """At t0 + k * BEAT_S for each k of `ticks`: a heartbeat, and a keep-alive naming
    motion `alive` if given."""
    for k in ticks:
        await c.advance_to(t0 + k * BEAT_S)
        await c.beat()
        if alive is not None:
            await c.keep_alive(alive)


async def _stops_at(c: GatewayCell, driver: Driver, at_s: float) -> str:
    """The robot halts at `at_s` exactly, not 0.1 ms before (the heartbeat fresh); the
    stopped outcome's reason."""
    await c.advance_to(at_s - 1e-4)
    await c.beat()
    assert driver.calls == ["follow 7"]
    await c.advance_to(at_s)
    assert driver.calls == ["follow 7", "halt"]
    assert (await c.outcomes())[-1] == (7, CommandStatus.STOPPED, OutcomeCause.DEADMAN)
    return c.sent[-1].reason


async def test_a_motion_without_keepalives_stops_deadman_s_after_it_started(
    cell: tuple[Gateway, GatewayCell, Driver],
) -> None:
    _, c, driver = cell
    t0 = c.clock.monotonic()
    await _beats(c, t0, range(1, 5))
    reason = await _stops_at(c, driver, t0 + DEADMAN_S)
    assert reason == "deadman: no keep-alive for motion 7 for 0.100 s"


async def test_each_keepalive_moves_the_motions_deadman_on(
    cell: tuple[Gateway, GatewayCell, Driver],
) -> None:
    _, c, driver = cell
    t0 = c.clock.monotonic()
    await _beats(c, t0, range(1, 5), alive=7)  # the last at t0 + 0.08 s
    last_s = c.clock.monotonic()
    await _beats(c, t0, range(5, 9))  # the heartbeat goes on alone
    reason = await _stops_at(c, driver, last_s + DEADMAN_S)
    assert reason == "deadman: no keep-alive for motion 7 for 0.100 s"


async def test_keepalives_for_another_motion_do_not_keep_it_going(
    cell: tuple[Gateway, GatewayCell, Driver],
) -> None:
    _, c, driver = cell
    t0 = c.clock.monotonic()
    await _beats(c, t0, range(1, 5), alive=6)
    await _stops_at(c, driver, t0 + DEADMAN_S)


async def test_an_out_of_order_or_repeated_keepalive_is_not_taken(
    cell: tuple[Gateway, GatewayCell, Driver],
) -> None:
    _, c, driver = cell
    t0 = c.clock.monotonic()
    await _beats(c, t0, range(1, 3))
    await c.keep_alive(7, seq=5)  # taken, at t0 + 0.04 s
    taken_s = c.clock.monotonic()
    await _beats(c, t0, range(3, 4))
    await c.keep_alive(7, seq=3)  # sent before the one taken
    await _beats(c, t0, range(4, 5))
    await c.keep_alive(7, seq=5)  # the same again
    await _beats(c, t0, range(5, 7))
    await _stops_at(c, driver, taken_s + DEADMAN_S)


async def test_a_keepalive_sent_before_its_motion_was_asked_for_is_stale(
    cell: tuple[Gateway, GatewayCell, Driver],
) -> None:
    gw, c, driver = cell
    t0 = c.clock.monotonic()
    assert gw.motion is not None
    before_ns = gw.motion.request_stamp_ns - 1
    await _beats(c, t0, range(1, 3))
    await c.keep_alive(7, seq=9, stamp_ns=before_ns)
    await _beats(c, t0, range(3, 5))
    await _stops_at(c, driver, t0 + DEADMAN_S)


async def test_the_heartbeats_deadman_stops_a_motion_kept_alive(
    cell: tuple[Gateway, GatewayCell, Driver],
) -> None:
    _, c, driver = cell
    t0 = c.clock.monotonic()  # the last heartbeat
    for k in range(1, 6):
        await c.advance_to(t0 + k * BEAT_S - 1e-4)
        await c.keep_alive(7)
    assert driver.calls == ["follow 7"]
    await c.advance_to(t0 + DEADMAN_S)
    assert driver.calls == ["follow 7", "halt"]
    await c.outcomes()
    assert c.sent[-1].reason == "deadman: supervisor silent for 0.100 s"


async def test_a_sample_stops_a_motion_whose_keepalive_is_overdue() -> None:
    gw, c, driver = await gateway()  # no timer: the sample's own check
    await gw.on_motion(motion(7, c))
    t0 = c.clock.monotonic()
    await c.advance_to(t0 + 0.05)
    await c.beat()
    assert gw.sample is not None
    await c.advance_to(t0 + DEADMAN_S - 1e-4)
    await gw.on_sample(gw.sample, c.clock.monotonic())
    assert driver.calls == ["follow 7"]
    await c.advance_to(t0 + DEADMAN_S)
    await gw.on_sample(gw.sample, c.clock.monotonic())
    assert driver.calls == ["follow 7", "halt"]
    assert (await c.outcomes())[-1] == (7, CommandStatus.STOPPED, OutcomeCause.DEADMAN)


async def test_the_next_motion_counts_from_its_own_start(
    cell: tuple[Gateway, GatewayCell, Driver],
) -> None:
    gw, c, driver = cell
    t0 = c.clock.monotonic()
    await _beats(c, t0, range(1, 3), alive=7)
    await gw.on_stop(StopCommand(reason="test", source="operator"))
    await c.advance_to(t0 + 0.05)
    await gw.on_motion(motion(8, c))
    started_s = c.clock.monotonic()
    await _beats(c, t0, range(3, 8), alive=7)  # motion 7's, still coming
    assert driver.calls == ["follow 7", "halt", "follow 8"]
    await c.advance_to(started_s + DEADMAN_S)
    assert driver.calls == ["follow 7", "halt", "follow 8", "halt"]
    assert (await c.outcomes())[-1] == (8, CommandStatus.STOPPED, OutcomeCause.DEADMAN)
