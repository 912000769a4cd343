"""A cell on two hosts, on loopback: both routers' access control, and the link between them.

Two routers with the configurations `cableroute deploy zenoh --two-hosts` renders: the
cell PC's on a free TCP port (its clients and the link connect there), the robot host's on
a Unix socket for its clients, linked to the cell PC's over TCP, so that the link is the
only transport on the loopback interface the robot host's router knows it by. Every
session is a client logged in as its user with its host's password.

A denied put is silent, so each negative check is closed by a barrier: after the forbidden
put, the same session puts on a key that does cross, to the same receiving session, until
it arrives; both routers forward one face's messages in order, so the forbidden sample
would have arrived before it. Puts are repeated until they arrive (a put sent just after
a remote subscriber appears can be lost).
"""

from __future__ import annotations

import asyncio
import contextlib
import shutil
import socket
import tempfile
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
import zenoh

from shared import keys
from shared.bus import ZenohBus
from shared.bus_endpoints import Subscription
from shared.codec import encode, encoding_for
from shared.deployment.launcher import free_port
from shared.deployment.zenoh_credentials import new_passwords, write_credentials
from shared.deployment.zenoh_link import (
    LINK_USER,
    Host,
    dictionary_of,
    log_in,
    render_link_router_json5,
    write_two_host_credentials,
)
from shared.errors import BusError
from shared.messages import CableShape, Empty, Health, Message, ShapeRequest
from shared.testing import example_messages
from shared.zenoh_config import client_config

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

CELL = "link"
WAIT_S = 10.0
RETRY_S = 0.2
INTRUDER = "intruder"


def _loopback_interface() -> str:
    names = [name for _, name in socket.if_nameindex() if name.startswith("lo")]
    if not names:
        pytest.skip("no loopback interface found")
    return names[0]


@dataclass
class TwoHosts:
    """The endpoints of both hosts' routers and each host's passwords."""

    endpoints: dict[Host, str]
    passwords: dict[Host, dict[str, str]]
    opened: list[ZenohBus] = field(default_factory=list)

    async def open(self, host: Host, user: str) -> ZenohBus:
        """A client of `host`'s router, logged in as `user`."""
        conf = client_config(
            [self.endpoints[host]],
            user=user,
            password=self.passwords[host][user],
            connect_timeout_ms=500,
        )
        bus = await ZenohBus.open(conf)
        self.opened.append(bus)
        return bus


def _rogue_router(link: str, dictionary: Path) -> zenoh.Config:
    """A router on the link endpoint that takes the robot host's login and enforces nothing."""
    conf = zenoh.Config()
    for key, value in (
        ("mode", '"router"'),
        ("listen/endpoints", f'["{link}"]'),
        ("scouting/multicast/enabled", "false"),
        ("scouting/gossip/enabled", "false"),
        ("transport/auth/usrpwd/dictionary_file", f'"{dictionary}"'),
    ):
        conf.insert_json5(key, value)
    return conf


@contextlib.asynccontextmanager
async def _two_hosts(work: Path, *, genuine_cell_pc: bool) -> AsyncIterator[TwoHosts]:
    """Both routers up (the cell PC's first); with `genuine_cell_pc` False an open router
    stands in for the cell PC's, with one user, INTRUDER."""
    sockets = Path(tempfile.mkdtemp(prefix="cr-"))  # short: a Unix socket path is <108 B
    link = f"tcp/127.0.0.1:{free_port()}"
    endpoints: dict[Host, str] = {
        "cell_pc": link,
        "robot": f"unixsock-stream/{sockets}/robot.sock",
    }
    passwords = write_two_host_credentials(work)
    if genuine_cell_pc:
        text = render_link_router_json5(
            CELL, "cell_pc", [link], dictionary_of(work, "cell_pc"), link
        )
        cell_pc_conf = zenoh.Config.from_json5(text)
    else:
        passwords["cell_pc"] = {
            INTRUDER: new_passwords([INTRUDER])[INTRUDER],
            LINK_USER: passwords["cell_pc"][LINK_USER],
        }
        cell_pc_conf = _rogue_router(link, write_credentials(work / "rogue", passwords["cell_pc"]))
    robot_conf = zenoh.Config.from_json5(
        render_link_router_json5(
            CELL,
            "robot",
            [endpoints["robot"]],
            dictionary_of(work, "robot"),
            link,
            link_interface=_loopback_interface(),
        )
    )
    log_in(robot_conf, LINK_USER, passwords["cell_pc"][LINK_USER])
    routers = [await asyncio.to_thread(zenoh.open, cell_pc_conf)]
    hosts = TwoHosts(endpoints, passwords)
    try:
        routers.append(await asyncio.to_thread(zenoh.open, robot_conf))
        yield hosts
    finally:
        for bus in hosts.opened:
            bus.close()
        for router in reversed(routers):
            router.close()  # type: ignore[no-untyped-call]
        shutil.rmtree(sockets, ignore_errors=True)


