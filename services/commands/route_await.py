"""Routing on a cell that is up: send a RouteStart, await its RouteSummary.

Shared by `cableroute route` (on a cell of its own) and `cableroute start` (on the cell
`up` brought up). Statuses go to a callback meanwhile (the live status line, fault tests).
A supervisor that dies mid-route ends it as aborted: nobody else can say how it ended.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from asyncio import FIRST_COMPLETED
from collections.abc import Awaitable, Callable

import numpy as np

from shared import keys
from shared.abort_reasons import AbortReason
from shared.bus import ZenohBus
from shared.bus_endpoints import Subscription
from shared.messages import (
    MotionStatus,
    RobotState,
    RouteStart,
    RouteSummary,
    RoutingStatus,
    SimTruth,
)
from shared.scene import Scene

SUBSCRIBERS_TIMEOUT_S = 30.0  # for the routing supervisor to be subscribed to cmd/start
TRUTH_AFTER_S = 5.0  # for one simulated truth after the summary


async def route_on(
    bus: ZenohBus,
    cell: str,
    scene: Scene,
    strategy: str,
    *,
    timeout_s: float,
    on_status: Callable[[ZenohBus, RoutingStatus], None] | None = None,
    before_start: Callable[[], Awaitable[None]] | None = None,
    recovery: bool = True,
) -> tuple[RouteSummary, SimTruth | None]:
    """Route `scene` on `cell` (its router is `bus`'s): the summary and the last simulated
    truth after it (None on a cell that publishes none). `before_start` runs once the
    supervisor listens, before the RouteStart is sent; `recovery` False: abort where the
    route would recover."""
    summaries = bus.subscribe(
        keys.topic("routing.summary").key(cell), RouteSummary, latest_only=False
    )
    statuses = bus.subscribe(
        keys.topic("routing.status").key(cell), RoutingStatus, latest_only=True
    )
    truth = bus.subscribe(keys.topic("sim.truth").key(cell), SimTruth, latest_only=True)
    start_key = keys.topic("routing.cmd.start").key(cell)
    await bus.wait_for_subscribers(start_key, RouteStart, timeout_s=SUBSCRIBERS_TIMEOUT_S)
    if before_start is not None:
        await before_start()
    route_id = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    bus.publish(
        start_key,
        RouteStart(
            route_id=route_id,
            scene=scene,
            strategy="local-only" if strategy == "local-only" else "field",
            recovery=recovery,
        ),
    )
    summary = await _await_summary(bus, cell, route_id, summaries, statuses, timeout_s, on_status)
    if truth.received:
        await asyncio.wait_for(truth.wait_received(truth.received + 1), TRUTH_AFTER_S)
    return summary, truth.last


async def _robot_still(robot: Subscription[RobotState], *, timeout_s: float) -> None:
    """Wait until the robot gateway reports the robot not moving (at most `timeout_s`)."""

    async def still() -> None:
        while robot.last is None or robot.last.status is MotionStatus.MOVING:
            await robot.wait_received(robot.received + 1)

    with contextlib.suppress(TimeoutError):
        await asyncio.wait_for(still(), timeout_s)


def _supervisor_lost(route_id: str) -> RouteSummary:
    """The summary of a route whose supervisor went away before it could say how it ended."""
    return RouteSummary(
        route_id=route_id,
        outcome="aborted",
        cause=AbortReason.SERVICE_MISSING,
        reason=f"{AbortReason.SERVICE_MISSING}: the routing supervisor went away mid-route",
        clips_inserted=(),
        collisions=0,
        max_bending_strain=0.0,
        steps=0,
        compute_s=0.0,
        motion_s=0.0,
        executed_path_m=np.zeros((0, 3)),
    )


async def _await_summary(
    bus: ZenohBus,
    cell: str,
    route_id: str,
    summaries: Subscription[RouteSummary],
    statuses: Subscription[RoutingStatus],
    timeout_s: float,
    on_status: Callable[[ZenohBus, RoutingStatus], None] | None,
) -> RouteSummary:
    """The route's summary; statuses go to `on_status` meanwhile. A supervisor that dies
    mid-route ends it as aborted (nobody else can say how it ended)."""
    supervisor = bus.watch_alive(keys.alive(cell, keys.ROUTING_SUPERVISOR))
    robot = bus.subscribe(keys.topic("robot.state").key(cell), RobotState, latest_only=True)
    deadline = asyncio.get_running_loop().time() + timeout_s
    while True:
        left = deadline - asyncio.get_running_loop().time()
        if left <= 0:
            raise TimeoutError(f"no route summary within {timeout_s} s")
        got = await _next_of(summaries, statuses, min(left, 0.1))
        if got is None:
            if not supervisor.alive:
                await _robot_still(robot, timeout_s=2.0)  # the gateway's deadman stops it
                return _supervisor_lost(route_id)
        elif isinstance(got, RoutingStatus):
            if on_status is not None:
                on_status(bus, got)
        elif got.route_id == route_id:
            return got


async def _next_of(
    summaries: Subscription[RouteSummary],
    statuses: Subscription[RoutingStatus],
    timeout_s: float,
) -> RouteSummary | RoutingStatus | None:
    """The next summary, or else the next status, whichever comes first (None: neither
    within `timeout_s`). A summary is never lost: one received is always returned."""
    pending = summaries.try_recv()
    if pending is not None:
        return pending
    a = asyncio.ensure_future(summaries.recv())
    b = asyncio.ensure_future(statuses.recv())
    try:
        done, _ = await asyncio.wait({a, b}, timeout=timeout_s, return_when=FIRST_COMPLETED)
    finally:
        a.cancel()
        b.cancel()
    if a in done:
        if b in done:  # keep nothing lost: a status is only a progress report
            b.result()
        return a.result()
    if b in done:
        return b.result()
    return None
