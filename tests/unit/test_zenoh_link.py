"""The two-host link's access control: what crosses is derived from the topic table."""

from __future__ import annotations

import argparse
import json
from pathlib import Path, PurePosixPath

import pytest
import zenoh

from services.commands import deploy
from services.commands.packaged import default_graph
from services.robot_gateway.app import run_gateway
from services.robot_gateway.drivers.base import PathCommand, RobotSample
from services.robot_gateway.settings import Settings
from services.router.app import load_config
from shared import keys
from shared.deployment.zenoh_acl import grants, render_router_json5, users
from shared.deployment.zenoh_credentials import (
    PASSWORD_ENV,
    USER_ENV,
    new_passwords,
    read_dictionary,
    write_credentials,
)
from shared.deployment.zenoh_link import (
    BOTH_HOSTS,
    HOSTS,
    LINK_USER,
    ROBOT_SIDE,
    Crossing,
    Host,
    crossing,
    dictionary_of,
    link_router_settings,
    render_link_router_json5,
    split,
)
from shared.errors import BusError, ConfigError, DriverError
from shared.runtime import ServiceContext
from shared.testing.fake_clock import FakeClock
from shared.testing.memory_bus import InMemoryBus

CELL = "c1"
LINK = "tcp/10.0.0.1:7447"
LISTEN: dict[Host, list[str]] = {
    "cell_pc": [LINK, "tcp/127.0.0.1:7447"],
    "robot": ["tcp/127.0.0.1:7447"],
}
DICTIONARY = PurePosixPath("/etc/cableroute/zenoh/credentials.txt")


def _ways() -> tuple[Crossing, Crossing]:
    """(to the robot host, to the cell PC)."""
    sides = split()
    return crossing(CELL, sides.cell_pc, sides.robot), crossing(CELL, sides.robot, sides.cell_pc)


def _key(name: str) -> str:
    return keys.topic(name).key(CELL)


def test_every_user_is_on_a_host_and_only_the_operator_on_both() -> None:
    sides = split()
    assert set(sides.cell_pc) | set(sides.robot) == set(users())
    assert set(sides.cell_pc) & set(sides.robot) == set(BOTH_HOSTS)
    assert set(sides.robot) == {*ROBOT_SIDE, *BOTH_HOSTS}


