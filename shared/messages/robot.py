"""Robot state, motion requests and their outcome, gripper and stop commands."""

from __future__ import annotations

from enum import StrEnum
from typing import Annotated, ClassVar

from pydantic import Field, model_validator

from shared.arrays import F64Array, NdArray, Points3
from shared.messages.base import Message, Pose, QuaternionPath
from shared.messages.codes import (
    COMPLETED_CAUSES,
    GRIPPER_PART_PATTERN,
    GripperPart,
    OutcomeCause,
    SolidKind,
)


class MotionStatus(StrEnum):
    """What the robot is doing."""

    IDLE = "idle"
    MOVING = "moving"
    STOPPED = "stopped"  # halted by a stop, a deadman or a limit; needs a new command
    FAULT = "fault"


class RobotState(Message):
    """Measured robot state, streamed by the robot gateway (250 Hz, like EGM feedback)."""

    tcp: Pose
    joints_rad: Annotated[F64Array, NdArray("float64", shape=(None,))] | None = None
    status: MotionStatus
    gripper_opening_m: float = Field(ge=0)
    motion_id: int | None = Field(None, description="the motion being executed, if any")
    fault: str | None = None


class MotionRequest(Message):
    """A path of TCP goal poses, executed as linear moves at most at the speed limit."""

    motion_id: int = Field(ge=0)
    positions_m: Points3
    orientations_wxyz: QuaternionPath
    speed_limit_m_s: float = Field(gt=0)
    data_stamp_ns: int = Field(ge=0, description="age of the newest data the path came from")
    tactile_seq: int | None = Field(
        None,
        ge=0,
        description="seq of the TactileFrame whose reading this is the first motion to act on "
        "(an alignment, a step, a final slide or the first clipping move); None when no "
        "reading led to it",
    )

    @model_validator(mode="after")
    def _lengths(self) -> MotionRequest:
        if len(self.positions_m) == 0:
            raise ValueError("positions_m: a motion needs at least one pose")
        if len(self.positions_m) != len(self.orientations_wxyz):
            raise ValueError(
                f"orientations_wxyz: {len(self.orientations_wxyz)} orientations for "
                f"{len(self.positions_m)} positions"
            )
        return self


class MotionKeepAlive(Message):
    """The supervisor still attends to motion `motion_id`: sent by the very coroutine that
    awaits that motion's outcome, every `keepalive_period_s` while it runs (`seq` counts them
    per publisher). The robot gateway stops the motion when none has come for `deadman_s`.
    """

    motion_id: int = Field(ge=0)


class CommandStatus(StrEnum):
    """How a motion or gripper command ended."""

    ACCEPTED = "accepted"
    COMPLETED = "completed"
    REJECTED = "rejected"  # never started: invalid, stale, outside limits
    STOPPED = "stopped"  # started, then halted
    FAULT = "fault"


class MotionOutcome(Message):
    """What became of a MotionRequest or GripperCommand (`command_id` = its id): `status`
    how it ended, `cause` why (for decisions), `reason` the same for people."""

    SCHEMA_VERSION: ClassVar[int] = 2

    command_id: int = Field(ge=0)
    kind: str = Field(pattern="^(motion|gripper)$")
    status: CommandStatus
    cause: OutcomeCause
    stopped_by: str | None = Field(None, description="the stop's source, with STOP_COMMAND")
    reason: str = ""
    travelled_m: float = Field(0.0, ge=0, description="TCP path length executed")
    final_tcp: Pose | None = None

    @model_validator(mode="after")
    def _cause_fits(self) -> MotionOutcome:
        accepted = self.status is CommandStatus.ACCEPTED
        completed = self.status is CommandStatus.COMPLETED
        if accepted != (self.cause is OutcomeCause.ACCEPTED) or completed != (
            self.cause in COMPLETED_CAUSES
        ):
            raise ValueError(f"cause: {self.cause.value} cannot end as {self.status.value}")
        if (self.cause is OutcomeCause.STOP_COMMAND) != (self.stopped_by is not None):
            raise ValueError("stopped_by: the source of a stop, and only of a stop")
        return self


class GripperCommand(Message):
    """Move the fingers to an opening (metres between pads), with a force limit."""

    command_id: int = Field(ge=0)
    opening_m: float = Field(ge=0)
    max_force_n: float = Field(5.0, gt=0)


class StopCommand(Message):
    """Halt the robot at once (operator stop); the supervisor aborts on it.

    With `motion_id` it stops only that motion (the supervisor holding one): a stop that
    arrives after the next motion started must not stop that one. Without, it stops
    whatever runs.
    """

    reason: str
    source: str
    motion_id: int | None = Field(None, ge=0)


class CollisionEvent(Message):
    """The gripper's `body` touched a solid of the scene: `scene.clips[solid_index]` or
    `scene.obstacles[solid_index]`, as `solid` says."""

    SCHEMA_VERSION: ClassVar[int] = 2

    body: GripperPart = Field(
        pattern=GRIPPER_PART_PATTERN,
        max_length=32,
        description="the gripper body: pad0, pad1, finger0, finger1 or a block of the cell "
        "file's gripper (palm, housing, wrist, ...)",
    )
    solid: SolidKind
    solid_index: int = Field(ge=0, description="0-based, in the scene's clips or obstacles")
    position_m: Annotated[F64Array, NdArray("float64", shape=(3,))]
    depth_m: float = Field(ge=0)
    force_n: float = Field(ge=0)


__all__ = [
    "CollisionEvent",
    "CommandStatus",
    "GripperCommand",
    "MotionKeepAlive",
    "MotionOutcome",
    "MotionRequest",
    "MotionStatus",
    "RobotState",
    "StopCommand",
]
