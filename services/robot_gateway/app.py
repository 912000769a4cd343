"""The robot gateway: the only process that moves the robot.

It streams the measured state (as fast as the driver measures, 250 Hz on EGM), executes
motion and gripper commands after checking them against its own limits, and stops the
robot on its own — independent of the supervisor — when:
- an operator stop arrives (`robot_gateway/cmd/stop`);
- the supervisor's heartbeat is `deadman_s` old while moving (deadman): checked at each
  sample and, on a timer of its own, at the instant the newest heartbeat turns that old;
- the measured TCP leaves the planned path by more than `max_deviation_m`;
- the driver goes silent for `sample_timeout_s` or reports a fault (refusing every command
  until the controller reports the fault cleared);
- the service stops (in `finally`).
Every command ends in exactly one `MotionOutcome` on `robot_gateway/outcome`.
"""

from __future__ import annotations

import asyncio
import collections
import logging
import math
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np

from services.robot_gateway.drivers.base import PathCommand, RobotDriver, RobotSample
from services.robot_gateway.drivers.sim import SimRobotDriver
from services.robot_gateway.safety import Limits, check_motion, distance_to_polyline_m
from services.robot_gateway.settings import Settings
from shared import keys
from shared.bus_endpoints import Subscription
from shared.cell_config import load_cell
from shared.errors import DriverError
from shared.messages import (
    CollisionEvent,
    CommandStatus,
    GripperCommand,
    GripperPart,
    Health,
    Message,
    MotionOutcome,
    MotionRequest,
    MotionStatus,
    OutcomeCause,
    Pose,
    RobotState,
    SolidKind,
    StopCommand,
)
from shared.runtime import ServiceContext, service_main

log = logging.getLogger("cableroute.robot_gateway")
M = TypeVar("M", bound=Message)

_STATUS_OF = {  # the status of an outcome other than a halt (any other cause: REJECTED)
    OutcomeCause.ACCEPTED: CommandStatus.ACCEPTED,
    OutcomeCause.COMPLETED: CommandStatus.COMPLETED,
    OutcomeCause.FORCE_LIMIT: CommandStatus.COMPLETED,
    OutcomeCause.GRIPPER_TIMEOUT: CommandStatus.FAULT,
    OutcomeCause.REPLACED: CommandStatus.STOPPED,
}
_QUIET = (CommandStatus.COMPLETED, CommandStatus.ACCEPTED)  # logged at INFO, the rest WARNING


@dataclass
class _Motion:
    motion_id: int
    polyline_m: np.ndarray  # the TCP start and every goal position, (n + 1, 3)
    final_m: np.ndarray
    started_s: float
    seen_moving: bool = False
    travelled_m: float = 0.0
    last_m: np.ndarray | None = None


@dataclass
class _Gripper:
    command_id: int
    target_m: float
    started_s: float
    last_opening_m: float | None = None
    steady_since_s: float | None = None


