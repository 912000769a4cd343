"""Fixtures shared by every test folder: seeded rng, a real Zenoh router on loopback."""

from __future__ import annotations

from collections.abc import AsyncIterator, Awaitable, Callable, Iterator

import numpy as np
import pytest
import zenoh

from shared.bus import ZenohBus
from shared.deployment.launcher import free_port
from shared.zenoh_config import client_config, router_config


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator: tests are deterministic."""
    return np.random.default_rng(20261213)


@pytest.fixture(autouse=True)
def runtime_dir(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    """$XDG_RUNTIME_DIR of a test's own: the run-state of a cell it brings up (`cableroute
    up`) stays out of the user's, and apart from other tests'."""
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(tmp_path_factory.mktemp("runtime")))


@pytest.fixture
def clean_env(monkeypatch: pytest.MonkeyPatch) -> None:
    """No CABLEROUTE_* or service settings leak in from the environment."""
    import os

    for name in list(os.environ):
        if name.startswith(("CABLEROUTE_", "NOTIFY_SOCKET", "WATCHDOG_")):
            monkeypatch.delenv(name)


@pytest.fixture
def router_endpoint() -> Iterator[str]:
    """A Zenoh router session on a free loopback port, scouting off."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = zenoh.open(router_config([endpoint]))
    try:
        yield endpoint
    finally:
        router.close()  # type: ignore[no-untyped-call]


@pytest.fixture
async def open_bus(router_endpoint: str) -> AsyncIterator[Callable[[], Awaitable[ZenohBus]]]:
    """Open client buses on the test router; all are closed at the end."""
    opened: list[ZenohBus] = []

    async def factory() -> ZenohBus:
        bus = await ZenohBus.open(client_config([router_endpoint]))
        opened.append(bus)
        return bus

    yield factory
    for bus in opened:
        bus.close()
