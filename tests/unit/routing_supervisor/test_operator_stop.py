"""An operator stop ends the route even when it lands as a command completes.

The supervisor aborts a route from a watcher by cancelling the route's task; the abort must
hold however the cancellation fares (docs/routing-supervisor.md, aborts): no command leaves
after it.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Coroutine
from typing import Any, cast

import pytest

from services.routing_supervisor.app import Supervisor
from services.routing_supervisor.route import Abort
from services.routing_supervisor.settings import Settings
from shared.abort_reasons import AbortReason
from shared.bus import BusCounters, Presence, RateLimitedLog, Subscription, ZenohBus
from shared.clock import SystemClock
from shared.messages import (
    CommandStatus,
    GripperCommand,
    Message,
    MotionOutcome,
    OutcomeCause,
    RouteSummary,
    StopCommand,
)
from shared.runtime import ServiceContext


class _Bus:
    """Hands out subscriptions the test feeds, records what is published."""

    def __init__(self) -> None:
        self.sent: list[Message] = []
        self.commanded = asyncio.Event()

    def subscribe(
        self, key: str, model: type[Any], *, latest_only: bool, depth: int = 64
    ) -> Subscription[Any]:
        log = RateLimitedLog(logging.getLogger(__name__))
        return Subscription(key, model, latest_only, depth, BusCounters(), log)

    def watch_alive(self, key_expr: str) -> Presence:
        del key_expr
        return Presence()

    def publish(self, key: str, message: Message, *, reliable: bool = True) -> Message:
        del key, reliable
        self.sent.append(message)
        if isinstance(message, GripperCommand):
            self.commanded.set()
        return message


def _supervisor() -> tuple[Supervisor, _Bus]:
    bus, clock = _Bus(), SystemClock()
    settings = Settings(cell="t")
    ctx = ServiceContext(
        "routing_supervisor", settings, cast(ZenohBus, bus), clock, clock.monotonic()
    )
    return Supervisor(ctx, settings), bus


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


def _grippers(bus: _Bus) -> list[int]:
    return [m.command_id for m in bus.sent if isinstance(m, GripperCommand)]


async def test_a_stop_as_a_command_completes_sends_no_further_command() -> None:
    sup, bus = _supervisor()
    link = sup.link

    async def two_gripper_commands() -> None:
        await link.gripper(0.01, 1.5)
        await link.gripper(0.02, 1.5)

    link.task = _as_route(two_gripper_commands())
    await bus.commanded.wait()  # the first command is out, its outcome awaited
    # The outcome and the stop arrive together: one turn of the loop sees both.
    link.outcomes.inject(_completed(1), sup.inputs.now())
    link.abort_now(Abort(AbortReason.OPERATOR_STOP, "operator: test"))
    with pytest.raises(Abort) as raised:
        await link.task
    assert raised.value.reason is AbortReason.OPERATOR_STOP
    assert _grippers(bus) == [1]
    assert link.take_pending_abort() is None  # reported once, not left to end the next route


async def test_a_stop_while_a_command_runs_ends_it_with_the_operator_stop() -> None:
    sup, bus = _supervisor()
    link = sup.link
    link.task = _as_route(link.gripper(0.01, 1.5))
    await bus.commanded.wait()
    link.abort_now(Abort(AbortReason.OPERATOR_STOP, "operator: test"))
    with pytest.raises(Abort) as raised:
        await link.task
    assert raised.value.reason is AbortReason.OPERATOR_STOP
    assert _grippers(bus) == [1]


async def test_the_supervisors_own_stops_are_not_an_operator_stop() -> None:
    sup, _ = _supervisor()
    now = sup.inputs.now()
    sup.stop_sub.inject(StopCommand(reason="held", source="routing_supervisor"), now)
    sup.stop_sub.inject(StopCommand(reason="test", source="operator"), now)
    sup.link.task = _as_route(asyncio.sleep(10))
    watcher = asyncio.create_task(sup.watch_stops())
    with pytest.raises(asyncio.CancelledError):
        await sup.link.task
    watcher.cancel()
    pending = sup.link.take_pending_abort()
    assert pending is not None
    assert pending.reason is AbortReason.OPERATOR_STOP
    assert pending.detail == "operator: test"
