"""Mutual TLS on the cell's router, with certificates made by `cableroute deploy certs`.

The cell's certificates come from `make_cell_certs` (the cryptography package); a client
of another CA gets its certificate from trustme. Every client shows a certificate of the
cell CA and its password; access control matches users by username or, with
`cert_common_names`, by the certificate's common name.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
import trustme
import zenoh

from services.commands import deploy
from shared import keys
from shared.bus import ZenohBus
from shared.codec import encode, encoding_for
from shared.deployment.launcher import free_port
from shared.deployment.tls_certs import CellCerts, make_cell_certs
from shared.deployment.zenoh_acl import (
    RouterTls,
    SubjectKind,
    render_client_tls_json5,
    secure_router_config,
    users,
)
from shared.deployment.zenoh_credentials import new_passwords, write_credentials
from shared.errors import BusError
from shared.messages import Health, MotionRequest
from shared.testing import example_messages
from shared.zenoh_config import client_config

pytestmark = [
    pytest.mark.integration,
    pytest.mark.timeout(90),
]

CELL = "tls"
WAIT_S = 10.0


@dataclass
class TlsCell:
    """A router with mutual TLS, the certificates and the passwords of its users."""

    endpoint: str
    certs: CellCerts
    passwords: dict[str, str]
    directory: Path
    opened: list[ZenohBus] = field(default_factory=list)

    def client_file(self, user: str, certs: CellCerts | None = None) -> Path:
        """A client JSON5 with `user`'s certificate (from `certs`, default the cell's)."""
        chosen = certs or self.certs
        cert, key = chosen.clients[user]
        path = self.directory / f"{user}-{id(chosen)}.json5"
        path.write_text(render_client_tls_json5(user, chosen.ca, cert, key), encoding="utf-8")
        return path

    async def open(self, user: str, base: Path | None) -> ZenohBus:
        """A client as `user` with its password and the TLS configuration `base`."""
        conf = client_config(
            [self.endpoint],
            base_file=base,
            user=user,
            password=self.passwords[user],
            connect_timeout_ms=1000,
        )
        bus = await ZenohBus.open(conf)
        self.opened.append(bus)
        return bus


@pytest.fixture(scope="module")
def certs(tmp_path_factory: pytest.TempPathFactory) -> CellCerts:
    """The cell's certificates, made once for the module."""
    return make_cell_certs(tmp_path_factory.mktemp("certs"), CELL, users(), ["127.0.0.1"])


async def _tls_cell(
    tmp_path: Path, certs: CellCerts, subject: SubjectKind
) -> AsyncIterator[TlsCell]:
    endpoint = f"tls/127.0.0.1:{free_port()}"
    passwords = new_passwords(users())
    dictionary = write_credentials(tmp_path / "credentials", passwords)
    tls = RouterTls(certs.ca, *certs.router)
    conf = secure_router_config(CELL, [endpoint], dictionary, tls=tls, subject=subject)
    router = await asyncio.to_thread(zenoh.open, conf)
    cell = TlsCell(endpoint, certs, passwords, tmp_path)
    try:
        yield cell
    finally:
        for bus in cell.opened:
            bus.close()
        router.close()  # type: ignore[no-untyped-call]


@pytest.fixture(params=["usernames", "cert_common_names"])
async def cell(
    tmp_path: Path, certs: CellCerts, request: pytest.FixtureRequest
) -> AsyncIterator[TlsCell]:
    """The TLS router, matching users by name and by certificate."""
    async for c in _tls_cell(tmp_path, certs, request.param):
        yield c


async def test_certificate_and_password_connect_and_the_acl_holds(
    cell: TlsCell, rng: np.random.Generator
) -> None:
    motion = next(m for m in example_messages(rng) if isinstance(m, MotionRequest))
    key = keys.topic("robot.cmd.motion").key(CELL)
    gateway = await cell.open(keys.ROBOT_GATEWAY, cell.client_file(keys.ROBOT_GATEWAY))
    commands = gateway.subscribe(key, MotionRequest, latest_only=False)

    intruder = await cell.open(keys.FIELD_PLANNER, cell.client_file(keys.FIELD_PLANNER))
    await intruder.wait_for_subscribers(key, MotionRequest, timeout_s=WAIT_S)
    intruder.put_raw(key, encode(motion), encoding_for(MotionRequest))
    # Barrier: the intruder's own heartbeat, put until the gateway's session has one.
    heartbeat = keys.heartbeat(keys.FIELD_PLANNER).key(CELL)
    beats = gateway.subscribe(heartbeat, Health, latest_only=False)
    await intruder.wait_for_subscribers(heartbeat, Health, timeout_s=WAIT_S)
    health = Health(service="field_planner", pid=1, state="ready", healthy=True, uptime_s=1.0)
    for _ in range(50):
        intruder.put_raw(heartbeat, encode(health), encoding_for(Health))
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(beats.wait_received(1), 0.2)
            break
    assert beats.received >= 1
    assert commands.received == 0

    supervisor = await cell.open(keys.ROUTING_SUPERVISOR, cell.client_file(keys.ROUTING_SUPERVISOR))
    await supervisor.wait_for_subscribers(key, MotionRequest, timeout_s=WAIT_S)
    supervisor.put_raw(key, encode(motion), encoding_for(MotionRequest))
    await asyncio.wait_for(commands.wait_received(1), WAIT_S)


async def test_no_certificate_is_refused(cell: TlsCell) -> None:
    no_cert = cell.directory / "no-cert.json5"
    no_cert.write_text(
        json.dumps({"transport": {"link": {"tls": {"root_ca_certificate": str(cell.certs.ca)}}}}),
        encoding="utf-8",
    )
    with pytest.raises(BusError):
        await cell.open(keys.ROUTING_SUPERVISOR, no_cert)


async def test_a_certificate_of_another_ca_is_refused(cell: TlsCell, tmp_path: Path) -> None:
    stranger = trustme.CA().issue_cert("stranger.example", common_name=keys.ROUTING_SUPERVISOR)
    cert, key = tmp_path / "stranger.pem", tmp_path / "stranger.key"
    stranger.cert_chain_pems[0].write_to_path(str(cert))
    stranger.private_key_pem.write_to_path(str(key))
    # Trust the real CA for the router, but show a client certificate of the other CA.
    path = tmp_path / "other-client.json5"
    path.write_text(
        render_client_tls_json5(keys.ROUTING_SUPERVISOR, cell.certs.ca, cert, key),
        encoding="utf-8",
    )
    with pytest.raises(BusError):
        await cell.open(keys.ROUTING_SUPERVISOR, path)


def test_deploy_certs_writes_certificates_and_client_configs(tmp_path: Path) -> None:
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command", required=True)
    deploy.register(sub)
    out = tmp_path / "tls"
    args = parser.parse_args(["deploy", "certs", "--out", str(out), "--host", "10.1.2.3"])
    assert args.func(args) == 0
    for user in users():
        assert (out / f"{user}.pem").is_file()
        assert (out / f"{user}.key").stat().st_mode & 0o077 == 0
        assert (out / f"{user}.json5").is_file()
    gateway = zenoh.Config.from_file(str(out / "robot_gateway.json5"))
    assert (
        gateway.get_json("transport/link/tls/connect_private_key")
        == '"/run/credentials/cableroute-robot_gateway.service/tls.key"'
    )
    operator = zenoh.Config.from_file(str(out / "operator.json5"))
    assert operator.get_json("transport/link/tls/connect_private_key") == (
        '"/etc/cableroute/tls/operator.key"'
    )
