"""`python -m services.router`: READY, WATCHDOG, STOPPING over sd_notify, auth, exit codes."""

from __future__ import annotations

import asyncio
import os
import signal
import socket
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from shared.bus import ZenohBus
from shared.deployment.launcher import free_port
from shared.deployment.zenoh_acl import render_router_json5, users
from shared.deployment.zenoh_credentials import new_passwords, write_credentials
from shared.errors import BusError
from shared.zenoh_config import client_config

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

WAIT_S = 20.0


@pytest.fixture
def notify_socket() -> Iterator[tuple[socket.socket, str]]:
    """An abstract datagram socket like systemd's, and its $NOTIFY_SOCKET address."""
    address = f"@cableroute-test-router-{os.getpid()}-{free_port()}"
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM | socket.SOCK_CLOEXEC)
    sock.bind("\0" + address[1:])
    sock.setblocking(False)
    try:
        yield sock, address
    finally:
        sock.close()


async def _until(sock: socket.socket, wanted: str) -> list[str]:
    """Datagrams until one has the line `wanted`; every line seen."""
    loop = asyncio.get_running_loop()
    seen: list[str] = []
    while True:
        data = await loop.sock_recv(sock, 4096)
        lines = data.decode().split("\n")
        seen += lines
        if wanted in lines:
            return seen


def _env(address: str, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("CABLEROUTE_", "WATCHDOG_"))}
    env.pop("CREDENTIALS_DIRECTORY", None)
    env.update(NOTIFY_SOCKET=address, WATCHDOG_USEC="200000", **extra)
    return env


async def _start(config: Path, env: dict[str, str]) -> asyncio.subprocess.Process:
    return await asyncio.create_subprocess_exec(
        sys.executable, "-m", "services.router", "--config", str(config), env=env
    )


def _write_config(path: Path, endpoint: str, dictionary: Path) -> Path:
    path.write_text(render_router_json5("rt", [endpoint], dictionary), encoding="utf-8")
    return path


async def test_router_notifies_authenticates_and_stops(
    tmp_path: Path, notify_socket: tuple[socket.socket, str]
) -> None:
    sock, address = notify_socket
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    passwords = new_passwords(users())
    # The file names a dictionary that does not exist; systemd's credential wins.
    config = _write_config(tmp_path / "router.json5", endpoint, tmp_path / "missing.txt")
    write_credentials(tmp_path / "creds", passwords)
    router = await _start(config, _env(address, CREDENTIALS_DIRECTORY=str(tmp_path / "creds")))
    try:
        seen = await asyncio.wait_for(_until(sock, "READY=1"), WAIT_S)
        assert any(line.startswith("STATUS=routing on tcp/127.0.0.1:") for line in seen)
        for _ in range(3):  # fed every WATCHDOG_USEC / 2
            await asyncio.wait_for(_until(sock, "WATCHDOG=1"), 2.0)
        user = "routing_supervisor"
        conf = client_config([endpoint], user=user, password=passwords[user])
        bus = await ZenohBus.open(conf)
        bus.close()
        with pytest.raises(BusError):
            await ZenohBus.open(client_config([endpoint], connect_timeout_ms=500))
        router.send_signal(signal.SIGTERM)
        await asyncio.wait_for(_until(sock, "STOPPING=1"), WAIT_S)
        assert await asyncio.wait_for(router.wait(), WAIT_S) == 0
    finally:
        if router.returncode is None:
            router.kill()
            await router.wait()


@pytest.mark.parametrize("problem", ["missing-file", "missing-dictionary", "not-a-router"])
async def test_a_bad_configuration_exits_78(
    tmp_path: Path, notify_socket: tuple[socket.socket, str], problem: str
) -> None:
    _, address = notify_socket
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    dictionary = write_credentials(tmp_path / "creds", new_passwords(users()))
    config = _write_config(tmp_path / "router.json5", endpoint, dictionary)
    if problem == "missing-file":
        config = tmp_path / "nowhere.json5"
    elif problem == "missing-dictionary":
        config = _write_config(config, endpoint, tmp_path / "missing.txt")
    else:
        text = config.read_text(encoding="utf-8")
        config.write_text(text.replace('"mode": "router"', '"mode": "peer"'), encoding="utf-8")
    router = await _start(config, _env(address))
    assert await asyncio.wait_for(router.wait(), WAIT_S) == 78
