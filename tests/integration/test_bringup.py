"""`cableroute up` on real Zenoh: presence, health, restart after SIGKILL, clean shutdown."""

from __future__ import annotations

import asyncio
import os
import signal
import sys

import pytest

from services.commands.packaged import default_graph
from shared import keys
from shared.bus import ZenohBus
from shared.deployment.launcher import free_port
from shared.messages import Empty, Health
from shared.zenoh_config import client_config

pytestmark = [pytest.mark.integration, pytest.mark.slow]

CELL = "bringup"


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


async def _health(bus: ZenohBus, name: str) -> Health:
    return await bus.request(keys.health(name).key(CELL), Empty(), Health, timeout_s=5)


@pytest.mark.timeout(180)
async def test_bring_up_restart_and_shutdown() -> None:
    port = free_port()
    launcher = await asyncio.create_subprocess_exec(
        sys.executable,
        "-c",
        "from services.cli import main; main()",
        "up",
        "--port",
        str(port),
        "--cell",
        CELL,
        stdout=asyncio.subprocess.PIPE,
    )
    assert launcher.stdout is not None
    try:
        line = await asyncio.wait_for(launcher.stdout.readline(), 120)
        assert b"up on" in line, line
        bus = await ZenohBus.open(client_config([f"tcp/127.0.0.1:{port}"]))
        try:
            presence = bus.watch_alive(keys.alive_all(CELL))
            tokens = {keys.alive(CELL, s.name) for s in default_graph().services}
            await asyncio.wait_for(presence.wait_for(tokens), 30)

            pids = {}
            for spec in default_graph().services:
                health = await _health(bus, spec.name)
                assert health.service == spec.name
                assert health.healthy
                assert health.state == "ready"
                pids[spec.name] = health.pid

            victim = "shape_estimator"
            os.kill(pids[victim], signal.SIGKILL)
            await asyncio.wait_for(presence.wait_gone(keys.alive(CELL, victim)), 10)
            await asyncio.wait_for(presence.wait_for({keys.alive(CELL, victim)}), 60)
            reborn = await _health(bus, victim)
            assert reborn.pid != pids[victim]
            pids[victim] = reborn.pid
        finally:
            bus.close()
        launcher.send_signal(signal.SIGTERM)
        assert await asyncio.wait_for(launcher.wait(), 60) == 0
        assert all(_gone(pid) for pid in pids.values()), pids
    finally:
        if launcher.returncode is None:
            launcher.kill()
            await launcher.wait()