@pytest.fixture
async def hosts(tmp_path: Path) -> AsyncIterator[TwoHosts]:
    """The cell's two routers, both genuine."""
    async with _two_hosts(tmp_path, genuine_cell_pc=True) as made:
        yield made


@pytest.fixture
async def rogue(tmp_path: Path) -> AsyncIterator[TwoHosts]:
    """The robot host's router linked to a router that lets everything through."""
    async with _two_hosts(tmp_path, genuine_cell_pc=False) as made:
        yield made


@pytest.fixture
def samples(rng: np.random.Generator) -> dict[type[Message], Message]:
    """One valid message of every type."""
    return {type(m): m for m in example_messages(rng)}


@dataclass(frozen=True)
class Put:
    """A put of one topic's example message."""

    key: str
    payload: bytes
    encoding: str

    @staticmethod
    def of(spec: keys.TopicSpec, samples: dict[type[Message], Message]) -> Put:
        """The example message of `spec`'s type on its key."""
        return Put(spec.key(CELL), encode(samples[spec.message]), encoding_for(spec.message))


async def _arrives(sender: ZenohBus, put: Put, sub: Subscription[Message]) -> None:
    """Put until `sub` (on the put's key) has a sample; fail after WAIT_S."""
    for _ in range(int(WAIT_S / RETRY_S)):
        sender.put_raw(put.key, put.payload, put.encoding)
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(sub.wait_received(sub.received + 1), RETRY_S)
            return
    raise AssertionError(f"{put.key} never arrived")


async def _crosses(
    sender: ZenohBus, receiver: ZenohBus, topic: str, samples: dict[type[Message], Message]
) -> int:
    """Samples of `topic` that `sender` gets to a subscriber of `receiver`'s."""
    spec = keys.topic(topic)
    sub = receiver.subscribe(spec.key(CELL), spec.message, latest_only=False)
    await sender.wait_for_subscribers(spec.key(CELL), spec.message, timeout_s=WAIT_S)
    await _arrives(sender, Put.of(spec, samples), sub)
    return sub.received


async def _stopped(
    sender: ZenohBus,
    receiver: ZenohBus,
    forbidden: keys.TopicSpec,
    barrier: keys.TopicSpec,
    samples: dict[type[Message], Message],
) -> int:
    """Samples of `forbidden` that reach `receiver` before a `barrier` put after them does.

    The sender first sees the subscriber (declarations cross): a drop is access control's.
    """
    key = forbidden.key(CELL)
    sub = receiver.subscribe(key, forbidden.message, latest_only=False)
    await sender.wait_for_subscribers(key, forbidden.message, timeout_s=WAIT_S)
    put = Put.of(forbidden, samples)
    sender.put_raw(put.key, put.payload, put.encoding)
    after = receiver.subscribe(barrier.key(CELL), barrier.message, latest_only=False)
    await sender.wait_for_subscribers(barrier.key(CELL), barrier.message, timeout_s=WAIT_S)
    await _arrives(sender, Put.of(barrier, samples), after)
    return sub.received


@pytest.mark.parametrize(
    ("topic", "sender", "receiver"),
    [
        ("robot.state", keys.ROBOT_GATEWAY, keys.ROUTING_SUPERVISOR),
        ("robot.outcome", keys.ROBOT_GATEWAY, keys.ROUTING_SUPERVISOR),
        ("tactile.frame", keys.TACTILE_GATEWAY, keys.SHAPE_ESTIMATOR),
        ("sim.truth", keys.SIM_CELL, keys.RECORDER),
        ("robot.cmd.stop", keys.OPERATOR, keys.RECORDER),  # a stop at the robot, recorded
    ],
)
async def test_the_robot_hosts_topics_reach_the_cell_pc(
    hosts: TwoHosts,
    samples: dict[type[Message], Message],
    topic: str,
    sender: str,
    receiver: str,
) -> None:
    robot, cell_pc = await hosts.open("robot", sender), await hosts.open("cell_pc", receiver)
    assert await _crosses(robot, cell_pc, topic, samples) >= 1


