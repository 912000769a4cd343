"""The supervisor decides on the codes other services send, not on their words: a motion
is resumed for the causes that pass, an operator stop is known by its cause and source, a
warm start is retried cold only when the estimator says it did not converge, and a touch
is expected only on the clip being filled."""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable
from typing import Any, cast

import numpy as np
import pytest

from services.routing_supervisor.app import Supervisor
from services.routing_supervisor.machine import RoutingState
from services.routing_supervisor.pose import TcpPose
from services.routing_supervisor.route import Abort, Route
from services.routing_supervisor.settings import Settings
from shared.abort_reasons import AbortReason
from shared.bus import BusCounters, Presence, RateLimitedLog, Subscription, ZenohBus
from shared.clock import SystemClock
from shared.errors import RequestError
from shared.messages import (
    CableShape,
    CollisionEvent,
    CommandStatus,
    ErrorCode,
    Message,
    MotionOutcome,
    MotionRequest,
    OutcomeCause,
    RobotState,
    RoutingEvent,
    ShapeRequest,
    SolidKind,
    TactileFrame,
)
from shared.runtime import ServiceContext
from shared.testing import example_messages, two_clip_scene

RNG_SEED = 7


class _Bus:
    """Hands out subscriptions the test feeds; answers requests from a script."""

    def __init__(self) -> None:
        self.sent: list[Message] = []
        self.requests: list[Message] = []
        self.replies: list[Message | Exception] = []
        self.on_publish: Callable[[Message], None] = lambda message: None

    def subscribe(
        self, key: str, model: type[Any], *, latest_only: bool, depth: int = 64
    ) -> Subscription[Any]:
        log = RateLimitedLog(logging.getLogger(__name__))
        return Subscription(key, model, latest_only, depth, BusCounters(), log)

    def watch_alive(self, key_expr: str) -> Presence:
        del key_expr
        return Presence()

    def publish(self, key: str, message: Message, *, reliable: bool = True) -> Message:
        del key, reliable
        self.sent.append(message)
        self.on_publish(message)
        return message

    async def request(
        self, key: str, request: Message, reply_model: type[Any], *, timeout_s: float = 5.0
    ) -> Any:
        del key, reply_model, timeout_s
        self.requests.append(request)
        reply = self.replies.pop(0)
        if isinstance(reply, Exception):
            raise reply
        return reply


def _supervisor() -> tuple[Supervisor, _Bus]:
    bus, clock = _Bus(), SystemClock()
    settings = Settings(cell="t", require_recorder=False)
    ctx = ServiceContext(
        "routing_supervisor", settings, cast(ZenohBus, bus), clock, clock.monotonic()
    )
    return Supervisor(ctx, settings), bus


def _example(model: type[Any]) -> Any:
    return next(m for m in example_messages(np.random.default_rng(RNG_SEED)) if type(m) is model)


def _everything_fresh(sup: Supervisor) -> None:
    """Fresh robot state and tactile frames, every service present (the guard lets go)."""
    inputs = sup.inputs
    inputs.robot.inject(_example(RobotState), inputs.now())
    inputs.tactile.inject(_example(TactileFrame), inputs.now())
    inputs.presence.alive |= inputs.needed_services()


def _motion(motion_id: int) -> MotionRequest:
    return cast(MotionRequest, _example(MotionRequest)).model_copy(update={"motion_id": motion_id})


async def _end_of_motion(
    status: CommandStatus, cause: OutcomeCause, stopped_by: str | None = None
) -> Abort:
    sup, _ = _supervisor()
    _everything_fresh(sup)
    outcome = MotionOutcome(
        command_id=7,
        kind="motion",
        status=status,
        cause=cause,
        stopped_by=stopped_by,
        reason="for people only: stale deadman stop from operator",
    )
    sup.link.outcomes.inject(outcome, sup.inputs.now())
    with pytest.raises(Abort) as raised:
        await sup.link.command("motion", _motion(7), timeout_s=5.0)
    return raised.value


@pytest.mark.parametrize(
    ("status", "cause"),
    [
        (CommandStatus.STOPPED, OutcomeCause.DEADMAN),
        (CommandStatus.STOPPED, OutcomeCause.STALE_STATE),
        (CommandStatus.STOPPED, OutcomeCause.DEVICE_LOST),
        (CommandStatus.STOPPED, OutcomeCause.LINK_LOST),
        (CommandStatus.REJECTED, OutcomeCause.LINK_LOST),
        (CommandStatus.REJECTED, OutcomeCause.STALE_STATE),
    ],
)
async def test_a_motion_ended_for_a_passing_cause_is_held_and_resumed(
    status: CommandStatus, cause: OutcomeCause
) -> None:
    abort = await _end_of_motion(status, cause)
    assert abort.reason is AbortReason.MOTION_FAILED
    assert abort.transient


@pytest.mark.parametrize(
    ("status", "cause"),
    [
        (CommandStatus.STOPPED, OutcomeCause.ROBOT_FAULT),
        (CommandStatus.STOPPED, OutcomeCause.OFF_PATH),
        (CommandStatus.STOPPED, OutcomeCause.NOT_STARTED),
        (CommandStatus.REJECTED, OutcomeCause.WORKSPACE),
        (CommandStatus.REJECTED, OutcomeCause.DATA_TOO_OLD),
        (CommandStatus.REJECTED, OutcomeCause.CANCELLED),
    ],
)
async def test_a_motion_ended_for_any_other_cause_fails_the_route(
    status: CommandStatus, cause: OutcomeCause
) -> None:
    abort = await _end_of_motion(status, cause)
    assert abort.reason is AbortReason.MOTION_FAILED
    assert not abort.transient


