"""The cell's Zenoh access control, generated from the topic table, and the router's config.

Deny by default. Every Zenoh user is a service of the cell's graph, a publisher of a topic
or the owner of a query (so the operator, who sends `cmd/stop`, is a user of its own). Then:
- each user may put only on the topics whose `publisher` it is (`TOPICS`), plus the extra
  grants below (the supervisor may send the operator stop too): only the routing
  supervisor moves the robot, only each gateway publishes its own state;
- each user may declare the queryables of the queries it owns (`QUERIES`) and reply on
  them, and declare its own liveliness token (`keys.alive`);
- every authenticated user may subscribe to, query and watch the liveliness of any key of
  the cell, and the router may send it anything of the cell (what arrives was let in above).
Nothing may `delete`. Keys outside `cableroute/<cell>/**` (the admin space too) are denied.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path, PurePath
from typing import Any, Literal

import zenoh

from shared import keys
from shared.deployment.zenoh_credentials import new_passwords, user_env, write_credentials

# Topics some user other than the table's publisher may also put on.
EXTRA_PUBLISHERS: Mapping[str, tuple[str, ...]] = {
    "robot.cmd.stop": (keys.ROUTING_SUPERVISOR,),
}

# What every authenticated user may send into the router (ingress) on any key of the cell.
READ_MESSAGES = ("declare_subscriber", "query", "declare_liveliness_subscriber", "liveliness_query")
# What the router may send to every authenticated user (egress) on any key of the cell.
RECEIVE_MESSAGES = (
    "put",
    "declare_subscriber",
    "query",
    "declare_queryable",
    "reply",
    "liveliness_token",
    "declare_liveliness_subscriber",
    "liveliness_query",
)

DEFAULT_LEASE_MS = 1000

# How access control knows a user: its Zenoh username, or its TLS client certificate's CN.
SubjectKind = Literal["usernames", "cert_common_names"]


@dataclass(frozen=True)
class RouterTls:
    """Mutual TLS on the router: the cell CA, the router's certificate and key (paths)."""

    ca: PurePath
    certificate: PurePath
    private_key: PurePath

    def section(self) -> dict[str, Any]:
        """`transport/link/tls` of the router: clients must show a certificate of the CA."""
        return {
            "root_ca_certificate": str(self.ca),
            "listen_certificate": str(self.certificate),
            "listen_private_key": str(self.private_key),
            "enable_mtls": True,
        }


def client_tls_section(
    ca: PurePath, certificate: PurePath, private_key: PurePath
) -> dict[str, Any]:
    """`transport/link/tls` of a client that logs in with its own certificate."""
    return {
        "root_ca_certificate": str(ca),
        "connect_certificate": str(certificate),
        "connect_private_key": str(private_key),
        "enable_mtls": True,
    }


@dataclass(frozen=True)
class Grants:
    """The keys one user may publish, serve and hold a liveliness token on (sorted)."""

    user: str
    put: tuple[str, ...]
    serve: tuple[str, ...]
    alive: tuple[str, ...]


def users(services: Sequence[str] = ()) -> tuple[str, ...]:
    """Every Zenoh user of a cell: the graph's `services`, every publisher and query owner,
    in a stable order."""
    names = list(services)
    names += [t.publisher for t in keys.TOPICS]
    names += [q.owner for q in keys.QUERIES]
    names += [u for extra in EXTRA_PUBLISHERS.values() for u in extra]
    return tuple(dict.fromkeys(names))


def grants(cell: str, user: str) -> Grants:
    """What `user` may publish and serve in `cell`, from `TOPICS` and `QUERIES`."""
    put = {t.key(cell) for t in keys.TOPICS if t.publisher == user}
    put |= {keys.topic(name).key(cell) for name, us in EXTRA_PUBLISHERS.items() if user in us}
    serve = {q.key(cell) for q in keys.QUERIES if q.owner == user}
    return Grants(user, tuple(sorted(put)), tuple(sorted(serve)), (keys.alive(cell, user),))


def allow_rule(
    rule_id: str, flows: Iterable[str], messages: Iterable[str], exprs: Iterable[str]
) -> dict[str, Any]:
    """An `allow` rule of access control: these messages, these flows, these key expressions."""
    return {
        "id": rule_id,
        "permission": "allow",
        "flows": list(flows),
        "messages": list(messages),
        "key_exprs": list(exprs),
    }


def access_control(
    cell: str, all_users: Sequence[str], subject: SubjectKind = "usernames"
) -> dict[str, Any]:
    """The `access_control` section for `cell`; users matched by name or certificate CN."""
    if not all_users:
        raise ValueError("access control needs at least one user")
    everything = keys.everything(cell)
    rules = [
        allow_rule("cell.read", ["ingress"], READ_MESSAGES, [everything]),
        allow_rule("cell.receive", ["egress"], RECEIVE_MESSAGES, [everything]),
    ]
    subjects: list[dict[str, Any]] = [{"id": "cell.users", subject: list(all_users)}]
    policies: list[dict[str, Any]] = [
        {"id": "cell.users", "rules": ["cell.read", "cell.receive"], "subjects": ["cell.users"]}
    ]
    for user in all_users:
        g = grants(cell, user)
        own: list[str] = []
        for suffix, messages, exprs in (
            ("put", ["put"], g.put),
            ("serve", ["declare_queryable", "reply"], g.serve),
            ("alive", ["liveliness_token"], g.alive),
        ):
            if exprs:
                rules.append(allow_rule(f"{user}.{suffix}", ["ingress"], messages, exprs))
                own.append(f"{user}.{suffix}")
        if own:
            subjects.append({"id": user, subject: [user]})
            policies.append({"id": user, "rules": own, "subjects": [user]})
    return {
        "enabled": True,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    }


