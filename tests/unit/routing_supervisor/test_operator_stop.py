"""An operator stop ends the route even when it lands as a command completes.

The supervisor aborts a route from a watcher by cancelling the route's task; the abort must
hold however the cancellation fares (docs/routing-supervisor.md, aborts): no command leaves
after it.
"""

from __future__ import annotations

import asyncio
from collections.abc import Coroutine
from typing import Any, cast

import pytest

from services.routing_supervisor.app import Supervisor
from services.routing_supervisor.route import Abort
from services.routing_supervisor.settings import Settings
from shared import keys
from shared.abort_reasons import AbortReason
from shared.bus_endpoints import Subscription
from shared.messages import (
    CommandStatus,
    GripperCommand,
    MotionOutcome,
    OutcomeCause,
    RouteSummary,
    StopCommand,
)
from shared.runtime import ServiceContext
from shared.testing.fake_clock import FakeClock
from shared.testing.memory_bus import InMemoryBus

CELL = "t"
GRIPPER_KEY = keys.topic("robot.cmd.gripper").key(CELL)
OUTCOME_KEY = keys.topic("robot.outcome").key(CELL)
STOP_KEY = keys.topic("robot.cmd.stop").key(CELL)


def _supervisor() -> tuple[Supervisor, InMemoryBus]:
    """The supervisor on an in-memory bus; the bus returned is the test's own session."""
    clock = FakeClock()
    bus = InMemoryBus(clock)
    settings = Settings(cell=CELL)
    ctx = ServiceContext("routing_supervisor", settings, bus, clock, clock.monotonic())
    return Supervisor(ctx, settings), bus.peer()


def _as_route(body: Coroutine[Any, Any, None]) -> asyncio.Task[RouteSummary]:
    """Run `body` as the supervisor's route task (the watchers cancel that task)."""
    return cast("asyncio.Task[RouteSummary]", asyncio.create_task(body))


def _completed(command_id: int) -> MotionOutcome:
    return MotionOutcome(
        command_id=command_id,
        kind="gripper",
        status=CommandStatus.COMPLETED,
        cause=OutcomeCause.COMPLETED,
    )


async def _grippers(bus: InMemoryBus, sent: Subscription[GripperCommand]) -> list[int]:
    """The command ids of every gripper command sent so far."""
    await bus.settled()
    got = []
    while (m := sent.try_recv()) is not None:
        got.append(m.command_id)
    return got


async def test_a_stop_as_a_command_completes_sends_no_further_command() -> None:
    sup, bus = _supervisor()
    link = sup.link
    sent = bus.subscribe(GRIPPER_KEY, GripperCommand, latest_only=False)

    async def two_gripper_commands() -> None:
        await link.gripper(0.01, 1.5)
        await link.gripper(0.02, 1.5)

    link.task = _as_route(two_gripper_commands())
    await sent.wait_received(1)  # the first command is out, its outcome awaited
    # The outcome and the stop arrive together: one turn of the loop sees both. The bus
    # delivers on the next turn; this task resumes right after it, before the route does.
    bus.publish(OUTCOME_KEY, _completed(1))
    await asyncio.sleep(0)
    assert link.outcomes.received == 1
    link.abort_now(Abort(AbortReason.OPERATOR_STOP, "operator: test"))
    with pytest.raises(Abort) as raised:
        await link.task
    assert raised.value.reason is AbortReason.OPERATOR_STOP
    assert await _grippers(bus, sent) == [1]
    assert link.take_pending_abort() is None  # reported once, not left to end the next route


async def test_a_stop_while_a_command_runs_ends_it_with_the_operator_stop() -> None:
    sup, bus = _supervisor()
    link = sup.link
    sent = bus.subscribe(GRIPPER_KEY, GripperCommand, latest_only=False)
    link.task = _as_route(link.gripper(0.01, 1.5))
    await sent.wait_received(1)
    link.abort_now(Abort(AbortReason.OPERATOR_STOP, "operator: test"))
    with pytest.raises(Abort) as raised:
        await link.task
    assert raised.value.reason is AbortReason.OPERATOR_STOP
    assert await _grippers(bus, sent) == [1]


async def test_the_supervisors_own_stops_are_not_an_operator_stop() -> None:
    sup, bus = _supervisor()
    bus.publish(STOP_KEY, StopCommand(reason="held", source="routing_supervisor"))
    bus.publish(STOP_KEY, StopCommand(reason="test", source="operator"))
    sup.link.task = _as_route(asyncio.sleep(10))
    watcher = asyncio.create_task(sup.watch_stops())
    with pytest.raises(asyncio.CancelledError):
        await sup.link.task
    watcher.cancel()
    pending = sup.link.take_pending_abort()
    assert pending is not None
    assert pending.reason is AbortReason.OPERATOR_STOP
    assert pending.detail == "operator: test"