@pytest.mark.parametrize(
    ("topic", "sender", "receiver"),
    [
        ("robot.cmd.motion", keys.ROUTING_SUPERVISOR, keys.ROBOT_GATEWAY),
        ("robot.cmd.gripper", keys.ROUTING_SUPERVISOR, keys.ROBOT_GATEWAY),
        ("robot.cmd.stop", keys.ROUTING_SUPERVISOR, keys.ROBOT_GATEWAY),
        ("robot.cmd.stop", keys.OPERATOR, keys.ROBOT_GATEWAY),
        ("routing_supervisor.heartbeat", keys.ROUTING_SUPERVISOR, keys.ROBOT_GATEWAY),
        ("sim.fault", keys.OPERATOR, keys.SIM_CELL),
    ],
)
async def test_the_robot_host_gets_its_commands_and_the_deadmans_heartbeat(
    hosts: TwoHosts,
    samples: dict[type[Message], Message],
    topic: str,
    sender: str,
    receiver: str,
) -> None:
    cell_pc, robot = await hosts.open("cell_pc", sender), await hosts.open("robot", receiver)
    assert await _crosses(cell_pc, robot, topic, samples) >= 1


@pytest.mark.parametrize(
    ("topic", "sender"),
    [
        ("plan.result", keys.FIELD_PLANNER),
        ("shape.estimate", keys.SHAPE_ESTIMATOR),
        ("routing.status", keys.ROUTING_SUPERVISOR),
        ("routing.cmd.start", keys.OPERATOR),
    ],
)
async def test_what_only_the_cell_pc_needs_stays_there(
    hosts: TwoHosts, samples: dict[type[Message], Message], topic: str, sender: str
) -> None:
    """Permitted puts of the cell PC's users that no robot-host service reads do not cross."""
    cell_pc = await hosts.open("cell_pc", sender)
    console = await hosts.open("robot", keys.OPERATOR)
    barrier = keys.heartbeat(sender) if sender != keys.OPERATOR else keys.topic("robot.cmd.stop")
    assert await _stopped(cell_pc, console, keys.topic(topic), barrier, samples) == 0


@pytest.mark.parametrize(
    ("topic", "sender", "host", "barrier"),
    [
        ("robot.cmd.motion", keys.ROBOT_GATEWAY, "robot", "robot.state"),
        ("robot.state", keys.TACTILE_GATEWAY, "robot", "tactile.frame"),
        ("plan.result", keys.SIM_CELL, "robot", "sim.truth"),
        ("robot.state", keys.ROUTING_SUPERVISOR, "cell_pc", "robot.cmd.motion"),
        ("sim.robot", keys.OPERATOR, "cell_pc", "robot.cmd.stop"),
    ],
)
async def test_a_service_cannot_put_across_what_it_does_not_own(
    hosts: TwoHosts,
    samples: dict[type[Message], Message],
    topic: str,
    sender: str,
    host: Host,
    barrier: str,
) -> None:
    other: Host = "cell_pc" if host == "robot" else "robot"
    intruder = await hosts.open(host, sender)
    console = await hosts.open(other, keys.OPERATOR if other == "robot" else keys.RECORDER)
    forbidden, after = keys.topic(topic), keys.topic(barrier)
    assert await _stopped(intruder, console, forbidden, after, samples) == 0


@pytest.mark.parametrize("topic", ["robot.cmd.motion", "plan.result", "routing.summary"])
async def test_the_cell_pc_takes_from_the_link_only_the_robot_hosts_topics(
    hosts: TwoHosts, samples: dict[type[Message], Message], topic: str
) -> None:
    """A session with the robot host router's login gets no more than that router would."""
    impostor = await hosts.open("cell_pc", LINK_USER)
    recorder = await hosts.open("cell_pc", keys.RECORDER)
    forbidden, barrier = keys.topic(topic), keys.topic("robot.state")
    assert await _stopped(impostor, recorder, forbidden, barrier, samples) == 0


