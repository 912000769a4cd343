"""The in-memory bus behaves as the Zenoh bus does on what tests rely on: the cases of
tests/integration/test_bus.py, run in memory, plus timeouts on a fake clock."""

from __future__ import annotations

import asyncio
import math

import msgpack
import numpy as np
import pytest

from shared import keys
from shared.bus_protocol import Bus
from shared.codec import encode, encoding_for
from shared.errors import BusError, RequestError
from shared.messages import Empty, ErrorCode, Health, Message, Pose, RobotState, StopCommand
from shared.messages.robot import MotionStatus
from shared.testing.fake_clock import FakeClock
from shared.testing.memory_bus import InMemoryBus

CELL = "utest"
STOP_KEY = keys.topic("robot.cmd.stop").key(CELL)
STATE_KEY = keys.topic("robot.state").key(CELL)


def _state(z: float) -> RobotState:
    return RobotState(
        tcp=Pose.of([0.0, 0.0, z], [1.0, 0.0, 0.0, 0.0]),
        status=MotionStatus.IDLE,
        gripper_opening_m=0.01,
    )


def _health(service: str) -> Health:
    return Health(service=service, pid=1, state="ready", healthy=True, uptime_s=0)


async def test_fifo_delivers_every_sample_in_order_on_a_later_turn() -> None:
    a = InMemoryBus()
    b: Bus = a.peer()
    sub = b.subscribe(STOP_KEY, StopCommand, latest_only=False)
    await a.wait_for_subscribers(STOP_KEY, StopCommand)
    for i in range(50):
        a.publish(STOP_KEY, StopCommand(reason=str(i), source="test"))
    assert sub.try_recv() is None  # handed over on the loop, as from Zenoh's threads
    await a.settled()
    got = [sub.try_recv() for _ in range(50)]
    assert [m.reason for m in got if m is not None] == [str(i) for i in range(50)]
    assert [m.seq for m in got if m is not None] == list(range(1, 51))
    assert sub.try_recv() is None


async def test_latest_only_keeps_the_newest() -> None:
    bus = InMemoryBus()
    sub = bus.subscribe(STATE_KEY, RobotState, latest_only=True)
    for i in range(20):
        bus.publish(STATE_KEY, _state(float(i)))
    await bus.settled()
    assert sub.received == 20
    assert sub.last is not None
    assert sub.last.tcp.position_m[2] == 19.0
    assert sub.try_recv() is not None
    assert sub.try_recv() is None


async def test_bad_payloads_are_counted_and_the_subscriber_keeps_running() -> None:
    a = InMemoryBus()
    b = a.peer()
    sub = b.subscribe(STATE_KEY, RobotState, latest_only=False)
    enc = encoding_for(RobotState)
    good = msgpack.unpackb(encode(_state(1.0)))
    a.put_raw(STATE_KEY, b"\xc1\xc1 not msgpack", enc)
    a.put_raw(STATE_KEY, msgpack.packb({**good, "gripper_opening_m": "wide"}), enc)
    a.put_raw(STATE_KEY, msgpack.packb({**good, "gripper_opening_m": math.nan}), enc)
    a.put_raw(STATE_KEY, encode(_state(2.0)), encoding_for(StopCommand))
    a.publish(STATE_KEY, _state(3.0))
    msg = await asyncio.wait_for(sub.recv(), 5)
    assert msg.tcp.position_m[2] == 3.0
    assert sub.decode_errors == 4
    assert b.counters.decode_errors == 4
    assert a.counters.decode_errors == 0


async def test_request_reply_and_error_replies() -> None:
    server_bus = InMemoryBus()
    client = server_bus.peer()
    key = keys.health("shape_estimator").key(CELL)

    async def answer(_: Empty) -> Message:
        return _health("shape_estimator")

    server = server_bus.serve(key, Empty, answer)
    task = asyncio.create_task(server.run())
    reply = await client.request(key, Empty(), Health, timeout_s=5)
    assert reply.service == "shape_estimator"
    with pytest.raises(RequestError) as info:
        await client.request(key, StopCommand(reason="x", source="y"), Health, timeout_s=5)
    assert info.value.code is ErrorCode.INVALID_REQUEST
    assert server_bus.counters.requests_failed == 1
    task.cancel()


async def test_a_query_with_no_queryable_fails_as_on_zenoh() -> None:
    bus = InMemoryBus()
    key = keys.health("field_planner").key(CELL)
    with pytest.raises(BusError, match=r"^cableroute/.*: no queryable answered$"):
        await bus.request(key, Empty(), Health, timeout_s=0.5)


