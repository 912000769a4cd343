"""`cableroute up --secure`: every service comes up behind authentication and the ACL.

The services log in with their own generated passwords; the generated access control
must let each one do its work (declare its token, serve its health, publish), or it never
becomes ready. The operator logs in with the printed env file; anonymous sessions fail.
"""

from __future__ import annotations

import asyncio
import os
import signal
import sys
from pathlib import Path

import pytest

from services.commands.packaged import default_graph
from shared import keys
from shared.bus import ZenohBus
from shared.deployment.launcher import free_port
from shared.deployment.zenoh_credentials import PASSWORD_ENV, USER_ENV
from shared.errors import BusError
from shared.messages import Empty, Health
from shared.zenoh_config import client_config

pytestmark = [pytest.mark.integration, pytest.mark.slow]

CELL = "secureup"


def _read_env(path: Path) -> dict[str, str]:
    lines = path.read_text(encoding="utf-8").splitlines()
    return dict(line.split("=", 1) for line in lines if line)


@pytest.mark.timeout(180)
async def test_secure_bring_up() -> None:
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    launcher = await asyncio.create_subprocess_exec(
        sys.executable,
        "-c",
        "from services.cli import main; main()",
        "up",
        "--secure",
        "--port",
        str(port),
        "--cell",
        CELL,
        stdout=asyncio.subprocess.PIPE,
    )
    assert launcher.stdout is not None
    try:
        first = (await asyncio.wait_for(launcher.stdout.readline(), 60)).decode()
        assert first.startswith("credentials in "), first
        directory = Path(first.split()[2].rstrip(";"))
        operator = _read_env(directory / "operator.env")
        assert operator[USER_ENV] == keys.OPERATOR
        line = await asyncio.wait_for(launcher.stdout.readline(), 120)
        assert b"up on" in line, line

        with pytest.raises(BusError):
            await ZenohBus.open(client_config([endpoint], connect_timeout_ms=500))
        conf = client_config([endpoint], user=operator[USER_ENV], password=operator[PASSWORD_ENV])
        bus = await ZenohBus.open(conf)
        try:
            presence = bus.watch_alive(keys.alive_all(CELL))
            tokens = {keys.alive(CELL, s.name) for s in default_graph().services}
            await asyncio.wait_for(presence.wait_for(tokens), 30)
            for spec in default_graph().services:
                key = keys.health(spec.name).key(CELL)
                health = await bus.request(key, Empty(), Health, timeout_s=5)
                assert health.service == spec.name
                assert health.state == "ready", health
            # Data flows through the ACL: every heartbeat, the gateways' streams (which
            # need the simulated cell's puts and the gateways' own).
            streams = [keys.heartbeat(s.name) for s in default_graph().services]
            streams += [keys.topic("robot.state"), keys.topic("tactile.frame")]
            subs = [bus.subscribe(t.key(CELL), t.message, latest_only=True) for t in streams]
            for topic, sub in zip(streams, subs, strict=True):
                await asyncio.wait_for(sub.wait_received(1), 30)
                assert sub.decode_errors == 0, topic.name
        finally:
            bus.close()
        # The operator's stop command, logged in with the printed env file.
        stop = await asyncio.create_subprocess_exec(
            sys.executable,
            "-c",
            "from services.cli import main; main()",
            "stop",
            "--port",
            str(port),
            "--cell",
            CELL,
            env={**os.environ, **operator},
            stdout=asyncio.subprocess.PIPE,
        )
        out, _ = await asyncio.wait_for(stop.communicate(), 60)
        assert stop.returncode == 0
        assert b"stop sent" in out
        launcher.send_signal(signal.SIGTERM)
        assert await asyncio.wait_for(launcher.wait(), 60) == 0
        assert not await asyncio.to_thread(directory.exists), "the credentials outlive the run"
    finally:
        if launcher.returncode is None:
            launcher.kill()
            await launcher.wait()
