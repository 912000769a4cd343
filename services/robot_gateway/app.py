"""The robot gateway: the only process that moves the robot.

It streams the measured state (as fast as the driver measures, 250 Hz on EGM) and executes
motion and gripper commands (`gateway.Gateway`, which says when it stops the robot on its
own); here it is wired to the bus and a driver. It also stops the robot when the driver goes
silent for `sample_timeout_s` or loses the device, and when the service stops (in `finally`).
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Awaitable, Callable
from typing import TypeVar

from services.robot_gateway.drivers.base import RobotDriver
from services.robot_gateway.drivers.sim import SimRobotDriver
from services.robot_gateway.gateway import Gateway
from services.robot_gateway.settings import Settings
from shared import keys
from shared.bus_endpoints import Subscription
from shared.cell_config import load_cell
from shared.errors import DriverError
from shared.messages import (
    GripperCommand,
    Health,
    Message,
    MotionKeepAlive,
    MotionRequest,
    MotionStatus,
    OutcomeCause,
    StopCommand,
)
from shared.runtime import ServiceContext, service_main

log = logging.getLogger("cableroute.robot_gateway")
M = TypeVar("M", bound=Message)


def make_driver(ctx: ServiceContext, settings: Settings) -> tuple[RobotDriver, Settings]:
    """The driver the cell file asks for (the simulated cell without one), and the settings
    with the cell file's workspace box."""
    if settings.cell_file is None:
        return SimRobotDriver(ctx.bus, settings.cell), settings
    cell = load_cell(settings.cell_file)
    settings = settings.model_copy(
        update={"workspace_min_m": cell.workspace.min_m, "workspace_max_m": cell.workspace.max_m}
    )
    if cell.robot.driver == "abb":
        from services.robot_gateway.drivers.abb import abb_driver_from_cell

        return abb_driver_from_cell(cell.robot), settings
    return SimRobotDriver(ctx.bus, settings.cell), settings


async def _samples(gw: Gateway) -> None:
    while True:
        try:
            sample = await asyncio.wait_for(gw.driver.next_sample(), gw.settings.sample_timeout_s)
        except TimeoutError:
            if gw.status is MotionStatus.MOVING or gw.motion is not None:
                await gw.stop_motion(OutcomeCause.STALE_STATE, "robot state stale: driver silent")
            gw.ctx.set_health(False, "robot state stale")
            continue
        except DriverError as exc:
            # The device is lost (e.g. the EGM stream stopped): stop, say why, keep
            # listening; the driver holds the robot where it is if the stream comes back.
            if gw.motion is not None or gw.status is MotionStatus.MOVING:
                cause = OutcomeCause.DEVICE_LOST
                await gw.stop_motion(cause, f"robot state stale: {exc}", MotionStatus.FAULT)
            gw.ctx.set_health(False, f"driver: {exc}")
            await asyncio.sleep(gw.settings.sample_timeout_s / 4)
            continue
        if gw.fault is None:
            gw.ctx.set_health(True)
        await gw.on_sample(sample, gw.ctx.clock.monotonic())


async def run_gateway(ctx: ServiceContext, driver: RobotDriver) -> None:
    """The gateway's tasks, with the robot stopped in `finally`."""
    settings = ctx.settings
    if not isinstance(settings, Settings):
        raise TypeError("robot_gateway needs its own Settings")
    cell = settings.cell
    bus = ctx.bus
    motions = bus.subscribe(
        keys.topic("robot.cmd.motion").key(cell), MotionRequest, latest_only=False
    )
    grippers = bus.subscribe(
        keys.topic("robot.cmd.gripper").key(cell), GripperCommand, latest_only=False
    )
    stops = bus.subscribe(keys.topic("robot.cmd.stop").key(cell), StopCommand, latest_only=False)
    beat = bus.subscribe(
        keys.heartbeat(keys.ROUTING_SUPERVISOR).key(cell), Health, latest_only=True
    )
    alive = bus.subscribe(
        keys.topic("routing.keepalive").key(cell), MotionKeepAlive, latest_only=True
    )
    gw = Gateway(ctx, driver, settings, beat, alive)
    try:
        await driver.open()
    except DriverError as exc:
        log.error("driver failed to open", extra={"error": str(exc)})
        raise
    try:
        ctx.ready()
        async with asyncio.TaskGroup() as tg:
            tg.create_task(_samples(gw))
            tg.create_task(gw.watch_deadman())
            tg.create_task(gw.watch_keepalives())
            tg.create_task(_each(motions, gw.on_motion))
            tg.create_task(_each(grippers, gw.on_gripper))
            tg.create_task(_each(stops, gw.on_stop))
    finally:
        await driver.close()


async def _each(sub: Subscription[M], handle: Callable[[M], Awaitable[None]]) -> None:
    while True:
        await handle(await sub.recv())


async def run(ctx: ServiceContext) -> None:
    """Entry of the service runtime."""
    settings = ctx.settings
    if not isinstance(settings, Settings):
        raise TypeError("robot_gateway needs its own Settings")
    driver, settings = make_driver(ctx, settings)
    ctx.settings = settings
    await run_gateway(ctx, driver)


def main(argv: list[str] | None = None) -> None:
    """Entry point of `python -m services.robot_gateway`."""
    service_main(Settings, run, argv)