def router_settings(
    cell: str,
    listen: Sequence[str],
    credentials_file: PurePath,
    all_users: Sequence[str] | None = None,
    tls: RouterTls | None = None,
    subject: SubjectKind = "usernames",
) -> dict[str, Any]:
    """The whole router configuration: listen, no scouting, user/password, access control."""
    if not listen:
        raise ValueError("the router needs at least one listen endpoint")
    if tls is not None and not all(e.startswith(("tls/", "quic/")) for e in listen):
        raise ValueError(f"with TLS every endpoint must be tls/ or quic/, got {list(listen)}")
    if tls is None and subject == "cert_common_names":
        raise ValueError("certificate common names need TLS")
    link: dict[str, Any] = {"tx": {"lease": DEFAULT_LEASE_MS}}
    if tls is not None:
        link["tls"] = tls.section()
    return {
        "mode": "router",
        "listen": {"endpoints": list(listen)},
        "connect": {"endpoints": []},
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
        "transport": {
            "link": link,
            "auth": {"usrpwd": {"dictionary_file": str(credentials_file)}},
        },
        "access_control": access_control(
            cell, users() if all_users is None else all_users, subject
        ),
    }


_HEADER = """\
// The Zenoh router of cableroute cell {cell}. Generated by `cableroute deploy zenoh` from
// shared/keys.py (TOPICS, QUERIES) and the graph's services: do not edit, regenerate.
//
// listen: 127.0.0.1 only, so only processes of this PC can connect. For a cell across
// hosts, regenerate with `--listen tcp/<this PC's address on the cell network>:7447`
// (several --listen are allowed) and point the services there (CABLEROUTE_ZENOH_CONNECT).
// For TLS with client certificates see deploy/zenoh/README.md.
// Users and passwords: `cableroute deploy credentials`; the router reads the dictionary
// from $CREDENTIALS_DIRECTORY/credentials.txt under systemd, else dictionary_file below.
"""


def json5_text(value: Any, indent: int = 0) -> str:
    """JSON (valid JSON5): objects one key a line, lists of scalars on one line."""
    pad = "  " * (indent + 1)
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = [f"{pad}{json.dumps(k)}: {json5_text(v, indent + 1)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + "  " * indent + "}"
    if isinstance(value, list) and any(isinstance(v, dict | list) for v in value):
        items = [pad + json5_text(v, indent + 1) for v in value]
        return "[\n" + ",\n".join(items) + "\n" + "  " * indent + "]"
    return json.dumps(value)


def render_router_json5(
    cell: str,
    listen: Sequence[str],
    credentials_file: PurePath,
    all_users: Sequence[str] | None = None,
    tls: RouterTls | None = None,
    subject: SubjectKind = "usernames",
) -> str:
    """The router's JSON5 file: a header saying how to change it, then the settings."""
    body = json5_text(router_settings(cell, listen, credentials_file, all_users, tls, subject))
    return _HEADER.format(cell=keys.check_name("cell", cell)) + body + "\n"


def secure_router_config(
    cell: str,
    listen: Sequence[str],
    credentials_file: PurePath,
    all_users: Sequence[str] | None = None,
    tls: RouterTls | None = None,
    subject: SubjectKind = "usernames",
) -> zenoh.Config:
    """The same configuration as a Zenoh config object (the launcher, tests)."""
    text = render_router_json5(cell, listen, credentials_file, all_users, tls, subject)
    return zenoh.Config.from_json5(text)


def local_secure_cell(
    cell: str, endpoint: str, directory: Path, services: Sequence[str]
) -> tuple[zenoh.Config, dict[str, dict[str, str]]]:
    """Fresh credentials in `directory`, the router's config and each service's environment.

    For `cableroute up --secure`: the router listens on `endpoint` with authentication and
    access control; `<directory>/operator.env` logs a shell in as the operator.
    """
    passwords = new_passwords(users(services))
    unknown = set(services) - set(passwords)
    if unknown:
        raise ValueError(f"no Zenoh user for {sorted(unknown)}")
    dictionary = write_credentials(directory, passwords)
    conf = secure_router_config(cell, [endpoint], dictionary)
    return conf, {name: user_env(name, passwords[name]) for name in services}


def render_client_tls_json5(user: str, ca: PurePath, certificate: PurePath, key: PurePath) -> str:
    """A service's base Zenoh configuration for mutual TLS (CABLEROUTE_ZENOH_CONFIG_FILE)."""
    header = (
        f"// Zenoh client configuration of {keys.check_name('user', user)}: mutual TLS with the\n"
        "// cell CA. Generated by `cableroute deploy certs`; connect to a tls/ endpoint.\n"
    )
    return (
        header
        + json5_text({"transport": {"link": {"tls": client_tls_section(ca, certificate, key)}}})
        + "\n"
    )
