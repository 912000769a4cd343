"""What the robot gateway publishes: the measured state, each command's outcome, and a
collision event for each contact that begins."""

from __future__ import annotations

import logging

from services.robot_gateway.drivers.base import RobotSample
from shared import keys
from shared.messages import (
    CollisionEvent,
    CommandStatus,
    GripperPart,
    MotionOutcome,
    MotionStatus,
    OutcomeCause,
    Pose,
    RobotState,
    SolidKind,
)
from shared.runtime import ServiceContext

log = logging.getLogger("cableroute.robot_gateway")

_STATUS_OF = {  # the status of an outcome other than a halt (any other cause: REJECTED)
    OutcomeCause.ACCEPTED: CommandStatus.ACCEPTED,
    OutcomeCause.COMPLETED: CommandStatus.COMPLETED,
    OutcomeCause.FORCE_LIMIT: CommandStatus.COMPLETED,
    OutcomeCause.GRIPPER_TIMEOUT: CommandStatus.FAULT,
    OutcomeCause.REPLACED: CommandStatus.STOPPED,
}
_QUIET = (CommandStatus.COMPLETED, CommandStatus.ACCEPTED)  # logged at INFO, the rest WARNING


class Reports:
    """Publishes on the gateway's `robot.state`, `robot.outcome` and `robot.collision`."""

    def __init__(self, ctx: ServiceContext, cell: str) -> None:
        self._ctx = ctx
        self._state_key = keys.topic("robot.state").key(cell)
        self._outcome_key = keys.topic("robot.outcome").key(cell)
        self._collision_key = keys.topic("robot.collision").key(cell)
        self._touching: set[tuple[GripperPart, SolidKind, int]] = set()

    def outcome(
        self,
        sample: RobotSample | None,
        command_id: int,
        kind: str,
        status: CommandStatus,
        cause: OutcomeCause,
        reason: str = "",
        travelled_m: float = 0.0,
        stopped_by: str | None = None,
    ) -> None:
        """How a command ended, with the TCP pose of the newest `sample` (if any)."""
        final = None
        if sample is not None:
            final = Pose.of(sample.tcp_position_m, sample.tcp_orientation_wxyz)
        self._ctx.bus.publish(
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

    def ended(
        self,
        sample: RobotSample | None,
        command_id: int,
        kind: str,
        cause: OutcomeCause,
        reason: str = "",
    ) -> None:
        """An outcome other than a halt: refused, unless `cause` says started, done or failed."""
        status = _STATUS_OF.get(cause, CommandStatus.REJECTED)
        self.outcome(sample, command_id, kind, status, cause, reason)

    def state(
        self, sample: RobotSample, status: MotionStatus, motion_id: int | None, fault: str | None
    ) -> None:
        """The measured state (latest only)."""
        self._ctx.bus.publish(
            self._state_key,
            RobotState(
                tcp=Pose.of(sample.tcp_position_m, sample.tcp_orientation_wxyz),
                joints_rad=sample.joints_rad,
                status=status,
                gripper_opening_m=max(sample.gripper_opening_m, 0.0),
                motion_id=motion_id,
                fault=fault,
            ),
            reliable=False,
        )

    def contacts(self, sample: RobotSample) -> None:
        """A `CollisionEvent` for each contact in `sample` that the previous one lacked."""
        now = {(c.body, c.solid, c.solid_index) for c in sample.contacts}
        for c in sample.contacts:
            if (c.body, c.solid, c.solid_index) not in self._touching:
                self._ctx.bus.publish(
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
        self._touching = now
