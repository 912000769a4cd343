"""The cell's router on real Zenoh: user/password authentication and the generated ACL.

A router with `secure_router_config` (the same configuration as deploy/zenoh/router.json5)
on a free loopback port; every session is a client. A denied put is silent, so each
negative check is closed by a barrier: after the forbidden put, the same session puts on a
topic it owns, to the same receiving session; the router forwards one face's messages in
order, so once the barrier arrives the forbidden sample would have arrived before it.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
import zenoh

from shared import keys
from shared.bus import ZenohBus
from shared.codec import encode, encoding_for
from shared.deployment.launcher import free_port
from shared.deployment.zenoh_acl import secure_router_config, users
from shared.deployment.zenoh_credentials import new_passwords, write_credentials
from shared.errors import BusError
from shared.messages import (
    CableShape,
    Empty,
    Health,
    Message,
    MotionRequest,
    ShapeRequest,
)
from shared.testing import example_messages
from shared.zenoh_config import client_config

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

CELL = "secure"
WAIT_S = 10.0
BARRIER_RETRY_S = 0.2


@dataclass
class SecureCell:
    """A router with authentication and access control, and the passwords of its users."""

    endpoint: str
    passwords: dict[str, str]
    opened: list[ZenohBus] = field(default_factory=list)

    async def open(self, user: str | None, password: str | None = None) -> ZenohBus:
        """A client session as `user` (its own password unless one is given)."""
        if user is not None and password is None:
            password = self.passwords[user]
        conf = client_config([self.endpoint], user=user, password=password, connect_timeout_ms=500)
        bus = await ZenohBus.open(conf)
        self.opened.append(bus)
        return bus


@pytest.fixture
async def cell(tmp_path: Path) -> AsyncIterator[SecureCell]:
    """The router of a secured cell on a free loopback port."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    passwords = new_passwords(users())
    dictionary = write_credentials(tmp_path / "credentials", passwords)
    router = await asyncio.to_thread(zenoh.open, secure_router_config(CELL, [endpoint], dictionary))
    secured = SecureCell(endpoint, passwords)
    try:
        yield secured
    finally:
        for bus in secured.opened:
            bus.close()
        router.close()  # type: ignore[no-untyped-call]


@pytest.fixture
def samples(rng: np.random.Generator) -> dict[type[Message], Message]:
    """One valid message of every type."""
    return {type(m): m for m in example_messages(rng)}


def _own_topic(user: str, other_than: str) -> keys.TopicSpec:
    for spec in keys.TOPICS:
        if spec.publisher == user and spec.name != other_than:
            return spec
    raise AssertionError(f"{user} publishes nothing but {other_than}")


def _put(bus: ZenohBus, key: str, message: Message) -> None:
    """Put as a publisher and as a plain session put (an intruder would try both)."""
    bus.publish(key, message)
    bus.put_raw(key, encode(message), encoding_for(type(message)))


async def _barrier(
    sender: ZenohBus,
    receiver: ZenohBus,
    user: str,
    tested: str,
    samples: dict[type[Message], Message],
) -> None:
    """Put on a topic `user` owns until `receiver` has one: what was put before is through.

    Repeated because a sample put right after a subscriber appears can be lost (seen with
    and without access control); any barrier sample that arrives was sent after the test's.
    """
    own = _own_topic(user, tested)
    key = own.key(CELL)
    arrived = receiver.subscribe(key, own.message, latest_only=False)
    await sender.wait_for_subscribers(key, own.message, timeout_s=WAIT_S)
    payload = encode(samples[own.message])
    for _ in range(int(WAIT_S / BARRIER_RETRY_S)):
        sender.put_raw(key, payload, encoding_for(own.message))
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(arrived.wait_received(1), BARRIER_RETRY_S)
            return
    raise AssertionError(f"{user}'s barrier on {key} never arrived")