@pytest.mark.parametrize("topic", ["robot.state", "sim.cmd", "plan.result", "tactile.frame"])
async def test_the_robot_host_takes_from_the_link_only_what_is_addressed_to_it(
    rogue: TwoHosts, samples: dict[type[Message], Message], topic: str
) -> None:
    """Behind a cell PC router that lets everything through, the robot host's own router
    still takes from the link only commands to its services and presence."""
    intruder = await rogue.open("cell_pc", INTRUDER)
    console = await rogue.open("robot", keys.OPERATOR)
    forbidden, barrier = keys.topic(topic), keys.topic("robot.cmd.motion")
    assert await _stopped(intruder, console, forbidden, barrier, samples) == 0


async def test_presence_crosses_both_ways(hosts: TwoHosts) -> None:
    supervisor = await hosts.open("cell_pc", keys.ROUTING_SUPERVISOR)
    gateway = await hosts.open("robot", keys.ROBOT_GATEWAY)
    on_cell_pc = supervisor.watch_alive(keys.alive_all(CELL))
    on_robot = gateway.watch_alive(keys.alive_all(CELL))
    supervisor.declare_alive(keys.alive(CELL, keys.ROUTING_SUPERVISOR))
    gateway.declare_alive(keys.alive(CELL, keys.ROBOT_GATEWAY))
    both = {keys.alive(CELL, keys.ROUTING_SUPERVISOR), keys.alive(CELL, keys.ROBOT_GATEWAY)}
    await asyncio.wait_for(on_cell_pc.wait_for(both), WAIT_S)
    await asyncio.wait_for(on_robot.wait_for(both), WAIT_S)


async def _health(owner: str) -> Health:
    return Health(service=owner, pid=1, state="ready", healthy=True, uptime_s=1.0)


async def _ask_health(asker: ZenohBus, owner: str) -> Health:
    """The owner's health, asked until its queryable is known on the asker's host."""
    for _ in range(int(WAIT_S / RETRY_S)):
        with contextlib.suppress(BusError):
            return await asker.request(
                keys.health(owner).key(CELL), Empty(), Health, timeout_s=RETRY_S
            )
    raise AssertionError(f"{owner}'s health never answered")


@pytest.mark.parametrize(
    ("owner", "owner_host", "asker_host"),
    [(keys.ROBOT_GATEWAY, "robot", "cell_pc"), (keys.SHAPE_ESTIMATOR, "cell_pc", "robot")],
)
async def test_health_is_answered_across(
    hosts: TwoHosts, owner: str, owner_host: Host, asker_host: Host
) -> None:
    service = await hosts.open(owner_host, owner)
    server = service.serve(keys.health(owner).key(CELL), Empty, lambda _: _health(owner))
    asker = await hosts.open(asker_host, keys.OPERATOR)
    async with asyncio.TaskGroup() as tg:
        task = tg.create_task(server.run())
        assert (await _ask_health(asker, owner)).service == owner
        task.cancel()


async def test_the_estimator_is_not_asked_from_the_robot_host(
    hosts: TwoHosts, samples: dict[type[Message], Message]
) -> None:
    """Its queryable is not declared across: once its health (declared after it, on the same
    session) answers on the robot host, the estimate query from there reaches nobody."""
    asked: list[ShapeRequest] = []

    async def answer(request: ShapeRequest) -> CableShape:
        asked.append(request)
        shape = samples[CableShape]
        assert isinstance(shape, CableShape)
        return shape

    estimator = await hosts.open("cell_pc", keys.SHAPE_ESTIMATOR)
    estimate = estimator.serve(keys.query("shape.request").key(CELL), ShapeRequest, answer)
    health = estimator.serve(
        keys.health(keys.SHAPE_ESTIMATOR).key(CELL), Empty, lambda _: _health("shape_estimator")
    )
    console = await hosts.open("robot", keys.OPERATOR)
    async with asyncio.TaskGroup() as tg:
        tasks = [tg.create_task(estimate.run()), tg.create_task(health.run())]
        await _ask_health(console, keys.SHAPE_ESTIMATOR)
        with pytest.raises(BusError):
            await console.request(
                keys.query("shape.request").key(CELL),
                samples[ShapeRequest],
                CableShape,
                timeout_s=WAIT_S,
            )
        for task in tasks:
            task.cancel()
    assert asked == []
