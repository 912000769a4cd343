"""The recorder inside a launched cell: every service's heartbeat is in the finished file."""

from __future__ import annotations

import asyncio
import json
import os
import signal
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader

from services.commands.packaged import default_graph
from shared import keys
from shared.bus import ZenohBus
from shared.codec import decode
from shared.deployment.launcher import free_port
from shared.messages import Health
from shared.zenoh_config import client_config

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

CELL = "rece2e"
SERVICES = [s.name for s in default_graph().services]


def _only_recording(folder: Path) -> Path:
    files = sorted(folder.glob(f"{CELL}_*Z.mcap"))
    assert len(files) == 1, files
    return files[0]


def _heartbeats(path: Path) -> dict[str, list[Health]]:
    out: dict[str, list[Health]] = {}
    with path.open("rb") as f:
        reader = make_reader(f)
        assert reader.get_summary() is not None
        for _, channel, message in reader.iter_messages():
            if channel.topic.endswith("/heartbeat"):
                enc = channel.metadata["zenoh_encoding"]
                health = decode(channel.topic, message.data, Health, enc)
                assert message.publish_time == health.stamp_ns
                out.setdefault(health.service, []).append(health)
    return out


async def _wait_heartbeats(bus: ZenohBus, names: list[str]) -> None:
    """Wait until the recorder's heartbeat shows it has recorded one heartbeat of each."""
    subs = {n: bus.subscribe(keys.heartbeat(n).key(CELL), Health, latest_only=True) for n in names}
    for sub in subs.values():
        await sub.recv()
    # Each heartbeat seen here was also delivered to the recorder; once the recorder has
    # flushed twice more (two of its own heartbeats later), it is in the file.
    rec = subs[keys.RECORDER]
    first = (await rec.recv()).seq
    while (await rec.recv()).seq < first + 2:
        pass


@pytest.mark.timeout(240)
async def test_launched_cell_is_recorded(tmp_path: Path) -> None:
    port = free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("CABLEROUTE_", "RECORDER_"))}
    env["RECORDER_OUTPUT_DIR"] = str(tmp_path)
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
        env=env,
    )
    assert launcher.stdout is not None
    try:
        line = await asyncio.wait_for(launcher.stdout.readline(), 120)
        assert b"up on" in line, line
        bus = await ZenohBus.open(client_config([f"tcp/127.0.0.1:{port}"]))
        try:
            presence = bus.watch_alive(keys.alive_all(CELL))
            await asyncio.wait_for(presence.wait_for({keys.alive(CELL, s) for s in SERVICES}), 60)
            await asyncio.wait_for(_wait_heartbeats(bus, SERVICES), 60)
        finally:
            bus.close()
        launcher.send_signal(signal.SIGTERM)
        assert await asyncio.wait_for(launcher.wait(), 90) == 0
    finally:
        if launcher.returncode is None:
            launcher.kill()
            await launcher.wait()
    path = _only_recording(tmp_path)
    beats = _heartbeats(path)
    assert set(SERVICES) <= set(beats), sorted(beats)
    with path.open("rb") as f:
        reader = make_reader(f)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        attachments = {a.name for a in reader.iter_attachments()}
    assert json.loads(meta["settings.recorder"]["cell"]) == CELL
    assert "recording.end" in meta  # SIGTERM from the launcher finished the file
    assert any(name.startswith("scene/") for name in attachments)  # `up --scene` reached it