async def _delivered(
    cell: SecureCell,
    topic: str,
    sender_user: str,
    receiver_user: str,
    samples: dict[type[Message], Message],
    expect: bool,
) -> int:
    """How many puts by `sender_user` on `topic` reach a `receiver_user` subscriber.

    Expected to arrive: wait for it. Expected to be dropped: wait for the barrier.
    """
    spec = keys.topic(topic)
    key = spec.key(CELL)
    receiver = await cell.open(receiver_user)
    sub = receiver.subscribe(key, spec.message, latest_only=False)
    sender = await cell.open(sender_user)
    # The sender sees the subscriber (declarations pass): a drop below is the ACL's doing.
    await sender.wait_for_subscribers(key, spec.message, timeout_s=WAIT_S)
    _put(sender, key, samples[spec.message])
    if expect:
        await asyncio.wait_for(sub.wait_received(1), WAIT_S)
    else:
        await _barrier(sender, receiver, sender_user, topic, samples)
    return sub.received


async def test_unauthenticated_session_is_refused(cell: SecureCell) -> None:
    with pytest.raises(BusError):
        await cell.open(None)


@pytest.mark.parametrize(
    ("user", "password"),
    [
        (keys.ROUTING_SUPERVISOR, "not-the-password"),
        (keys.ROUTING_SUPERVISOR, ""),
        ("intruder", "whatever"),
    ],
)
async def test_wrong_credentials_are_refused(cell: SecureCell, user: str, password: str) -> None:
    with pytest.raises(BusError):
        await cell.open(user, password)


async def test_right_credentials_are_accepted(cell: SecureCell) -> None:
    for user in users():
        await cell.open(user)


async def test_only_the_supervisor_makes_the_robot_move(
    cell: SecureCell, samples: dict[type[Message], Message]
) -> None:
    key = keys.topic("robot.cmd.motion").key(CELL)
    gateway = await cell.open(keys.ROBOT_GATEWAY)
    commands = gateway.subscribe(key, MotionRequest, latest_only=False)
    motion = samples[MotionRequest]
    assert isinstance(motion, MotionRequest)
    intruders = [u for u in users() if u != keys.ROUTING_SUPERVISOR]
    for motion_id, user in enumerate(intruders, start=100):
        intruder = await cell.open(user)
        await intruder.wait_for_subscribers(key, MotionRequest, timeout_s=WAIT_S)
        _put(intruder, key, motion.model_copy(update={"motion_id": motion_id}))
        await _barrier(intruder, gateway, user, "robot.cmd.motion", samples)
    supervisor = await cell.open(keys.ROUTING_SUPERVISOR)
    await supervisor.wait_for_subscribers(key, MotionRequest, timeout_s=WAIT_S)
    _put(supervisor, key, motion.model_copy(update={"motion_id": 1}))
    await asyncio.wait_for(commands.wait_received(1), WAIT_S)
    got = []
    while (command := commands.try_recv()) is not None:
        got.append(command.motion_id)
    assert got in ([1], [1, 1])  # the publisher's put and the session's put
    assert commands.decode_errors == 0


@pytest.mark.parametrize(
    ("topic", "sender", "receiver", "allowed"),
    [
        ("robot.cmd.motion", keys.ROUTING_SUPERVISOR, keys.ROBOT_GATEWAY, True),
        ("robot.cmd.motion", keys.ROBOT_GATEWAY, keys.ROBOT_GATEWAY, False),
        ("robot.cmd.motion", keys.OPERATOR, keys.ROBOT_GATEWAY, False),
        ("robot.cmd.gripper", keys.ROUTING_SUPERVISOR, keys.ROBOT_GATEWAY, True),
        ("robot.cmd.gripper", keys.SHAPE_ESTIMATOR, keys.ROBOT_GATEWAY, False),
        ("robot.cmd.stop", keys.OPERATOR, keys.ROBOT_GATEWAY, True),
        ("robot.cmd.stop", keys.ROUTING_SUPERVISOR, keys.ROBOT_GATEWAY, True),
        ("robot.cmd.stop", keys.FIELD_PLANNER, keys.ROBOT_GATEWAY, False),
        ("robot.state", keys.ROBOT_GATEWAY, keys.ROUTING_SUPERVISOR, True),
        ("robot.state", keys.ROBOT_GATEWAY, keys.RECORDER, True),
        ("robot.state", keys.ROUTING_SUPERVISOR, keys.RECORDER, False),
        ("robot.state", keys.SIM_CELL, keys.ROUTING_SUPERVISOR, False),
        ("robot.outcome", keys.FIELD_PLANNER, keys.ROUTING_SUPERVISOR, False),
        ("tactile.frame", keys.TACTILE_GATEWAY, keys.ROUTING_SUPERVISOR, True),
        ("tactile.frame", keys.ROBOT_GATEWAY, keys.ROUTING_SUPERVISOR, False),
        ("tactile.frame", keys.OPERATOR, keys.SHAPE_ESTIMATOR, False),
        ("sim.truth", keys.SIM_CELL, keys.RECORDER, True),
        ("sim.truth", keys.TACTILE_GATEWAY, keys.RECORDER, False),
    ],
)
async def test_who_may_put_where(
    cell: SecureCell,
    samples: dict[type[Message], Message],
    topic: str,
    sender: str,
    receiver: str,
    allowed: bool,
) -> None:
    delivered = await _delivered(cell, topic, sender, receiver, samples, allowed)
    if allowed:
        assert delivered >= 1
    else:
        assert delivered == 0


