"""Access control for a cell on two hosts: each host's router, and the link between them.

The robot host runs the services of `robot_side` as clients of its own router, which logs
in to the cell PC's router as `LINK_USER` and is the only path between the hosts. Each
router gives the users of its host the single-router rights (`zenoh_acl.access_control`;
the operator is a user on both hosts) and the other router, one more subject, only what
`crossing` lets across, checked both ways at both ends (what a router sends over the link,
and what it accepts from it):
- to the cell PC: every topic a robot-host user may put (the recorder records every key),
  their liveliness tokens, their health queryables and replies;
- to the robot host: the topics a cell-PC user may put that are addressed to a robot-host
  service (the key's service segment: motion, gripper, stop, sim faults), every heartbeat
  and liveliness token (presence; the supervisor's heartbeat is the gateway's deadman),
  the cell PC's health queryables and replies;
- both ways: queries of what the other side serves; subscriber and liveliness declarations
  and liveliness queries on the cell (they carry no data; what data flows is gated above).
The cell PC's router knows the link by its login. The robot host's router opened the link
and sees no login from the other end: it knows the link by the network interface it runs
on, so that router listens on loopback and Unix sockets only.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path, PurePath
from typing import Any, Literal

import zenoh

from shared import keys
from shared.deployment.zenoh_acl import allow_rule, grants, json5_text, router_settings, users
from shared.deployment.zenoh_credentials import (
    DICTIONARY_FILE,
    new_passwords,
    write_credentials,
    write_login,
)

# The robot host's router logs in to the cell PC's router as this user.
LINK_USER = "robot_router"
# The services next to the robot: the gateways and what fakes their devices.
ROBOT_SIDE = (keys.SIM_CELL, keys.SIM_DEVICES, keys.TACTILE_GATEWAY, keys.ROBOT_GATEWAY)
# Users who may log in on either host (a console at the robot, and at the cell PC).
BOTH_HOSTS = (keys.OPERATOR,)
# Asks the queries other than health (estimate, plan), which never cross: it stays on the
# cell PC with their owners.
ASKER = keys.ROUTING_SUPERVISOR

Host = Literal["cell_pc", "robot"]
HOSTS: tuple[Host, ...] = ("cell_pc", "robot")

LINK_READ = ("declare_subscriber", "declare_liveliness_subscriber", "liveliness_query")
_LOCAL_PREFIXES = ("unixsock-stream/", "tcp/127.", "tcp/[::1]", "tcp/localhost:")


@dataclass(frozen=True)
class Crossing:
    """What the link carries one way (sorted keys): puts, liveliness tokens, and the
    queryables declared across and answered (their queries come the other way)."""

    put: tuple[str, ...]
    alive: tuple[str, ...]
    serve: tuple[str, ...]


@dataclass(frozen=True)
class Split:
    """The users of each host of a cell (the `BOTH_HOSTS` users on both)."""

    cell_pc: tuple[str, ...]
    robot: tuple[str, ...]

    def of(self, host: Host) -> tuple[str, ...]:
        """The users of `host`."""
        return self.cell_pc if host == "cell_pc" else self.robot


def split(services: Sequence[str] = (), robot_side: Sequence[str] = ROBOT_SIDE) -> Split:
    """Every user of the cell on its host: `robot_side` on the robot, the rest on the cell PC."""
    everyone = users(services)
    unknown = sorted(set(robot_side) - set(everyone))
    if unknown:
        raise ValueError(f"robot side: no such service {unknown}; known: {list(everyone)}")
    asked = {q.owner for q in keys.QUERIES if not _is_health(q)}
    stays = sorted(set(robot_side) & (asked | {ASKER, *BOTH_HOSTS}))
    if stays:
        raise ValueError(f"robot side: {stays} must stay on the cell PC")
    robot = tuple(u for u in everyone if u in robot_side or u in BOTH_HOSTS)
    cell_pc = tuple(u for u in everyone if u not in robot_side)
    if len(robot) == len(BOTH_HOSTS):
        raise ValueError("robot side: no service on the robot host")
    return Split(cell_pc, robot)


def _service_of(segment: str) -> str:
    """The service whose keys sit under a key's service segment (`sim/`: the sim cell's)."""
    return keys.SIM_CELL if segment == keys.SIM else segment


def _is_heartbeat(spec: keys.TopicSpec) -> bool:
    try:
        return keys.heartbeat(spec.publisher) == spec
    except KeyError:
        return False


def _is_health(spec: keys.QuerySpec) -> bool:
    try:
        return keys.health(spec.owner) == spec
    except KeyError:
        return False


def crossing(cell: str, senders: Sequence[str], receivers: Sequence[str]) -> Crossing:
    """What the link carries from the host of `senders` to the host of `receivers`.

    A topic crosses when one of `senders` may put it (`zenoh_acl.grants`) and the other host
    wants it: every topic if the recorder is there, else those addressed to its services
    and heartbeats. Health queryables cross; the other queries stay with their asker.
    """
    by_key = {t.key(cell): t for t in keys.TOPICS}
    queries = {q.key(cell): q for q in keys.QUERIES}
    wants_all = keys.RECORDER in receivers
    put: set[str] = set()
    alive: set[str] = set()
    serve: set[str] = set()
    for user in senders:
        g = grants(cell, user)
        for key in g.put:
            spec = by_key[key]
            if wants_all or _service_of(spec.owner) in receivers or _is_heartbeat(spec):
                put.add(key)
        alive.update(g.alive)
        serve.update(k for k in g.serve if _is_health(queries[k]))
    return Crossing(tuple(sorted(put)), tuple(sorted(alive)), tuple(sorted(serve)))


def _link_rules(cell: str, incoming: Crossing, outgoing: Crossing) -> list[dict[str, Any]]:
    """The rules of the other router's subject on one router: what it accepts (ingress) and
    what it sends (egress) over the link."""
    rules = [allow_rule("link.read", ["ingress", "egress"], LINK_READ, [keys.everything(cell)])]
    for flow, here, there in (("ingress", incoming, outgoing), ("egress", outgoing, incoming)):
        for suffix, messages, exprs in (
            ("put", ["put"], here.put),
            ("alive", ["liveliness_token"], here.alive),
            ("serve", ["declare_queryable", "reply"], here.serve),
            ("query", ["query"], there.serve),
        ):
            if exprs:
                rules.append(allow_rule(f"link.{flow}.{suffix}", [flow], messages, exprs))
    return rules


def _check_local(listen: Iterable[str]) -> None:
    for endpoint in listen:
        if not endpoint.startswith(_LOCAL_PREFIXES):
            raise ValueError(
                "the robot host's router knows the link by its interface: it may listen on"
                f" loopback or Unix sockets only, got {endpoint}"
            )


def link_router_settings(
    cell: str,
    host: Host,
    listen: Sequence[str],
    credentials_file: PurePath,
    link: str,
    *,
    link_interface: str | None = None,
    services: Sequence[str] = (),
    robot_side: Sequence[str] = ROBOT_SIDE,
) -> dict[str, Any]:
    """One host's router: its users' single-router rights, the other router's `crossing`.

    `link` is the cell PC's endpoint for the robot host's router (it listens there, the
    robot's connects to it); `link_interface` is the robot host's interface towards it.
    """
    sides = split(services, robot_side)
    if host == "cell_pc":
        if link not in listen:
            raise ValueError(f"the cell PC's router must listen on the link {link}: {list(listen)}")
        subject: dict[str, Any] = {"usernames": [LINK_USER]}
        incoming = crossing(cell, sides.robot, sides.cell_pc)
        outgoing = crossing(cell, sides.cell_pc, sides.robot)
    else:
        if not link_interface:
            raise ValueError("the robot host's router needs the interface the link runs on")
        _check_local(listen)
        subject = {"interfaces": [link_interface]}
        incoming = crossing(cell, sides.cell_pc, sides.robot)
        outgoing = crossing(cell, sides.robot, sides.cell_pc)
    settings = router_settings(cell, listen, credentials_file, sides.of(host))
    acl = settings["access_control"]
    acl["rules"] += _link_rules(cell, incoming, outgoing)
    acl["subjects"].append({"id": "link", **subject})
    link_rule_ids = [r["id"] for r in acl["rules"] if r["id"].startswith("link.")]
    acl["policies"].append({"id": "link", "rules": link_rule_ids, "subjects": ["link"]})
    if host == "robot":
        settings["connect"] = {"endpoints": [link]}
    return settings


_HEADER = """\
// The Zenoh router of cableroute cell {cell} on its {host} host (a cell on two hosts).
// Generated by `cableroute deploy zenoh --two-hosts` from shared/keys.py and the graph's
// services (shared/deployment/zenoh_link.py): do not edit, regenerate.
// The robot host's router logs in to the cell PC's router as {link_user} (its password in
// CABLEROUTE_ZENOH_USER / CABLEROUTE_ZENOH_PASSWORD of the router's environment); each
// router lets across only what deploy/zenoh/README.md ("Two hosts") lists.
"""


def render_link_router_json5(
    cell: str,
    host: Host,
    listen: Sequence[str],
    credentials_file: PurePath,
    link: str,
    *,
    link_interface: str | None = None,
    services: Sequence[str] = (),
    robot_side: Sequence[str] = ROBOT_SIDE,
) -> str:
    """The router's JSON5 file for one host of a cell on two hosts."""
    settings = link_router_settings(
        cell,
        host,
        listen,
        credentials_file,
        link,
        link_interface=link_interface,
        services=services,
        robot_side=robot_side,
    )
    header = _HEADER.format(cell=keys.check_name("cell", cell), host=host, link_user=LINK_USER)
    return header + json5_text(settings) + "\n"


def write_two_host_credentials(
    out_dir: Path, services: Sequence[str] = (), robot_side: Sequence[str] = ROBOT_SIDE
) -> dict[Host, dict[str, str]]:
    """Fresh passwords per host, so the robot host holds none of the cell PC's but the
    link's: `out_dir/<host>/` gets that host's dictionary and users' env files, and
    `out_dir/robot/` also the login of its router (`LINK_USER.env`). The passwords by host."""
    sides = split(services, robot_side)
    passwords: dict[Host, dict[str, str]] = {
        "cell_pc": new_passwords([*sides.cell_pc, LINK_USER]),
        "robot": new_passwords(sides.robot),
    }
    for host in HOSTS:
        write_credentials(out_dir / host, passwords[host])
    write_login(out_dir / "robot", LINK_USER, passwords["cell_pc"][LINK_USER])
    return passwords


def dictionary_of(out_dir: Path, host: Host) -> Path:
    """Where `write_two_host_credentials` put `host`'s dictionary."""
    return out_dir / host / DICTIONARY_FILE


def log_in(conf: zenoh.Config, user: str, password: str) -> None:
    """Make a router log in as `user` to the routers it connects to (its dictionary stays
    for the clients that log in to it)."""
    conf.insert_json5("transport/auth/usrpwd/user", json.dumps(user))
    conf.insert_json5("transport/auth/usrpwd/password", json.dumps(password))
