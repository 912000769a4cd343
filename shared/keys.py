"""Every Zenoh key expression, built in one place: `cableroute/<cell>/<service>/<topic>`.

`TOPICS` lists every published topic with its message type, its publisher and how a
subscriber wants it delivered: `EVERY` (commands, events: each sample, in order) or
`LATEST` (state streams: only the newest). `QUERIES` lists the request/reply services.
How a key is formed (`shared.key_expressions`) is re-exported here. Nothing else in the
project writes a key as a literal string.
"""

from __future__ import annotations

from shared.key_expressions import (
    BENCH,
    FIELD_PLANNER,
    OPERATOR,
    RECORDER,
    ROBOT_GATEWAY,
    ROOT,
    ROUTING_SUPERVISOR,
    SERVICES,
    SHAPE_ESTIMATOR,
    SIM,
    SIM_CELL,
    SIM_DEVICES,
    TACTILE_GATEWAY,
    VIEWER,
    Delivery,
    QuerySpec,
    TopicSpec,
    alive,
    alive_all,
    bench,
    cell_root,
    check_name,
    everything,
    service_of_alive_key,
    sim_root,
)
from shared.messages import (
    CableShape,
    CollisionEvent,
    Empty,
    GripperCommand,
    Health,
    MotionKeepAlive,
    MotionOutcome,
    MotionRequest,
    PlanRequest,
    PlanResult,
    RobotState,
    RouteStart,
    RouteSummary,
    RoutingEvent,
    RoutingStatus,
    SceneAnnouncement,
    ShapeRequest,
    SimCommand,
    SimDisturbance,
    SimEvent,
    SimFaults,
    SimPadForces,
    SimRobotState,
    SimTruth,
    StopCommand,
    TactileFrame,
    TactileRaw,
)

__all__ = [
    "BENCH",
    "FIELD_PLANNER",
    "OPERATOR",
    "QUERIES",
    "RECORDER",
    "ROBOT_GATEWAY",
    "ROOT",
    "ROUTING_SUPERVISOR",
    "SERVICES",
    "SHAPE_ESTIMATOR",
    "SIM",
    "SIM_CELL",
    "SIM_DEVICES",
    "TACTILE_GATEWAY",
    "TOPICS",
    "VIEWER",
    "Delivery",
    "QuerySpec",
    "TopicSpec",
    "alive",
    "alive_all",
    "bench",
    "cell_root",
    "check_name",
    "everything",
    "health",
    "heartbeat",
    "query",
    "service_of_alive_key",
    "sim_root",
    "topic",
]


def _heartbeat(service: str) -> TopicSpec:
    rate_hz = _HEARTBEAT_HZ.get(service, 1.0)
    return TopicSpec(
        f"{service}.heartbeat",
        service,
        "heartbeat",
        Health,
        service,
        Delivery.LATEST,
        f"health, {rate_hz:g} Hz from the event loop",
        rate_hz,
    )


# The supervisor's heartbeat is the robot gateway's deadman input (its heartbeat_period_s).
_HEARTBEAT_HZ = {ROUTING_SUPERVISOR: 50.0}
# The motion keep-alive, the gateway's other deadman input (1 / its keepalive_period_s).
_KEEPALIVE_HZ = 50.0