async def _answer_health(_: Empty) -> Health:
    return Health(service="shape_estimator", pid=1, state="ready", healthy=True, uptime_s=1.0)


async def _answer_shape(_: ShapeRequest) -> CableShape:
    raise AssertionError("an impostor's queryable must never be asked")


async def test_only_the_owner_serves_its_queries(
    cell: SecureCell, samples: dict[type[Message], Message]
) -> None:
    impostor = await cell.open(keys.FIELD_PLANNER)
    fake = impostor.serve(keys.query("shape.request").key(CELL), ShapeRequest, _answer_shape)
    # Then a queryable it owns: once that answers, the fake one was declared before it.
    own = impostor.serve(keys.health(keys.FIELD_PLANNER).key(CELL), Empty, _answer_health)
    asker = await cell.open(keys.ROUTING_SUPERVISOR)
    async with asyncio.TaskGroup() as tg:
        tasks = [tg.create_task(fake.run()), tg.create_task(own.run())]
        health = None
        while health is None:
            with contextlib.suppress(BusError):
                health = await asker.request(
                    keys.health(keys.FIELD_PLANNER).key(CELL), Empty(), Health, timeout_s=1.0
                )
        with pytest.raises(BusError):
            await asker.request(
                keys.query("shape.request").key(CELL),
                samples[ShapeRequest],
                CableShape,
                timeout_s=1.0,
            )
        for task in tasks:
            task.cancel()


async def test_owner_answers_queries_of_every_user(cell: SecureCell) -> None:
    owner = await cell.open(keys.SHAPE_ESTIMATOR)
    server = owner.serve(keys.health(keys.SHAPE_ESTIMATOR).key(CELL), Empty, _answer_health)
    async with asyncio.TaskGroup() as tg:
        task = tg.create_task(server.run())
        for user in (keys.OPERATOR, keys.RECORDER, keys.ROUTING_SUPERVISOR):
            asker = await cell.open(user)
            health = None
            while health is None:
                with contextlib.suppress(BusError):
                    health = await asker.request(
                        keys.health(keys.SHAPE_ESTIMATOR).key(CELL), Empty(), Health, timeout_s=1.0
                    )
            assert health.healthy
        task.cancel()


async def test_only_the_owner_declares_its_liveliness(cell: SecureCell) -> None:
    watcher = await cell.open(keys.OPERATOR)
    presence = watcher.watch_alive(keys.alive_all(CELL))
    impostor = await cell.open(keys.FIELD_PLANNER)
    impostor.declare_alive(keys.alive(CELL, keys.ROBOT_GATEWAY))
    impostor.declare_alive(keys.alive(CELL, keys.FIELD_PLANNER))
    await asyncio.wait_for(presence.wait_for({keys.alive(CELL, keys.FIELD_PLANNER)}), WAIT_S)
    assert keys.alive(CELL, keys.ROBOT_GATEWAY) not in presence.alive
    gateway = await cell.open(keys.ROBOT_GATEWAY)
    gateway.declare_alive(keys.alive(CELL, keys.ROBOT_GATEWAY))
    await asyncio.wait_for(presence.wait_for({keys.alive(CELL, keys.ROBOT_GATEWAY)}), WAIT_S)