@pytest.mark.parametrize(
    ("robot_side", "message"),
    [
        ((keys.ROBOT_GATEWAY, "nobody"), "no such service"),
        ((keys.ROBOT_GATEWAY, keys.SHAPE_ESTIMATOR), "must stay on the cell PC"),
        ((keys.ROUTING_SUPERVISOR,), "must stay on the cell PC"),
        ((keys.OPERATOR,), "must stay on the cell PC"),
        ((), "no service on the robot host"),
    ],
)
def test_a_bad_robot_side_is_refused(robot_side: tuple[str, ...], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        split(robot_side=robot_side)


def test_the_robot_host_gets_the_commands_addressed_to_it_and_heartbeats() -> None:
    to_robot, _ = _ways()
    commands = {
        _key(n)
        for n in ("robot.cmd.motion", "robot.cmd.gripper", "robot.cmd.stop", "routing.keepalive")
    }
    beats = {keys.heartbeat(u).key(CELL) for u in split().cell_pc if u != keys.OPERATOR}
    assert set(to_robot.put) == commands | beats | {_key("sim.fault"), _key("sim.disturb")}


def test_the_cell_pc_gets_everything_the_robot_hosts_users_may_put() -> None:
    _, to_cell_pc = _ways()
    expected = {k for u in split().robot for k in grants(CELL, u).put}
    assert set(to_cell_pc.put) == expected
    for name in ("robot.state", "tactile.frame", "sim.truth", "robot_gateway.heartbeat"):
        assert _key(name) in to_cell_pc.put


def test_nothing_crosses_that_its_sender_may_not_put() -> None:
    sides = split()
    for senders, way in zip((sides.cell_pc, sides.robot), _ways(), strict=True):
        allowed = {k for u in senders for k in grants(CELL, u).put}
        assert set(way.put) <= allowed
        assert set(way.alive) == {keys.alive(CELL, u) for u in senders}


def test_only_health_queryables_cross() -> None:
    to_robot, to_cell_pc = _ways()
    sides = split()
    assert set(to_cell_pc.serve) == {
        keys.health(u).key(CELL) for u in sides.robot if u != keys.OPERATOR
    }
    assert keys.query("shape.request").key(CELL) not in to_robot.serve
    assert keys.query("plan.request").key(CELL) not in to_robot.serve
    assert keys.health(keys.SHAPE_ESTIMATOR).key(CELL) in to_robot.serve


class _NoRobot:
    """A driver whose robot never answers: the gateway gives up after subscribing."""

    async def open(self) -> None:
        raise DriverError("no robot here")

    async def close(self) -> None:
        pass

    async def next_sample(self) -> RobotSample:
        raise AssertionError("never opened")

    async def follow(self, path: PathCommand) -> None:
        raise AssertionError("never opened")

    async def halt(self) -> None:
        raise AssertionError("never opened")

    async def set_gripper(self, opening_m: float, max_force_n: float) -> None:
        raise AssertionError("never opened")


async def _subscribed(bus: InMemoryBus, spec: keys.TopicSpec) -> bool:
    try:
        await bus.wait_for_subscribers(spec.key(CELL), spec.message, timeout_s=0.0)
    except BusError:
        return False
    return True


async def test_what_the_robot_gateway_subscribes_to_from_the_cell_pc_crosses() -> None:
    """Its subscriptions as its own code makes them (it subscribes before opening its
    driver); the deadman's heartbeat among them."""
    clock = FakeClock()
    bus = InMemoryBus(clock)
    ctx = ServiceContext(keys.ROBOT_GATEWAY, Settings(cell=CELL), bus, clock, 0.0)
    with pytest.raises(DriverError):
        await run_gateway(ctx, _NoRobot())
    subscribed = [t for t in keys.TOPICS if await _subscribed(bus, t)]
    assert keys.heartbeat(keys.ROUTING_SUPERVISOR) in subscribed
    to_robot, _ = _ways()
    from_cell_pc = {k for u in split().cell_pc for k in grants(CELL, u).put}
    needed = {t.key(CELL) for t in subscribed} & from_cell_pc
    assert needed
    assert needed <= set(to_robot.put)


@pytest.mark.parametrize("host", HOSTS)
def test_each_router_checks_the_link_both_ways(host: Host) -> None:
    settings = link_router_settings(
        CELL, host, LISTEN[host], DICTIONARY, LINK, link_interface="eth0"
    )
    acl = settings["access_control"]
    (policy,) = [p for p in acl["policies"] if p["subjects"] == ["link"]]
    rules = {r["id"]: r for r in acl["rules"]}
    flows = {f for rule_id in policy["rules"] for f in rules[rule_id]["flows"]}
    assert flows == {"ingress", "egress"}
    to_robot, to_cell_pc = _ways()
    incoming, outgoing = (to_robot, to_cell_pc) if host == "robot" else (to_cell_pc, to_robot)
    assert rules["link.ingress.put"]["key_exprs"] == list(incoming.put)
    assert rules["link.egress.put"]["key_exprs"] == list(outgoing.put)
    (subject,) = [s for s in acl["subjects"] if s["id"] == "link"]
    assert subject == (
        {"id": "link", "interfaces": ["eth0"]}
        if host == "robot"
        else {"id": "link", "usernames": [LINK_USER]}
    )
    users_here = {u for s in acl["subjects"] if s["id"] == "cell.users" for u in s["usernames"]}
    assert users_here == set(split().robot if host == "robot" else split().cell_pc)
    assert settings["connect"]["endpoints"] == ([LINK] if host == "robot" else [])
    zenoh.Config.from_json5(json.dumps(settings))


def test_the_robot_hosts_router_listens_only_locally_and_knows_its_interface() -> None:
    with pytest.raises(ValueError, match="loopback or Unix sockets only"):
        link_router_settings(CELL, "robot", [LINK], DICTIONARY, LINK, link_interface="eth0")
    with pytest.raises(ValueError, match="interface"):
        link_router_settings(CELL, "robot", LISTEN["robot"], DICTIONARY, LINK)
    with pytest.raises(ValueError, match="must listen on the link"):
        link_router_settings(CELL, "cell_pc", ["tcp/127.0.0.1:7447"], DICTIONARY, LINK)


def _cli(argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command", required=True)
    deploy.register(sub)
    args = parser.parse_args(argv)
    code: int = args.func(args)
    return code


def test_deploy_zenoh_and_credentials_for_two_hosts(tmp_path: Path) -> None:
    link = ["--link", LINK, "--cell", CELL]
    robot_args = ["--two-hosts", "robot", "--link-interface", "eth0", *link]
    assert _cli(["deploy", "zenoh", "--out", str(tmp_path / "r"), *robot_args]) == 0
    cell_pc_args = ["--two-hosts", "cell_pc", *link]
    assert _cli(["deploy", "zenoh", "--out", str(tmp_path / "c"), *cell_pc_args]) == 0
    assert _cli(["deploy", "credentials", "--out", str(tmp_path / "k"), "--two-hosts"]) == 0
    folders: tuple[tuple[Host, str], ...] = (("robot", "r"), ("cell_pc", "c"))
    for host, folder in folders:
        text = (tmp_path / folder / "router.json5").read_text(encoding="utf-8")
        assert text == render_link_router_json5(
            CELL,
            host,
            LISTEN[host],
            DICTIONARY,
            LINK,
            link_interface="eth0",
            services=default_graph().names,
        )
    sides = split()
    cell_pc = read_dictionary(dictionary_of(tmp_path / "k", "cell_pc"))
    robot = read_dictionary(dictionary_of(tmp_path / "k", "robot"))
    assert set(cell_pc) == {*sides.cell_pc, LINK_USER}
    assert set(robot) == set(sides.robot)
    assert cell_pc[keys.OPERATOR] != robot[keys.OPERATOR]  # a robot host knows no PC password
    login = (tmp_path / "k" / "robot" / f"{LINK_USER}.env").read_text(encoding="utf-8")
    assert cell_pc[LINK_USER] in login


def test_the_router_logs_in_to_the_router_it_connects_to(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    dictionary = write_credentials(tmp_path / "k", new_passwords(list(split().robot)))
    config = tmp_path / "router.json5"
    config.write_text(
        render_link_router_json5(
            CELL, "robot", LISTEN["robot"], dictionary, LINK, link_interface="eth0"
        ),
        encoding="utf-8",
    )
    monkeypatch.setenv(USER_ENV, LINK_USER)
    monkeypatch.setenv(PASSWORD_ENV, "secret")
    login = "transport/auth/usrpwd"
    conf = load_config(config)
    assert json.loads(conf.get_json(f"{login}/user")) == LINK_USER
    assert json.loads(conf.get_json(f"{login}/password")) == "secret"
    assert json.loads(conf.get_json(f"{login}/dictionary_file")) == str(dictionary)
    alone = tmp_path / "alone.json5"  # connects nowhere: logs in nowhere
    alone.write_text(render_router_json5(CELL, LISTEN["robot"], dictionary), encoding="utf-8")
    assert json.loads(load_config(alone).get_json(f"{login}/user")) is None
    monkeypatch.delenv(PASSWORD_ENV)
    with pytest.raises(ConfigError, match=PASSWORD_ENV):
        load_config(config)