async def test_a_stop_from_anyone_else_is_an_operator_stop() -> None:
    abort = await _end_of_motion(CommandStatus.STOPPED, OutcomeCause.STOP_COMMAND, "cli")
    assert abort.reason is AbortReason.OPERATOR_STOP
    assert not abort.transient


async def test_the_supervisors_own_stop_is_not_an_operator_stop() -> None:
    abort = await _end_of_motion(
        CommandStatus.STOPPED, OutcomeCause.STOP_COMMAND, "routing_supervisor"
    )
    assert abort.reason is AbortReason.MOTION_FAILED
    assert not abort.transient


async def _move_ended_first_by(cause: OutcomeCause) -> tuple[list[int], Abort | None]:
    """A move whose first motion ends for `cause` and any later one completes: the motions
    sent, and the abort if the move failed. The robot state after the stop comes while the
    route holds for it."""
    sup, bus = _supervisor()
    _everything_fresh(sup)
    inputs, link = sup.inputs, sup.link
    state = cast(RobotState, _example(RobotState))
    goal = TcpPose(state.tcp.position_m + np.array([0.01, 0.0, 0.0]), state.tcp.orientation_wxyz)

    scene = two_clip_scene()
    sup.machine.begin(Route("r", "field", scene, clipped=[0, len(scene.clips) - 1]))
    sup.machine.goto(RoutingState.WAITING)

    def answer(message: Message) -> None:
        loop = asyncio.get_running_loop()
        if isinstance(message, RoutingEvent) and message.to_state == RoutingState.HOLDING:
            loop.call_soon(inputs.robot.inject, state, inputs.now())  # measured after the stop
        if not isinstance(message, MotionRequest):
            return
        first = message.motion_id == 1
        status = CommandStatus.STOPPED if first else CommandStatus.COMPLETED
        ended = MotionOutcome(
            command_id=message.motion_id,
            kind="motion",
            status=status,
            cause=cause if first else OutcomeCause.COMPLETED,
        )
        loop.call_soon(link.outcomes.inject, ended, inputs.now())

    bus.on_publish = answer
    abort = None
    try:
        await link.move([goal], 0.05, "test")
    except Abort as raised:
        abort = raised
    return [m.motion_id for m in bus.sent if isinstance(m, MotionRequest)], abort


async def test_a_move_held_by_the_deadman_resumes_on_fresh_data() -> None:
    sent, abort = await _move_ended_first_by(OutcomeCause.DEADMAN)
    assert abort is None
    assert sent == [1, 2]


async def test_a_move_stopped_off_its_path_ends_the_route() -> None:
    sent, abort = await _move_ended_first_by(OutcomeCause.OFF_PATH)
    assert abort is not None
    assert abort.reason is AbortReason.MOTION_FAILED
    assert sent == [1]


async def _estimate_with(first_error: RequestError) -> tuple[_Bus, Abort | None]:
    sup, bus = _supervisor()
    bus.replies = [first_error, _example(CableShape)]
    scene = two_clip_scene()
    try:
        await sup.requests.estimate(1, scene, (0, 1), None, None, np.zeros((5, 3)))
    except Abort as abort:
        return bus, abort
    return bus, None


async def test_a_warm_start_that_did_not_converge_is_solved_cold() -> None:
    bus, abort = await _estimate_with(RequestError(ErrorCode.NOT_CONVERGED, "converge"))
    assert abort is None
    warm, cold = (cast(ShapeRequest, r) for r in bus.requests)
    assert warm.warm_start_m is not None
    assert cold.warm_start_m is None


async def test_any_other_error_is_not_asked_again_whatever_its_words() -> None:
    bus, abort = await _estimate_with(RequestError(ErrorCode.IMPOSSIBLE, "did not converge"))
    assert abort is not None
    assert abort.reason is AbortReason.IMPOSSIBLE
    assert len(bus.requests) == 1


def _touch(solid: SolidKind, index: int) -> CollisionEvent:
    return CollisionEvent(
        body="finger0",
        solid=solid,
        solid_index=index,
        position_m=np.zeros(3),
        depth_m=0.001,
        force_n=1.0,
    )


def test_only_the_clip_being_filled_may_be_touched() -> None:
    sup, _ = _supervisor()
    scene = two_clip_scene()
    route = Route("r", "field", scene, clipped=[0, len(scene.clips) - 1], expected_clip=1)
    sup.procedure.route = route
    sup.machine.begin(route)
    sup.machine.goto(RoutingState.WAITING)
    assert sup.procedure.collided(_touch(SolidKind.CLIP, 1)) is None
    assert route.collisions == 0
    for solid, index in ((SolidKind.OBSTACLE, 1), (SolidKind.CLIP, 0)):
        abort = sup.procedure.collided(_touch(solid, index))
        assert abort is not None
        assert abort.reason is AbortReason.COLLISION
        assert f"finger0 touched {solid} {index + 1}" in abort.detail
    assert route.collisions == 2