TOPICS: tuple[TopicSpec, ...] = (
    TopicSpec(
        "tactile.raw",
        TACTILE_GATEWAY,
        "tactile/raw",
        TactileRaw,
        TACTILE_GATEWAY,
        Delivery.LATEST,
        "raw taxel counts of both pads",
        rate_hz=100.0,
    ),
    TopicSpec(
        "tactile.frame",
        TACTILE_GATEWAY,
        "tactile/frame",
        TactileFrame,
        TACTILE_GATEWAY,
        Delivery.LATEST,
        "calibrated taxel loads, 100 Hz",
        rate_hz=100.0,
    ),
    TopicSpec(
        "robot.state",
        ROBOT_GATEWAY,
        "state",
        RobotState,
        ROBOT_GATEWAY,
        Delivery.LATEST,
        "measured TCP pose, motion status, gripper opening, 250 Hz",
        rate_hz=250.0,
    ),
    TopicSpec(
        "robot.outcome",
        ROBOT_GATEWAY,
        "outcome",
        MotionOutcome,
        ROBOT_GATEWAY,
        Delivery.EVERY,
        "how each motion or gripper command ended",
    ),
    TopicSpec(
        "robot.collision",
        ROBOT_GATEWAY,
        "collision",
        CollisionEvent,
        ROBOT_GATEWAY,
        Delivery.EVERY,
        "the gripper touched a clip or an obstacle",
    ),
    TopicSpec(
        "robot.cmd.motion",
        ROBOT_GATEWAY,
        "cmd/motion",
        MotionRequest,
        ROUTING_SUPERVISOR,
        Delivery.EVERY,
        "a path of TCP poses to execute",
    ),
    TopicSpec(
        "robot.cmd.gripper",
        ROBOT_GATEWAY,
        "cmd/gripper",
        GripperCommand,
        ROUTING_SUPERVISOR,
        Delivery.EVERY,
        "a finger opening to reach",
    ),
    TopicSpec(
        "robot.cmd.stop",
        ROBOT_GATEWAY,
        "cmd/stop",
        StopCommand,
        OPERATOR,
        Delivery.EVERY,
        "operator stop: halt at once",
    ),
    TopicSpec(
        "routing.status",
        ROUTING_SUPERVISOR,
        "status",
        RoutingStatus,
        ROUTING_SUPERVISOR,
        Delivery.LATEST,
        "the supervisor's state",
    ),
    TopicSpec(
        "routing.event",
        ROUTING_SUPERVISOR,
        "event",
        RoutingEvent,
        ROUTING_SUPERVISOR,
        Delivery.EVERY,
        "every state transition and notable event",
    ),
    TopicSpec(
        "routing.cmd.start",
        ROUTING_SUPERVISOR,
        "cmd/start",
        RouteStart,
        OPERATOR,
        Delivery.EVERY,
        "start a route",
    ),
    TopicSpec(
        "routing.summary",
        ROUTING_SUPERVISOR,
        "summary",
        RouteSummary,
        ROUTING_SUPERVISOR,
        Delivery.EVERY,
        "how a route ended, once",
    ),
    TopicSpec(
        "routing.scene",
        ROUTING_SUPERVISOR,
        "scene",
        SceneAnnouncement,
        ROUTING_SUPERVISOR,
        Delivery.EVERY,
        "the scene of the route, once at its start",
    ),
    TopicSpec(
        "routing.keepalive",
        ROBOT_GATEWAY,  # addressed to the gateway, so it crosses a two-host link to it
        "keepalive",
        MotionKeepAlive,
        ROUTING_SUPERVISOR,
        Delivery.LATEST,
        f"the running motion's keep-alive, {_KEEPALIVE_HZ:g} Hz from the coroutine awaiting it",
        rate_hz=_KEEPALIVE_HZ,
    ),
    TopicSpec(
        "shape.request.in",
        SHAPE_ESTIMATOR,
        "estimate/in",
        ShapeRequest,
        SHAPE_ESTIMATOR,
        Delivery.EVERY,
        "every request the estimator answered (for recordings and replay)",
    ),
    TopicSpec(
        "shape.estimate",
        SHAPE_ESTIMATOR,
        "estimate/out",
        CableShape,
        SHAPE_ESTIMATOR,
        Delivery.LATEST,
        "every estimate the estimator computed (for recordings)",
    ),
    TopicSpec(
        "plan.result",
        FIELD_PLANNER,
        "plan/out",
        PlanResult,
        FIELD_PLANNER,
        Delivery.LATEST,
        "every plan the planner computed (for recordings)",
    ),
    *(_heartbeat(s) for s in SERVICES),
    TopicSpec(
        "sim.cmd",
        SIM,
        "cmd",
        SimCommand,
        ROBOT_GATEWAY,
        Delivery.EVERY,
        "sim driver → simulated robot: follow, halt, gripper, keepalive",
        rate_hz=50.0,
    ),
    TopicSpec(
        "sim.robot",
        SIM,
        "robot",
        SimRobotState,
        SIM_CELL,
        Delivery.LATEST,
        "simulated robot state, 250 Hz",
        rate_hz=250.0,
    ),
    TopicSpec(
        "sim.pads",
        SIM,
        "pads",
        SimPadForces,
        SIM_CELL,
        Delivery.LATEST,
        "simulated pad forces per taxel, 100 Hz",
        rate_hz=100.0,
    ),
    TopicSpec(
        "sim.truth",
        SIM,
        "truth",
        SimTruth,
        SIM_CELL,
        Delivery.LATEST,
        "ground truth: hose centreline, captured clips",
        rate_hz=10.0,
    ),
    TopicSpec(
        "sim.event",
        SIM,
        "event",
        SimEvent,
        SIM_CELL,
        Delivery.EVERY,
        "ground truth events: capture, release, collision",
    ),
    TopicSpec(
        "sim.fault",
        SIM,
        "fault",
        SimFaults,
        OPERATOR,
        Delivery.EVERY,
        "fault injection into the simulated cell's streams (tests, never a real cell)",
    ),
    TopicSpec(
        "sim.disturb",
        SIM,
        "disturb",
        SimDisturbance,
        OPERATOR,
        Delivery.EVERY,
        "a one-shot push of the hose between the simulated pads (tests, never a real cell)",
    ),
    _heartbeat(SIM_CELL),
    _heartbeat(SIM_DEVICES),
    _heartbeat(RECORDER),
    _heartbeat(VIEWER),
)

QUERIES: tuple[QuerySpec, ...] = (
    QuerySpec(
        "shape.request",
        SHAPE_ESTIMATOR,
        "estimate",
        ShapeRequest,
        CableShape,
        "estimate the global shape S_F",
    ),
    QuerySpec(
        "plan.request",
        FIELD_PLANNER,
        "plan",
        PlanRequest,
        PlanResult,
        "plan one step on the potential field",
    ),
    *(
        QuerySpec(f"{s}.health", s, "health", Empty, Health, "the service's health now")
        for s in (*SERVICES, SIM_CELL, SIM_DEVICES, RECORDER, VIEWER)
    ),
)

_TOPICS_BY_NAME = {t.name: t for t in TOPICS}
_QUERIES_BY_NAME = {q.name: q for q in QUERIES}


def topic(name: str) -> TopicSpec:
    """The topic table row called `name` (e.g. 'robot.state')."""
    try:
        return _TOPICS_BY_NAME[name]
    except KeyError:
        raise KeyError(f"no topic {name!r}; known: {sorted(_TOPICS_BY_NAME)}") from None


def query(name: str) -> QuerySpec:
    """The query table row called `name` (e.g. 'shape.request')."""
    try:
        return _QUERIES_BY_NAME[name]
    except KeyError:
        raise KeyError(f"no query {name!r}; known: {sorted(_QUERIES_BY_NAME)}") from None


def heartbeat(service: str) -> TopicSpec:
    """The heartbeat topic of a service."""
    return topic(f"{service}.heartbeat")


def health(service: str) -> QuerySpec:
    """The health query of a service."""
    return query(f"{service}.health")
