"""The codes services decide on: why a command ended, why a request failed, what touched
what (why a route was aborted: `shared.abort_reasons`). Standard library only, so pure
modules may use them."""

from __future__ import annotations

from enum import StrEnum


class OutcomeCause(StrEnum):
    """Why a motion or gripper command ended as it did (`MotionOutcome.cause`)."""

    ACCEPTED = "accepted"  # started; not final
    COMPLETED = "completed"
    FORCE_LIMIT = "force_limit"  # gripper: stopped by the force limit (completed)
    STOP_COMMAND = "stop_command"  # a StopCommand, from `MotionOutcome.stopped_by`
    DEADMAN = "deadman"  # the supervisor's heartbeat or the motion's keep-alive went silent
    OFF_PATH = "off_path"  # the TCP left the planned path by more than max_deviation_m
    NOT_STARTED = "not_started"  # the robot did not start moving in time
    STALE_STATE = "stale_state"  # no fresh robot state: the driver fell silent
    DEVICE_LOST = "device_lost"  # the driver lost the device (or it reports an error)
    LINK_LOST = "link_lost"  # the controller's command link timed out; the next command clears it
    ROBOT_FAULT = "robot_fault"  # the controller reports a fault
    CANCELLED = "cancelled"  # a stop for this motion arrived before it
    BUSY = "busy"  # another motion runs
    REPLACED = "replaced"  # gripper: a newer gripper command took over
    GRIPPER_TIMEOUT = "gripper_timeout"
    WORKSPACE = "workspace"  # a goal pose outside the workspace box
    SPEED_LIMIT = "speed_limit"
    DATA_TOO_OLD = "data_too_old"  # computed from data older than the gateway accepts
    CLOCK_SKEW = "clock_skew"  # the data stamp lies in the future
    START_OFFSET = "start_offset"  # the path does not start at the TCP


COMPLETED_CAUSES = frozenset({OutcomeCause.COMPLETED, OutcomeCause.FORCE_LIMIT})


class ErrorCode(StrEnum):
    """What kind of error a service answered a request with (`ErrorReply.code`)."""

    INVALID_REQUEST = "invalid_request"  # malformed, or values the service cannot use
    IMPOSSIBLE = "impossible"  # well formed, but no right answer exists
    NOT_CONVERGED = "not_converged"  # the solver stopped before converging
    BUSY = "busy"  # too many requests waiting


GripperPart = str
"""A body of the gripper that can touch a solid (`CollisionEvent.body`): pad0, pad1,
finger0, finger1, or the name of a block of the cell file's gripper (palm, housing, wrist,
...): names the cell file gives, so a string, not an enum (`GRIPPER_PART_PATTERN`)."""
GRIPPER_PART_PATTERN = r"^[a-z][a-z0-9_]*$"
PADS = ("pad0", "pad1")
FINGERS = ("finger0", "finger1")


class SolidKind(StrEnum):
    """What kind of solid of the scene was touched (`CollisionEvent.solid`)."""

    CLIP = "clip"
    OBSTACLE = "obstacle"
