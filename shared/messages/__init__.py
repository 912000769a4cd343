"""Every message the graph exchanges (pydantic v2, frozen, extra='forbid', no NaN)."""

from shared.messages.base import Message, Pose, Quaternion, QuaternionPath
from shared.messages.codes import (
    ErrorCode,
    GripperPart,
    OutcomeCause,
    SolidKind,
)
from shared.messages.health import Empty, ErrorReply, Health
from shared.messages.plan import LocalShapeEstimate, PlanRequest, PlanResult
from shared.messages.robot import (
    CollisionEvent,
    CommandStatus,
    GripperCommand,
    MotionKeepAlive,
    MotionOutcome,
    MotionRequest,
    MotionStatus,
    RobotState,
    StopCommand,
)
from shared.messages.routing import (
    PhaseStart,
    RecoveryTally,
    RouteStart,
    RouteSummary,
    RoutingEvent,
    RoutingStatus,
    SceneAnnouncement,
)
from shared.messages.shape import CableShape, ShapeRequest
from shared.messages.sim import (
    SimCommand,
    SimContact,
    SimDisturbance,
    SimEvent,
    SimFaults,
    SimPadForces,
    SimRobotState,
    SimTruth,
    StreamFaults,
)
from shared.messages.tactile import TactileFrame, TactileRaw

__all__ = [
    "CableShape",
    "CollisionEvent",
    "CommandStatus",
    "Empty",
    "ErrorCode",
    "ErrorReply",
    "GripperCommand",
    "GripperPart",
    "Health",
    "LocalShapeEstimate",
    "Message",
    "MotionKeepAlive",
    "MotionOutcome",
    "MotionRequest",
    "MotionStatus",
    "OutcomeCause",
    "PhaseStart",
    "PlanRequest",
    "PlanResult",
    "Pose",
    "Quaternion",
    "QuaternionPath",
    "RecoveryTally",
    "RobotState",
    "RouteStart",
    "RouteSummary",
    "RoutingEvent",
    "RoutingStatus",
    "SceneAnnouncement",
    "ShapeRequest",
    "SimCommand",
    "SimContact",
    "SimDisturbance",
    "SimEvent",
    "SimFaults",
    "SimPadForces",
    "SimRobotState",
    "SimTruth",
    "SolidKind",
    "StopCommand",
    "StreamFaults",
    "TactileFrame",
    "TactileRaw",
]
