"""The supervisor decides on the codes other services send, not on their words: a motion
is resumed for the causes that pass, an operator stop is known by its cause and source, a
warm start is retried cold only when the estimator says it did not converge, and a touch
is expected only on the clip being filled."""

from __future__ import annotations

import asyncio
from typing import Any, cast

import numpy as np
import pytest

from services.routing_supervisor.app import Supervisor
from services.routing_supervisor.machine import RoutingState
from services.routing_supervisor.pose import TcpPose
from services.routing_supervisor.route import Abort, Route
from services.routing_supervisor.settings import Settings
from shared import keys
from shared.abort_reasons import AbortReason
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
from shared.testing.fake_clock import FakeClock
from shared.testing.memory_bus import InMemoryBus

RNG_SEED = 7
CELL = "t"
STATE_KEY = keys.topic("robot.state").key(CELL)
OUTCOME_KEY = keys.topic("robot.outcome").key(CELL)


def _supervisor() -> tuple[Supervisor, InMemoryBus]:
    """The supervisor on an in-memory bus; the bus returned is the other services' session."""
    clock = FakeClock()
    bus = InMemoryBus(clock)
    settings = Settings(cell=CELL, require_recorder=False)
    ctx = ServiceContext("routing_supervisor", settings, bus, clock, clock.monotonic())
    return Supervisor(ctx, settings), bus.peer()


def _example(model: type[Any]) -> Any:
    return next(m for m in example_messages(np.random.default_rng(RNG_SEED)) if type(m) is model)


async def _everything_fresh(sup: Supervisor, cell: InMemoryBus) -> None:
    """Fresh robot state and tactile frames, every service present (the guard lets go)."""
    cell.publish(STATE_KEY, _example(RobotState))
    cell.publish(keys.topic("tactile.frame").key(CELL), _example(TactileFrame))
    for token in sup.inputs.needed_services():
        cell.declare_alive(token)
    await cell.settled()


def _motion(motion_id: int) -> MotionRequest:
    return cast(MotionRequest, _example(MotionRequest)).model_copy(update={"motion_id": motion_id})


async def _end_of_motion(
    status: CommandStatus, cause: OutcomeCause, stopped_by: str | None = None
) -> Abort:
    sup, cell = _supervisor()
    await _everything_fresh(sup, cell)
    outcome = MotionOutcome(
        command_id=7,
        kind="motion",
        status=status,
        cause=cause,
        stopped_by=stopped_by,
        reason="for people only: stale deadman stop from operator",
    )
    cell.publish(OUTCOME_KEY, outcome)
    await cell.settled()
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
    sup, cell = _supervisor()
    await _everything_fresh(sup, cell)
    state = cast(RobotState, _example(RobotState))
    goal = TcpPose(state.tcp.position_m + np.array([0.01, 0.0, 0.0]), state.tcp.orientation_wxyz)

    scene = two_clip_scene()
    sup.machine.begin(Route("r", "field", scene, clipped=[0, len(scene.clips) - 1]))
    sup.machine.goto(RoutingState.WAITING)
    motions = cell.subscribe(
        keys.topic("robot.cmd.motion").key(CELL), MotionRequest, latest_only=False
    )
    events = cell.subscribe(keys.topic("routing.event").key(CELL), RoutingEvent, latest_only=False)
    sent: list[int] = []

    async def robot() -> None:
        async for message in motions:
            sent.append(message.motion_id)
            first = message.motion_id == 1
            ended = MotionOutcome(
                command_id=message.motion_id,
                kind="motion",
                status=CommandStatus.STOPPED if first else CommandStatus.COMPLETED,
                cause=cause if first else OutcomeCause.COMPLETED,
            )
            cell.publish(OUTCOME_KEY, ended)

    async def measure_when_held() -> None:
        async for event in events:
            if event.to_state == RoutingState.HOLDING:
                cell.publish(STATE_KEY, state)  # measured after the stop

    abort = None
    async with asyncio.TaskGroup() as tg:
        gateway = [tg.create_task(robot()), tg.create_task(measure_when_held())]
        try:
            await sup.link.move([goal], 0.05, "test")
        except Abort as raised:
            abort = raised
        await cell.settled()
        for task in gateway:
            task.cancel()
    return sent, abort


async def test_a_move_held_by_the_deadman_resumes_on_fresh_data() -> None:
    sent, abort = await _move_ended_first_by(OutcomeCause.DEADMAN)
    assert abort is None
    assert sent == [1, 2]


async def test_a_move_stopped_off_its_path_ends_the_route() -> None:
    sent, abort = await _move_ended_first_by(OutcomeCause.OFF_PATH)
    assert abort is not None
    assert abort.reason is AbortReason.MOTION_FAILED
    assert sent == [1]


async def _estimate_with(first_error: RequestError) -> tuple[list[ShapeRequest], Abort | None]:
    """Estimate once against an estimator that fails first with `first_error`, then
    answers: the requests it got, and the abort if the estimate failed."""
    sup, cell = _supervisor()
    got: list[ShapeRequest] = []

    async def estimator(request: ShapeRequest) -> Message:
        got.append(request)
        if len(got) == 1:
            raise first_error
        return cast(CableShape, _example(CableShape))

    server = cell.serve(keys.query("shape.request").key(CELL), ShapeRequest, estimator)
    serving = asyncio.create_task(server.run())
    scene = two_clip_scene()
    try:
        await sup.requests.estimate(1, scene, (0, 1), None, None, np.zeros((5, 3)))
    except Abort as abort:
        return got, abort
    finally:
        serving.cancel()
    return got, None


async def test_a_warm_start_that_did_not_converge_is_solved_cold() -> None:
    requests, abort = await _estimate_with(RequestError(ErrorCode.NOT_CONVERGED, "converge"))
    assert abort is None
    warm, cold = requests
    assert warm.warm_start_m is not None
    assert cold.warm_start_m is None


async def test_any_other_error_is_not_asked_again_whatever_its_words() -> None:
    requests, abort = await _estimate_with(RequestError(ErrorCode.IMPOSSIBLE, "did not converge"))
    assert abort is not None
    assert abort.reason is AbortReason.IMPOSSIBLE
    assert len(requests) == 1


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
