"""The robot gateway's state and decisions: it executes motion and gripper commands after
checking them against its own limits, and stops the robot on its own when:
- an operator stop arrives (`robot_gateway/cmd/stop`);
- the supervisor's heartbeat is `deadman_s` old while moving (deadman), or no keep-alive
  naming the running motion has come for `deadman_s` since it started or since the last
  one (the motion's deadman): checked at each sample and, on a timer of its own, at the
  instant either turns that old (docs/robot-gateway.md);
- the measured TCP leaves the planned path by more than `max_deviation_m`;
- the driver reports a fault (refusing every command until the controller reports the
  fault cleared).
Every command ends in exactly one `MotionOutcome` on `robot_gateway/outcome`.
"""

from __future__ import annotations

import collections
import logging
import math
from dataclasses import dataclass, field

import numpy as np

from services.robot_gateway.drivers.base import PathCommand, RobotDriver, RobotSample
from services.robot_gateway.reports import Reports
from services.robot_gateway.safety import Limits, check_motion
from services.robot_gateway.settings import Settings
from services.robot_gateway.tracking import (
    GripperTrack,
    GripperVerdict,
    MotionTrack,
    MotionVerdict,
)
from shared.bus_endpoints import Subscription
from shared.messages import (
    CommandStatus,
    GripperCommand,
    Health,
    MotionKeepAlive,
    MotionRequest,
    MotionStatus,
    OutcomeCause,
    StopCommand,
)
from shared.runtime import ServiceContext

log = logging.getLogger("cableroute.robot_gateway")