@dataclass
class Gateway:
    """The gateway's state and logic; `app.run` wires it to the bus and a driver."""

    ctx: ServiceContext
    driver: RobotDriver
    settings: Settings
    supervisor_heartbeat: Subscription[Health]
    limits: Limits = field(init=False)
    sample: RobotSample | None = None
    sample_s: float | None = None
    status: MotionStatus = MotionStatus.IDLE
    motion: _Motion | None = None
    gripper: _Gripper | None = None
    fault: str | None = None
    fault_cause: OutcomeCause = OutcomeCause.ROBOT_FAULT  # LINK_LOST: the link timed out
    touching: set[tuple[GripperPart, SolidKind, int]] = field(default_factory=set)
    cancelled: collections.deque[int] = field(default_factory=lambda: collections.deque(maxlen=64))

    def __post_init__(self) -> None:
        s = self.settings
        self.limits = Limits(
            s.workspace_min_m,
            s.workspace_max_m,
            s.max_speed_m_s,
            s.max_deviation_m,
            s.max_data_age_s,
            s.max_start_offset_m,
        )
        cell = s.cell
        self._state_key = keys.topic("robot.state").key(cell)
        self._outcome_key = keys.topic("robot.outcome").key(cell)
        self._collision_key = keys.topic("robot.collision").key(cell)

    def _outcome(
        self,
        command_id: int,
        kind: str,
        status: CommandStatus,
        cause: OutcomeCause,
        reason: str = "",
        travelled_m: float = 0.0,
        stopped_by: str | None = None,
    ) -> None:
        final = None
        if self.sample is not None:
            final = Pose.of(self.sample.tcp_position_m, self.sample.tcp_orientation_wxyz)
        self.ctx.bus.publish(
            self._outcome_key,
            MotionOutcome(
                command_id=command_id,
                kind=kind,
                status=status,
                cause=cause,
                stopped_by=stopped_by,
                reason=reason,
                travelled_m=travelled_m,
                final_tcp=final,
            ),
        )
        level = logging.INFO if status in _QUIET else logging.WARNING
        log.log(
            level,
            "command %s",
            status.value,
            extra={"command_id": command_id, "kind": kind, "cause": cause, "reason": reason},
        )

    def _ended(self, command_id: int, kind: str, cause: OutcomeCause, reason: str = "") -> None:
        """An outcome other than a halt: refused, unless `cause` says started, done or failed."""
        self._outcome(
            command_id, kind, _STATUS_OF.get(cause, CommandStatus.REJECTED), cause, reason
        )

    async def stop_motion(
        self,
        cause: OutcomeCause,
        reason: str,
        status: MotionStatus = MotionStatus.STOPPED,
        stopped_by: str | None = None,
    ) -> None:
        """Halt the robot and end the current motion as STOPPED for `cause`."""
        await self.driver.halt()
        if self.motion is not None:
            m, self.motion = self.motion, None
            halted = CommandStatus.STOPPED
            self._outcome(m.motion_id, "motion", halted, cause, reason, m.travelled_m, stopped_by)
        self.status = status
        log.warning("robot stopped", extra={"reason": reason})

    async def on_sample(self, sample: RobotSample, now_s: float) -> None:
        """Check one measurement against every limit, then publish the state."""
        self.sample, self.sample_s = sample, now_s
        if sample.fault is not None and self.fault is None:
            cause = OutcomeCause.LINK_LOST if sample.link_lost else OutcomeCause.ROBOT_FAULT
            self.fault, self.fault_cause = sample.fault, cause
            await self.stop_motion(cause, f"robot fault: {sample.fault}", MotionStatus.FAULT)
            self.ctx.set_health(False, f"robot fault: {sample.fault}")
        elif sample.fault is None and self.fault is not None:
            log.warning("robot fault cleared", extra={"fault": self.fault})
            self.fault = None  # the controller says it is fine again (e.g. EGM restarted)
            self.status = MotionStatus.IDLE
        self._report_contacts(sample)
        m = self.motion
        if m is not None:
            await self._supervise_motion(m, sample, now_s)
        g = self.gripper
        if g is not None:
            self._supervise_gripper(g, sample, now_s)
        self.ctx.bus.publish(
            self._state_key,
            RobotState(
                tcp=Pose.of(sample.tcp_position_m, sample.tcp_orientation_wxyz),
                joints_rad=sample.joints_rad,
                status=self.status,
                gripper_opening_m=max(sample.gripper_opening_m, 0.0),
                motion_id=None if self.motion is None else self.motion.motion_id,
                fault=self.fault,
            ),
            reliable=False,
        )

    async def _supervise_motion(self, m: _Motion, sample: RobotSample, now_s: float) -> None:
        pos = sample.tcp_position_m
        if m.last_m is not None:
            m.travelled_m += float(np.linalg.norm(pos - m.last_m))
        m.last_m = pos
        deviation = distance_to_polyline_m(m.polyline_m, pos)
        if deviation > self.settings.max_deviation_m:
            off = f"TCP {deviation * 1000:.1f} mm off the planned path"
            await self.stop_motion(OutcomeCause.OFF_PATH, off)
            return
        if await self.check_deadman(self.ctx.clock.monotonic()):
            return
        if sample.moving:
            m.seen_moving = True
            return
        at_goal = float(np.linalg.norm(pos - m.final_m)) < 2e-3
        if m.seen_moving or at_goal:
            self.motion = None
            self.status = MotionStatus.IDLE
            done = CommandStatus.COMPLETED
            self._outcome(m.motion_id, "motion", done, OutcomeCause.COMPLETED, "", m.travelled_m)
        elif now_s - m.started_s > self.settings.start_timeout_s:
            await self.stop_motion(OutcomeCause.NOT_STARTED, "the robot did not start moving")

    def _deadman_expires_s(self) -> float:
        """When the newest heartbeat turns `deadman_s` old (monotonic s; -inf if none)."""
        last_s = self.supervisor_heartbeat.last_received_monotonic
        return -math.inf if last_s is None else last_s + self.settings.deadman_s

    async def check_deadman(self, now_s: float) -> bool:
        """Stop a running motion if the supervisor's heartbeat is `deadman_s` old; True if
        it did."""
        if self.motion is None or now_s < self._deadman_expires_s():
            return False
        beat_s = self.supervisor_heartbeat.age_s(now_s)
        why = f"deadman: supervisor silent for {beat_s:.3f} s"
        await self.stop_motion(OutcomeCause.DEADMAN, why)
        return True

    async def watch_deadman(self) -> None:
        """Check the deadman when the newest heartbeat turns `deadman_s` old (every
        `deadman_s` while it is stale), so a stop never waits for the next sample."""
        while True:
            now_s = self.ctx.clock.monotonic()
            await self.check_deadman(now_s)
            expires_s = self._deadman_expires_s()
            stale = expires_s <= now_s
            await self.ctx.clock.sleep_until(
                now_s + self.settings.deadman_s if stale else expires_s
            )

    def _supervise_gripper(self, g: _Gripper, sample: RobotSample, now_s: float) -> None:
        opening = sample.gripper_opening_m
        if abs(opening - g.target_m) <= self.settings.gripper_tolerance_m:
            self.gripper = None
            self._ended(g.command_id, "gripper", OutcomeCause.COMPLETED)
            return
        if g.last_opening_m is not None and abs(opening - g.last_opening_m) < 2e-5:
            g.steady_since_s = g.steady_since_s if g.steady_since_s is not None else now_s
        else:
            g.steady_since_s = None
        g.last_opening_m = opening
        settled = g.steady_since_s is not None and (
            now_s - g.steady_since_s >= self.settings.gripper_settle_s
        )
        if settled and now_s - g.started_s >= self.settings.gripper_settle_s:
            self.gripper = None  # blocked by the cable: the force limit holds it there
            at = f"stopped at {opening * 1000:.2f} mm (force limit)"
            self._ended(g.command_id, "gripper", OutcomeCause.FORCE_LIMIT, at)
        elif now_s - g.started_s > self.settings.gripper_timeout_s:
            self.gripper = None
            self._ended(g.command_id, "gripper", OutcomeCause.GRIPPER_TIMEOUT, "gripper timed out")

    def _report_contacts(self, sample: RobotSample) -> None:
        now = {(c.body, c.solid, c.solid_index) for c in sample.contacts}
        for c in sample.contacts:
            if (c.body, c.solid, c.solid_index) not in self.touching:
                self.ctx.bus.publish(
                    self._collision_key,
                    CollisionEvent(
                        body=c.body,
                        solid=c.solid,
                        solid_index=c.solid_index,
                        position_m=c.position_m,
                        depth_m=max(c.depth_m, 0.0),
                        force_n=max(c.force_n, 0.0),
                    ),
                )
                log.warning(
                    "collision", extra={"body": c.body, "solid": c.solid, "index": c.solid_index}
                )
        self.touching = now

    async def on_motion(self, req: MotionRequest) -> None:
        """Check a motion request against the limits and start it, or refuse it."""
        if self.fault is not None:
            self._ended(req.motion_id, "motion", self.fault_cause, f"fault: {self.fault}")
            return
        if req.motion_id in self.cancelled:
            self._ended(req.motion_id, "motion", OutcomeCause.CANCELLED, "stopped before it ran")
            return
        if self.motion is not None:
            self._ended(req.motion_id, "motion", OutcomeCause.BUSY, "busy: a motion runs")
            return
        sample, sample_s = self.sample, self.sample_s
        now = self.ctx.clock.monotonic()
        if sample is None or sample_s is None or now - sample_s > self.settings.sample_timeout_s:
            self._ended(req.motion_id, "motion", OutcomeCause.STALE_STATE, "no fresh robot state")
            return
        age_s = (self.ctx.clock.time_ns() - req.data_stamp_ns) / 1e9
        refusal = check_motion(
            req.positions_m, req.speed_limit_m_s, sample.tcp_position_m, age_s, self.limits
        )
        if refusal is not None:
            self._ended(req.motion_id, "motion", refusal.cause, refusal.detail)
            return
        self.motion = _Motion(
            req.motion_id,
            np.vstack([sample.tcp_position_m[None, :], req.positions_m]),
            np.asarray(req.positions_m[-1]),
            now,
        )
        self.status = MotionStatus.MOVING
        await self.driver.follow(
            PathCommand(req.motion_id, req.positions_m, req.orientations_wxyz, req.speed_limit_m_s)
        )
        self._ended(req.motion_id, "motion", OutcomeCause.ACCEPTED)

    async def on_gripper(self, cmd: GripperCommand) -> None:
        """Start a gripper motion (one at a time; a new one replaces the old)."""
        if self.fault is not None:
            self._ended(cmd.command_id, "gripper", self.fault_cause, f"fault: {self.fault}")
            return
        if self.gripper is not None:
            self._ended(self.gripper.command_id, "gripper", OutcomeCause.REPLACED, "replaced")
        self.gripper = _Gripper(cmd.command_id, cmd.opening_m, self.ctx.clock.monotonic())
        await self.driver.set_gripper(cmd.opening_m, cmd.max_force_n)

    async def on_stop(self, cmd: StopCommand) -> None:
        """Stop: halt now (a stop for one motion only while that motion runs)."""
        running = None if self.motion is None else self.motion.motion_id
        if cmd.motion_id is not None and cmd.motion_id != running:
            # Commands and stops travel on different keys: this stop may overtake its motion.
            # Remember it, so that motion is refused if it comes; never stop another one.
            self.cancelled.append(cmd.motion_id)
            log.info(
                "stop for a motion not running: it will not start",
                extra={"motion_id": cmd.motion_id, "running": running, "reason": cmd.reason},
            )
            return
        why = f"stop from {cmd.source}: {cmd.reason}"
        await self.stop_motion(OutcomeCause.STOP_COMMAND, why, stopped_by=cmd.source)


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
    gw = Gateway(ctx, driver, settings, beat)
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
