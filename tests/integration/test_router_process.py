"""`RouterProcess`: the router as a child process; `--connect` links it to another router."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

import pytest

from shared import keys
from shared.bus import ZenohBus
from shared.deployment.launcher import free_port
from shared.deployment.router_process import RouterProcess
from shared.messages import StopCommand
from shared.zenoh_config import client_config

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]


def _open_config(path: Path) -> Path:
    conf = {
        "mode": "router",
        "listen": {"endpoints": []},
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
    }
    path.write_text(json.dumps(conf), encoding="utf-8")
    return path


async def test_a_router_linked_to_another_carries_samples_across(
    tmp_path: Path, router_endpoint: str
) -> None:
    """A client of the child router publishes; a client of the first router receives."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = RouterProcess(
        _open_config(tmp_path / "router.json5"),
        tmp_path,
        listen=[endpoint],
        connect=[router_endpoint],
        name="linked",
    )
    await router.start()
    try:
        async with (
            await ZenohBus.open(client_config([router_endpoint])) as far,
            await ZenohBus.open(client_config([endpoint])) as near,
        ):
            key = keys.topic("robot.cmd.stop").key("linked")
            sub = far.subscribe(key, StopCommand, latest_only=False)
            await near.wait_for_subscribers(key, StopCommand, timeout_s=10)
            near.publish(key, StopCommand(reason="test", source="operator"))
            await asyncio.wait_for(sub.wait_received(1), 10)
        await router.kill()
        assert router.process is not None
        assert router.process.returncode == -9
    finally:
        await router.stop()