@dataclass
class Gateway:
    """The gateway's state and logic; `app.run` wires it to the bus and a driver."""

    ctx: ServiceContext
    driver: RobotDriver
    settings: Settings
    supervisor_heartbeat: Subscription[Health]
    motion_keepalive: Subscription[MotionKeepAlive]  # latest only
    limits: Limits = field(init=False)
    reports: Reports = field(init=False)
    sample: RobotSample | None = None
    sample_s: float | None = None
    status: MotionStatus = MotionStatus.IDLE
    motion: MotionTrack | None = None
    gripper: GripperTrack | None = None
    fault: str | None = None
    fault_cause: OutcomeCause = OutcomeCause.ROBOT_FAULT  # LINK_LOST: the link timed out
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
        self.reports = Reports(self.ctx, s.cell)

    def _ended(self, command_id: int, kind: str, cause: OutcomeCause, reason: str = "") -> None:
        self.reports.ended(self.sample, command_id, kind, cause, reason)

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
            self.reports.outcome(
                self.sample,
                m.motion_id,
                "motion",
                CommandStatus.STOPPED,
                cause,
                reason,
                m.travelled_m,
                stopped_by,
            )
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
        self.reports.contacts(sample)
        if self.motion is not None:
            await self._supervise_motion(self.motion, sample, now_s)
        if self.gripper is not None:
            self._supervise_gripper(self.gripper, sample, now_s)
        motion_id = None if self.motion is None else self.motion.motion_id
        self.reports.state(sample, self.status, motion_id, self.fault)

    async def _supervise_motion(self, m: MotionTrack, sample: RobotSample, now_s: float) -> None:
        pos = sample.tcp_position_m
        deviation = m.advance(pos)
        if deviation > self.settings.max_deviation_m:
            off = f"TCP {deviation * 1000:.1f} mm off the planned path"
            await self.stop_motion(OutcomeCause.OFF_PATH, off)
            return
        if await self.check_deadman(self.ctx.clock.monotonic()):
            return
        verdict = m.settle(sample.moving, pos, now_s, self.settings.start_timeout_s)
        if verdict is MotionVerdict.COMPLETED:
            self.motion = None
            self.status = MotionStatus.IDLE
            self.reports.outcome(
                self.sample,
                m.motion_id,
                "motion",
                CommandStatus.COMPLETED,
                OutcomeCause.COMPLETED,
                "",
                m.travelled_m,
            )
        elif verdict is MotionVerdict.NOT_STARTED:
            await self.stop_motion(OutcomeCause.NOT_STARTED, "the robot did not start moving")

    def _supervise_gripper(self, g: GripperTrack, sample: RobotSample, now_s: float) -> None:
        s = self.settings
        opening = sample.gripper_opening_m
        verdict = g.step(
            opening, now_s, s.gripper_tolerance_m, s.gripper_settle_s, s.gripper_timeout_s
        )
        if verdict is GripperVerdict.RUNNING:
            return
        self.gripper = None
        if verdict is GripperVerdict.REACHED:
            self._ended(g.command_id, "gripper", OutcomeCause.COMPLETED)
        elif verdict is GripperVerdict.BLOCKED:  # the force limit holds it on the cable
            at = f"stopped at {opening * 1000:.2f} mm (force limit)"
            self._ended(g.command_id, "gripper", OutcomeCause.FORCE_LIMIT, at)
        else:
            self._ended(g.command_id, "gripper", OutcomeCause.GRIPPER_TIMEOUT, "gripper timed out")

    def _deadman_expires_s(self) -> float:
        """When the newest heartbeat turns `deadman_s` old (monotonic s; -inf if none)."""
        last_s = self.supervisor_heartbeat.last_received_monotonic
        return -math.inf if last_s is None else last_s + self.settings.deadman_s

    def _keepalive_expires_s(self) -> float:
        """When the running motion's newest keep-alive (or its start) turns `deadman_s` old
        (monotonic s; inf while no motion runs)."""
        return math.inf if self.motion is None else self.motion.alive_s + self.settings.deadman_s

    def _take_keepalive(self, msg: MotionKeepAlive | None) -> None:
        """Hand a keep-alive just received, if it names the running motion, to it."""
        received_s = self.motion_keepalive.last_received_monotonic
        if msg is None or received_s is None or self.motion is None:
            return
        if msg.motion_id == self.motion.motion_id:
            self.motion.keep_alive(msg.seq, msg.stamp_ns, received_s)

    async def watch_keepalives(self) -> None:
        """Take each keep-alive as it comes (`check_deadman` takes one not yet taken)."""
        while True:
            self._take_keepalive(await self.motion_keepalive.recv())

    async def check_deadman(self, now_s: float) -> bool:
        """Stop a running motion if the supervisor's heartbeat is `deadman_s` old, or the
        motion's newest keep-alive is; True if it did."""
        if self.motion is None:
            return False
        self._take_keepalive(self.motion_keepalive.try_recv())
        if now_s >= self._deadman_expires_s():
            beat_s = self.supervisor_heartbeat.age_s(now_s)
            why = f"deadman: supervisor silent for {beat_s:.3f} s"
        elif now_s >= self._keepalive_expires_s():
            m = self.motion
            why = f"deadman: no keep-alive for motion {m.motion_id} for {now_s - m.alive_s:.3f} s"
        else:
            return False
        await self.stop_motion(OutcomeCause.DEADMAN, why)
        return True

    async def watch_deadman(self) -> None:
        """Check both deadmen when the newest heartbeat or keep-alive turns `deadman_s` old
        (every `deadman_s` while the heartbeat is stale), so a stop never waits for the next
        sample. A motion that starts meanwhile is due no earlier than this wake-up."""
        while True:
            now_s = self.ctx.clock.monotonic()
            await self.check_deadman(now_s)
            expires_s = min(self._deadman_expires_s(), self._keepalive_expires_s())
            stale = expires_s <= now_s
            await self.ctx.clock.sleep_until(
                now_s + self.settings.deadman_s if stale else expires_s
            )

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
        self.motion = MotionTrack(
            req.motion_id,
            np.vstack([sample.tcp_position_m[None, :], req.positions_m]),
            np.asarray(req.positions_m[-1]),
            now,
            req.stamp_ns,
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
        self.gripper = GripperTrack(cmd.command_id, cmd.opening_m, self.ctx.clock.monotonic())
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