async def test_a_query_nobody_answers_times_out_on_the_clock() -> None:
    clock = FakeClock()
    bus = InMemoryBus(clock)
    key = keys.health("field_planner").key(CELL)
    bus.serve(key, Empty, lambda _: asyncio.sleep(0, Empty()))  # declared, never run
    asking = asyncio.create_task(bus.request(key, Empty(), Health, timeout_s=0.5))
    await bus.settled()
    clock.advance(0.375)  # binary fractions: the sum is exactly the deadline
    await bus.settled()
    assert not asking.done()
    clock.advance(0.125)
    await bus.settled()
    with pytest.raises(BusError, match=r": Timeout$"):
        await asking


async def test_wait_for_subscribers_waits_for_a_match_or_times_out() -> None:
    clock = FakeClock()
    bus = InMemoryBus(clock)
    waiting = asyncio.create_task(bus.wait_for_subscribers(STOP_KEY, StopCommand, timeout_s=1))
    await bus.settled()
    assert not waiting.done()
    undeclare = bus.peer().subscribe_raw(keys.everything(CELL), lambda *_: None)
    await waiting
    undeclare()
    other = keys.topic("robot.cmd.gripper").key(CELL)
    bus.subscribe(STOP_KEY, StopCommand, latest_only=False)  # another key matches nothing
    late = asyncio.create_task(bus.wait_for_subscribers(other, StopCommand, timeout_s=1))
    await bus.settled()
    clock.advance(1.0)
    await bus.settled()
    with pytest.raises(BusError, match="no subscriber within 1 s"):
        await late


async def test_raw_subscribers_see_every_key_under_their_expression() -> None:
    bus = InMemoryBus(FakeClock())
    seen: list[tuple[str, bytes, str]] = []
    bus.subscribe_raw(keys.everything(CELL), lambda k, p, e, _: seen.append((k, p, e)))
    bus.put_raw(STATE_KEY, b"raw", "x")
    bus.put_raw(keys.topic("robot.state").key("another-cell"), b"not seen", "x")
    stamped = bus.publish(STOP_KEY, StopCommand(reason="r", source="s"))
    await bus.settled()
    assert seen == [
        (STATE_KEY, b"raw", "x"),
        (STOP_KEY, encode(stamped), encoding_for(StopCommand)),
    ]


async def test_a_mailbox_keeps_the_newest_samples_undecoded() -> None:
    bus = InMemoryBus()
    box = bus.peer().mailbox(keys.everything(CELL), depth=2)
    bus.put_raw(STATE_KEY, b"bad", "x")
    for i in range(3):
        bus.publish(STOP_KEY, StopCommand(reason=str(i), source="test"))
    taken = box.take()  # put at once, as Zenoh's thread does: no loop turn needed
    assert [(s.key, s.encoding) for s in taken] == [(STOP_KEY, encoding_for(StopCommand))] * 2
    assert [msgpack.unpackb(s.payload)["reason"] for s in taken] == ["1", "2"]
    assert box.dropped == 2


async def test_liveliness_shows_presence_with_history_and_departure() -> None:
    watcher = InMemoryBus()
    service = watcher.peer()
    early = keys.alive(CELL, "recorder")
    service.declare_alive(early)
    presence = watcher.watch_alive(keys.alive_all(CELL))
    assert presence.alive == {early}  # tokens declared before the watch are seen
    token = keys.alive(CELL, "robot_gateway")
    service.declare_alive(token)
    await asyncio.wait_for(presence.wait_for({token, early}), 5)
    service.close()
    await asyncio.wait_for(presence.wait_gone(token), 5)
    assert presence.alive == set()


async def test_arrays_cross_the_bus_bit_exact(rng: np.random.Generator) -> None:
    bus = InMemoryBus()
    sub = bus.subscribe(STATE_KEY, RobotState, latest_only=False)
    position, joints = rng.normal(size=3), rng.normal(size=7)
    sent = RobotState(
        tcp=Pose.of(position, [1, 0, 0, 0]),
        status=MotionStatus.IDLE,
        gripper_opening_m=0.0,
        joints_rad=joints,
    )
    bus.publish(STATE_KEY, sent)
    got = await asyncio.wait_for(sub.recv(), 5)
    assert got is not sent
    assert got.tcp.position_m.tobytes() == position.tobytes()
    assert got.joints_rad is not None
    assert got.joints_rad.tobytes() == joints.tobytes()


async def test_receive_stamps_come_from_the_clock() -> None:
    clock = FakeClock()
    bus = InMemoryBus(clock)
    sub = bus.subscribe(STATE_KEY, RobotState, latest_only=True)
    bus.publish(STATE_KEY, _state(0.0))
    await bus.settled()
    clock.advance(0.25)
    assert sub.age_s(clock.monotonic()) == 0.25
    assert sub.fresh(clock.monotonic(), 0.2) is None
