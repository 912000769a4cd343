"""The supervisor's keep-alive of a running motion: one `MotionKeepAlive` naming it every
`keepalive_period_s` from the coroutine that awaits it, from the send until its outcome or
until that coroutine stops; and a period the gateway's deadman could not rely on is refused
at configuration."""

from __future__ import annotations

import asyncio
from typing import Any, cast

import numpy as np
import pytest

from services.robot_gateway.settings import Settings as GatewaySettings
from services.routing_supervisor.app import Supervisor
from services.routing_supervisor.robot_link import KeepAlive
from services.routing_supervisor.settings import Settings
from shared import keys
from shared.bus_endpoints import Subscription
from shared.errors import ConfigError
from shared.messages import (
    CommandStatus,
    MotionKeepAlive,
    MotionOutcome,
    MotionRequest,
    OutcomeCause,
    RobotState,
    TactileFrame,
)
from shared.runtime import ServiceContext, load_settings
from shared.testing import example_messages
from shared.testing.fake_clock import FakeClock
from shared.testing.memory_bus import InMemoryBus

CELL = "t"
ALIVE_KEY = keys.topic("routing.keepalive").key(CELL)
PERIOD_S = 0.02  # keepalive_period_s by default


def _example(model: type[Any]) -> Any:
    return next(m for m in example_messages(np.random.default_rng(7)) if type(m) is model)


async def test_a_keepalive_is_sent_when_due_and_the_next_one_a_period_on() -> None:
    clock = FakeClock()
    bus = InMemoryBus(clock)
    got = bus.subscribe(ALIVE_KEY, MotionKeepAlive, latest_only=False)
    t0 = clock.monotonic()
    alive = KeepAlive(bus, ALIVE_KEY, 7, PERIOD_S, t0)
    assert alive.beat(t0) == pytest.approx(0.02)  # sent
    assert alive.beat(t0 + 0.005) == pytest.approx(0.015)  # not due
    assert alive.beat(t0 + 0.02) == pytest.approx(0.02)  # sent on its deadline
    assert alive.beat(t0 + 0.065) == pytest.approx(0.02)  # late: sent, the next in 20 ms
    assert alive.beat(t0 + 0.08) == pytest.approx(0.005)
    await bus.settled()
    assert [(m.motion_id, m.seq) for m in iter(got.try_recv, None)] == [(7, 1), (7, 2), (7, 3)]


async def _awaiting_motion() -> tuple[Supervisor, InMemoryBus, asyncio.Task[MotionOutcome]]:
    """The supervisor awaiting motion 7's outcome with every input fresh; the other
    services' session."""
    clock = FakeClock()
    bus = InMemoryBus(clock)
    settings = Settings(cell=CELL, require_recorder=False)
    ctx = ServiceContext("routing_supervisor", settings, bus, clock, clock.monotonic())
    sup = Supervisor(ctx, settings)
    cell = bus.peer()
    cell.publish(keys.topic("robot.state").key(CELL), _example(RobotState))
    cell.publish(keys.topic("tactile.frame").key(CELL), _example(TactileFrame))
    for token in sup.inputs.needed_services():
        cell.declare_alive(token)
    await cell.settled()
    req = cast(MotionRequest, _example(MotionRequest)).model_copy(update={"motion_id": 7})
    return sup, cell, asyncio.create_task(sup.link.command("motion", req, timeout_s=5.0))


async def _keepalives_at(
    clock: FakeClock, got: Subscription[MotionKeepAlive], periods: int
) -> list[tuple[int, float]]:
    """(motion_id, stamp in s from now) of the keep-alives while the clock moves on
    `periods` periods, one at a time, each awaited."""
    start_s, start_ns = clock.monotonic(), clock.time_ns()
    for k in range(1, periods + 1):
        clock.advance_to(start_s + k * PERIOD_S)
        await asyncio.wait_for(got.wait_received(k + 1), 5)
    return [(m.motion_id, (m.stamp_ns - start_ns) / 1e9) for m in iter(got.try_recv, None)]


@pytest.mark.timeout(10)
async def test_while_a_motion_runs_its_keepalive_comes_every_period_until_its_outcome() -> None:
    sup, cell, awaiting = await _awaiting_motion()
    clock = cast(FakeClock, sup.link.ctx.clock)
    got = cell.subscribe(ALIVE_KEY, MotionKeepAlive, latest_only=False)
    await cell.settled()
    await asyncio.wait_for(got.wait_received(1), 5)  # sent with the request
    stamps = await _keepalives_at(clock, got, 3)
    assert stamps == [(7, 0.0), (7, 0.02), (7, 0.04), (7, 0.06)]
    done = MotionOutcome(
        command_id=7,
        kind="motion",
        status=CommandStatus.COMPLETED,
        cause=OutcomeCause.COMPLETED,
    )
    cell.publish(keys.topic("robot.outcome").key(CELL), done)
    assert (await asyncio.wait_for(awaiting, 5)).status is CommandStatus.COMPLETED
    clock.advance(10 * PERIOD_S)
    await cell.settled()
    assert got.received == 4


@pytest.mark.timeout(10)
async def test_when_the_coroutine_awaiting_the_motion_stops_so_do_its_keepalives() -> None:
    sup, cell, awaiting = await _awaiting_motion()
    clock = cast(FakeClock, sup.link.ctx.clock)
    got = cell.subscribe(ALIVE_KEY, MotionKeepAlive, latest_only=False)
    await cell.settled()
    await asyncio.wait_for(got.wait_received(1), 5)
    await _keepalives_at(clock, got, 2)
    awaiting.cancel()  # stops without an outcome: nothing attends to motion 7 any more
    with pytest.raises(asyncio.CancelledError):
        await awaiting
    clock.advance(10 * PERIOD_S)
    await cell.settled()
    assert got.received == 3


def test_a_keepalive_period_of_half_the_deadman_or_more_is_refused(
    clean_env: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("CABLEROUTE_DEADMAN_S", "0.04")  # both services' deadman_s
    assert load_settings(GatewaySettings).deadman_s == 0.04
    with pytest.raises(ConfigError) as refused:
        load_settings(Settings)
    assert str(refused.value) == (
        "routing_supervisor settings invalid: keepalive_period_s: Value error, 0.02 s must "
        "be under half the robot gateway's deadman_s (0.04 s), so that one lost keep-alive "
        "does not stop a motion"
    )
    monkeypatch.setenv("ROUTING_SUPERVISOR_KEEPALIVE_PERIOD_S", "0.0199")
    assert load_settings(Settings).keepalive_period_s == 0.0199


def test_the_keepalive_comes_at_20_hz_at_least() -> None:
    with pytest.raises(ValueError, match="keepalive_period_s"):
        Settings(deadman_s=1.0, keepalive_period_s=0.051)
    assert Settings(deadman_s=1.0, keepalive_period_s=0.05).keepalive_period_s == 0.05
