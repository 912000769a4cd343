"""A routing supervisor whose motion loop hangs while its heartbeat goes on: a test double,
run as its own process in place of the supervisor (`python -m tests.faults.hung_supervisor`).

It runs in the service runtime with the supervisor's settings and name, so its heartbeat
(50 Hz, a task of the runtime), health and liveliness are the supervisor's. On each
`RouteStart` it sends one straight motion up from the measured TCP and, from the coroutine
that awaits it, keeps it alive with the supervisor's own `KeepAlive` until the robot state
shows the TCP `MOVED_M` on its way; then that coroutine hangs (awaits an event nothing
sets): no keep-alive, no outcome awaited, no stop, while the heartbeat goes on.
"""

from __future__ import annotations

import asyncio
import logging

import numpy as np

from services.routing_supervisor.robot_link import KeepAlive
from services.routing_supervisor.settings import Settings
from shared import keys
from shared.bus_endpoints import Subscription
from shared.messages import MotionRequest, RobotState, RouteStart
from shared.runtime import ServiceContext, service_main

log = logging.getLogger("cableroute.hung_supervisor")

SPEED_M_S = 0.05
MOTION_M = 0.025  # 0.5 s at SPEED_M_S: the stop (about 0.1 s after the hang) lands inside it
SPACING_M = 0.005
MOVED_M = 0.001  # the TCP this far from its start: the robot is moving, the loop hangs


async def move_then_hang(
    ctx: ServiceContext, robot: Subscription[RobotState], motion_id: int
) -> None:
    """Send motion `motion_id`, keep it alive until the robot moves, then hang for good."""
    s = ctx.settings
    if not isinstance(s, Settings):
        raise TypeError("the hung supervisor needs the supervisor's Settings")
    cell = s.cell
    start = await robot.recv()
    start_m = start.tcp.position_m
    steps = round(MOTION_M / SPACING_M)
    up_m = np.arange(1, steps + 1)[:, None] * SPACING_M * np.array([[0.0, 0.0, 1.0]])
    req = MotionRequest(
        motion_id=motion_id,
        positions_m=start_m + up_m,
        orientations_wxyz=np.tile(start.tcp.orientation_wxyz, (steps, 1)),
        speed_limit_m_s=SPEED_M_S,
        data_stamp_ns=start.stamp_ns,
    )
    ctx.bus.publish(keys.topic("robot.cmd.motion").key(cell), req)
    alive = KeepAlive(
        ctx.bus,
        keys.topic("routing.keepalive").key(cell),
        motion_id,
        s.keepalive_period_s,
        ctx.clock.monotonic(),
    )
    while True:
        wait_s = alive.beat(ctx.clock.monotonic())
        try:
            async with asyncio.timeout(wait_s):
                state = await robot.recv()
        except TimeoutError:
            continue
        moved_m = float(np.linalg.norm(state.tcp.position_m - start_m))
        if state.motion_id == motion_id and moved_m >= MOVED_M:
            break
    log.warning("motion loop hangs", extra={"motion_id": motion_id})
    await asyncio.Event().wait()


async def run(ctx: ServiceContext) -> None:
    """Wait for the gateway, then move and hang once per `RouteStart`."""
    cell = ctx.settings.cell
    bus = ctx.bus
    starts = bus.subscribe(keys.topic("routing.cmd.start").key(cell), RouteStart, latest_only=False)
    robot = bus.subscribe(keys.topic("robot.state").key(cell), RobotState, latest_only=True)
    await bus.wait_for_subscribers(keys.topic("robot.cmd.motion").key(cell), MotionRequest)
    await robot.wait_received(1)
    ctx.ready()
    motion_id = 0
    async with asyncio.TaskGroup() as tg:
        while True:
            start = await starts.recv()
            motion_id += 1
            log.info("moving", extra={"route_id": start.route_id, "motion_id": motion_id})
            tg.create_task(move_then_hang(ctx, robot, motion_id))


if __name__ == "__main__":
    service_main(Settings, run)
