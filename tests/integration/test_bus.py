"""The bus over real Zenoh on 127.0.0.1 (a router and client sessions, scouting off)."""

from __future__ import annotations

import asyncio
import math
from collections.abc import Awaitable, Callable

import msgpack
import numpy as np
import pytest

from shared import keys
from shared.bus import ZenohBus
from shared.codec import encode, encoding_for
from shared.errors import BusError, RequestError
from shared.messages import Empty, ErrorCode, Health, Message, Pose, RobotState, StopCommand
from shared.messages.robot import MotionStatus

pytestmark = pytest.mark.integration

OpenBus = Callable[[], Awaitable[ZenohBus]]
CELL = "itest"


def _state(z: float) -> RobotState:
    return RobotState(
        tcp=Pose.of([0.0, 0.0, z], [1.0, 0.0, 0.0, 0.0]),
        status=MotionStatus.IDLE,
        gripper_opening_m=0.01,
    )


async def test_fifo_delivers_every_sample_in_order(open_bus: OpenBus) -> None:
    a, b = await open_bus(), await open_bus()
    key = keys.topic("robot.cmd.stop").key(CELL)
    sub = b.subscribe(key, StopCommand, latest_only=False)
    await a.wait_for_subscribers(key, StopCommand)
    for i in range(50):
        a.publish(key, StopCommand(reason=str(i), source="test"))
    got = [await asyncio.wait_for(sub.recv(), 5) for _ in range(50)]
    assert [m.reason for m in got] == [str(i) for i in range(50)]
    assert [m.seq for m in got] == list(range(1, 51))
    assert all(m.stamp_ns > 0 for m in got)


async def test_latest_only_keeps_the_newest(open_bus: OpenBus) -> None:
    a, b = await open_bus(), await open_bus()
    key = keys.topic("robot.state").key(CELL)
    sub = b.subscribe(key, RobotState, latest_only=True)
    await a.wait_for_subscribers(key, RobotState)
    for i in range(20):
        a.publish(key, _state(float(i)))
    marker = keys.topic("robot.cmd.stop").key(CELL)
    marker_sub = b.subscribe(marker, StopCommand, latest_only=False)
    await a.wait_for_subscribers(marker, StopCommand)
    a.publish(marker, StopCommand(reason="done", source="test"))
    await asyncio.wait_for(marker_sub.recv(), 5)  # the stream before it has arrived too
    await asyncio.wait_for(sub.wait_received(20), 5)
    assert sub.last is not None
    assert sub.last.tcp.position_m[2] == 19.0
    assert sub.try_recv() is not None  # the newest one is still waiting
    assert sub.try_recv() is None  # and only that one


async def test_bad_payloads_are_counted_and_the_subscriber_keeps_running(
    open_bus: OpenBus,
) -> None:
    a, b = await open_bus(), await open_bus()
    key = keys.topic("robot.state").key(CELL)
    sub = b.subscribe(key, RobotState, latest_only=False)
    await a.wait_for_subscribers(key, RobotState)
    enc = encoding_for(RobotState)
    good = msgpack.unpackb(encode(_state(1.0)))
    wrong_field = {**good, "gripper_opening_m": "wide"}
    nan_field = {**good, "gripper_opening_m": math.nan}
    a.put_raw(key, b"\xc1\xc1 not msgpack", enc)
    a.put_raw(key, msgpack.packb(wrong_field), enc)
    a.put_raw(key, msgpack.packb(nan_field), enc)
    a.put_raw(key, encode(_state(2.0)), encoding_for(StopCommand))
    a.publish(key, _state(3.0))
    msg = await asyncio.wait_for(sub.recv(), 5)
    assert msg.tcp.position_m[2] == 3.0
    assert sub.decode_errors == 4
    assert b.counters.decode_errors == 4


async def test_request_reply_and_error_replies(open_bus: OpenBus) -> None:
    server_bus, client = await open_bus(), await open_bus()
    key = keys.health("shape_estimator").key(CELL)

    async def answer(_: Empty) -> Message:
        return Health(service="shape_estimator", pid=1, state="ready", healthy=True, uptime_s=0)

    server = server_bus.serve(key, Empty, answer)
    task = asyncio.create_task(server.run())
    presence = client.watch_alive(keys.alive_all(CELL))
    server_bus.declare_alive(keys.alive(CELL, "shape_estimator"))
    await asyncio.wait_for(presence.wait_for({keys.alive(CELL, "shape_estimator")}), 5)
    reply = await client.request(key, Empty(), Health, timeout_s=5)
    assert reply.service == "shape_estimator"
    # A request of the wrong type is answered with an ErrorReply, not silence.
    with pytest.raises(RequestError) as info:
        await client.request(key, StopCommand(reason="x", source="y"), Health, timeout_s=5)
    assert info.value.code is ErrorCode.INVALID_REQUEST
    assert server_bus.counters.requests_failed == 1
    task.cancel()
    with pytest.raises(BusError):
        await client.request(keys.health("field_planner").key(CELL), Empty(), Health, timeout_s=0.5)


async def test_liveliness_shows_presence_and_departure(open_bus: OpenBus) -> None:
    watcher, service = await open_bus(), await open_bus()
    presence = watcher.watch_alive(keys.alive_all(CELL))
    token = keys.alive(CELL, "robot_gateway")
    service.declare_alive(token)
    await asyncio.wait_for(presence.wait_for({token}), 5)
    service.close()
    await asyncio.wait_for(presence.wait_gone(token), 5)


async def test_arrays_cross_the_wire_bit_exact(open_bus: OpenBus, rng: np.random.Generator) -> None:
    a, b = await open_bus(), await open_bus()
    key = keys.topic("robot.state").key(CELL)
    sub = b.subscribe(key, RobotState, latest_only=False)
    await a.wait_for_subscribers(key, RobotState)
    position = rng.normal(size=3)
    a.publish(
        key,
        RobotState(
            tcp=Pose.of(position, [1, 0, 0, 0]),
            status=MotionStatus.IDLE,
            gripper_opening_m=0.0,
            joints_rad=rng.normal(size=7),
        ),
    )
    msg = await asyncio.wait_for(sub.recv(), 5)
    np.testing.assert_array_equal(msg.tcp.position_m, position)
