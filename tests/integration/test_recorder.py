"""The recorder on real Zenoh: every topic of the table into MCAP, SIGTERM, SIGKILL + recover."""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import signal
import sys
import time
from collections import defaultdict
from collections.abc import Awaitable, Callable
from pathlib import Path

import numpy as np
import pytest
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.well_known import MessageEncoding, SchemaEncoding

from services.commands.packaged import graph_file
from services.recorder import app
from services.recorder.drivers.mcap_recover import recover
from services.recorder.settings import Settings
from shared import keys
from shared.bus import ZenohBus
from shared.codec import decode, encode, encoding_for
from shared.messages import Health, Message, Pose, RobotState, SceneAnnouncement
from shared.messages.robot import MotionStatus
from shared.runtime import run_service
from shared.testing import example_messages

pytestmark = pytest.mark.integration

OpenBus = Callable[[], Awaitable[ZenohBus]]
CELL = "rec"
REPEATS = 3


async def wait_recorded(bus: ZenohBus, cell: str, sent: int) -> None:
    """Wait until the recorder's heartbeat shows that all `sent` messages are in the file.

    The recorder also records its own heartbeats: one with seq k was preceded by k − 1, so
    `recorded ≥ sent + k − 1` means every one of ours has been written.
    """
    sub = bus.subscribe(keys.heartbeat(keys.RECORDER).key(cell), Health, latest_only=False)
    try:
        while True:
            hb = await sub.recv()
            if hb.service == keys.RECORDER and hb.counters.get("recorded", 0) >= sent + hb.seq - 1:
                return
    finally:
        sub.close()


async def publish_every_topic(
    bus: ZenohBus, cell: str, rng: np.random.Generator
) -> dict[str, list[Message]]:
    """Publish each topic of the table REPEATS times; the stamped messages by key."""
    examples = {type(m): m for m in example_messages(rng)}
    sent: dict[str, list[Message]] = defaultdict(list)
    for spec in keys.TOPICS:
        key = spec.key(cell)
        await bus.wait_for_subscribers(key, spec.message)
        for _ in range(REPEATS):
            sent[key].append(bus.publish(key, examples[spec.message]))
    return sent


def read_back(
    path: Path,
) -> tuple[dict[str, list[tuple[int, int, bytes]]], dict[str, str], set[str]]:
    """(key → [(publish_time, log_time, data)], key → schema encoding, attachment names)."""
    by_key: dict[str, list[tuple[int, int, bytes]]] = defaultdict(list)
    schema_encoding: dict[str, str] = {}
    with path.open("rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            by_key[channel.topic].append((message.publish_time, message.log_time, message.data))
            schema_encoding[channel.topic] = "" if schema is None else schema.encoding
        attachments = {a.name for a in reader.iter_attachments()}
    return by_key, schema_encoding, attachments


def only_recording(folder: Path) -> Path:
    """The one recording in `folder`."""
    files = list(folder.glob("*.mcap"))
    assert len(files) == 1, files
    return files[0]


def channel_encodings(path: Path) -> dict[str, str]:
    """The Zenoh encoding each key's (single) channel recorded."""
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    return {c.topic: c.metadata["zenoh_encoding"] for c in summary.channels.values()}


async def test_every_topic_is_recorded_decodable_with_the_senders_stamp(
    open_bus: OpenBus,
    router_endpoint: str,
    tmp_path: Path,
    rng: np.random.Generator,
    clean_env: None,
) -> None:
    settings = Settings(
        cell=CELL,
        zenoh_connect=[router_endpoint],
        output_dir=tmp_path,
        fsync=False,
        graph_file=graph_file(),
    )
    bus = await open_bus()
    presence = bus.watch_alive(keys.alive(CELL, keys.RECORDER))
    task = asyncio.create_task(run_service(keys.RECORDER, settings, app.run))
    try:
        await asyncio.wait_for(presence.wait_for({keys.alive(CELL, keys.RECORDER)}), 15)
        sent = await publish_every_topic(bus, CELL, rng)
        foreign_key = f"{keys.cell_root(CELL)}/elsewhere/text"
        bus.put_raw(foreign_key, b"not ours", "text/plain")
        bad_key = keys.topic("robot.state").key(CELL)
        bus.put_raw(bad_key, b"\xc1 broken", encoding_for(RobotState))
        total = sum(map(len, sent.values())) + 2
        await asyncio.wait_for(wait_recorded(bus, CELL, total), 15)
    finally:
        task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await task
    path = only_recording(tmp_path)
    assert path.name.startswith(f"{CELL}_")
    assert path.name.endswith("Z.mcap")
    by_key, schema_encoding, attachments = read_back(path)
    encodings = channel_encodings(path)

    recorder_hb = keys.heartbeat(keys.RECORDER).key(CELL)
    for spec in keys.TOPICS:
        key = spec.key(CELL)
        got = by_key[key]
        mine = sent[key]
        if key == recorder_hb:  # the recorder's own heartbeats are there too
            got = [g for g in got if decode(key, g[2], Health).service != keys.RECORDER]
        if key == bad_key:
            assert got[-1][2] == b"\xc1 broken"  # bad payloads are kept as they came
            got = got[:-1]
        assert len(got) == len(mine), key
        assert schema_encoding[key] == SchemaEncoding.JSONSchema
        for (publish_ns, log_ns, data), msg in zip(got, mine, strict=True):
            assert data == encode(msg)  # the bytes exactly as sent
            decoded = decode(key, data, spec.message, encodings[key])
            assert (decoded.seq, decoded.stamp_ns) == (msg.seq, msg.stamp_ns)
            assert encode(decoded) == data
            assert publish_ns == msg.stamp_ns
            assert log_ns >= publish_ns
    assert by_key[foreign_key][0][2] == b"not ours"
    assert schema_encoding[foreign_key] == ""
    assert any(name.startswith("scene/") for name in attachments)

    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        assert summary.statistics is not None
        channels = summary.channels.values()
        ours = [c for c in channels if c.topic != foreign_key]
        assert all(c.message_encoding == MessageEncoding.MessagePack for c in ours)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert meta["recording"]["cell"] == CELL
    assert json.loads(meta["settings.recorder"]["flush_period_s"]) == settings.flush_period_s
    assert "graph.recorder" in meta
    assert "graph/sim.yaml" in attachments
    assert int(meta["recording.end"]["foreign_encoding"]) == 1
    assert int(meta["recording.end"]["unstamped"]) >= 2  # the foreign one and the broken one


def _env(endpoint: str, out: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("CABLEROUTE_", "RECORDER_"))}
    env.update(
        CABLEROUTE_CELL=CELL,
        CABLEROUTE_ZENOH_CONNECT=json.dumps([endpoint]),
        CABLEROUTE_LOG_FORMAT="text",
        RECORDER_OUTPUT_DIR=str(out),
    )
    return env


async def _start_recorder(endpoint: str, out: Path) -> asyncio.subprocess.Process:
    return await asyncio.create_subprocess_exec(
        sys.executable,
        "-m",
        "services.recorder",
        env=_env(endpoint, out),
        stderr=asyncio.subprocess.DEVNULL,
    )


def _state(i: int) -> RobotState:
    return RobotState(
        tcp=Pose.of([0.001 * i, 0.0, 0.1], [1.0, 0.0, 0.0, 0.0]),
        status=MotionStatus.MOVING,
        gripper_opening_m=0.01,
    )


async def _stream(
    bus: ZenohBus, key: str, rate_hz: float, duration_s: float
) -> list[tuple[float, int]]:
    """Publish robot states at `rate_hz`; (monotonic send time, stamp_ns) of each."""
    sent: list[tuple[float, int]] = []
    period = 1.0 / rate_hz
    deadline = time.monotonic()
    end = deadline + duration_s
    i = 0
    while deadline < end:
        msg = bus.publish(key, _state(i))
        sent.append((time.monotonic(), msg.stamp_ns))
        i += 1
        deadline += period
        await asyncio.sleep(max(deadline - time.monotonic(), 0.0))
    return sent


@pytest.mark.slow
@pytest.mark.timeout(90)
async def test_sigterm_finishes_the_file(
    open_bus: OpenBus, router_endpoint: str, tmp_path: Path
) -> None:
    bus = await open_bus()
    presence = bus.watch_alive(keys.alive(CELL, keys.RECORDER))
    proc = await _start_recorder(router_endpoint, tmp_path)
    try:
        await asyncio.wait_for(presence.wait_for({keys.alive(CELL, keys.RECORDER)}), 30)
        key = keys.topic("robot.state").key(CELL)
        await bus.wait_for_subscribers(key, RobotState)
        sent = await _stream(bus, key, 200.0, 1.0)
        await asyncio.wait_for(wait_recorded(bus, CELL, len(sent)), 15)
        proc.send_signal(signal.SIGTERM)
        assert await asyncio.wait_for(proc.wait(), 30) == 0
    finally:
        if proc.returncode is None:
            proc.kill()
            await proc.wait()
    path = only_recording(tmp_path)
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()  # a finished file has its summary and indexes
        assert summary is not None
        assert summary.statistics is not None
        assert summary.chunk_indexes
        stamps = [m.publish_time for _, c, m in reader.iter_messages(topics=[key])]
    assert stamps == [s for _, s in sent]


@pytest.mark.slow
@pytest.mark.timeout(90)
async def test_sigkill_then_recover_keeps_all_but_the_last_second(
    open_bus: OpenBus, router_endpoint: str, tmp_path: Path
) -> None:
    bus = await open_bus()
    presence = bus.watch_alive(keys.alive(CELL, keys.RECORDER))
    proc = await _start_recorder(router_endpoint, tmp_path / "rec")
    try:
        await asyncio.wait_for(presence.wait_for({keys.alive(CELL, keys.RECORDER)}), 30)
        key = keys.topic("robot.state").key(CELL)
        await bus.wait_for_subscribers(key, RobotState)
        scene_key = keys.topic("routing.scene").key(CELL)
        await bus.wait_for_subscribers(scene_key, SceneAnnouncement)
        scene = next(
            m
            for m in example_messages(np.random.default_rng(1))
            if isinstance(m, SceneAnnouncement)
        )
        bus.publish(scene_key, scene)
        sent = await _stream(bus, key, 250.0, 3.0)
        killed_at = time.monotonic()
        proc.send_signal(signal.SIGKILL)
        assert await asyncio.wait_for(proc.wait(), 30) == -signal.SIGKILL
    finally:
        if proc.returncode is None:
            proc.kill()
            await proc.wait()
    broken = only_recording(tmp_path / "rec")
    with broken.open("rb") as f, pytest.raises(McapError):
        make_reader(f).get_summary()  # no footer: the normal reader refuses it

    fixed = tmp_path / "fixed.mcap"
    report = recover(broken, fixed)
    assert not report.complete
    with fixed.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        assert summary.chunk_indexes
        kept = [m for _, c, m in reader.iter_messages(topics=[key])]
        attachments = {a.name for a in reader.iter_attachments()}
    kept_stamps = [m.publish_time for m in kept]
    sent_stamps = [s for _, s in sent]
    assert kept_stamps == sent_stamps[: len(kept_stamps)]  # a prefix, in order, nothing invented
    must_keep = [s for t, s in sent if t <= killed_at - 1.0]
    assert len(must_keep) > 400
    assert kept_stamps[: len(must_keep)] == must_keep
    assert report.messages >= len(kept)
    for m in kept:
        decode(key, m.data, RobotState)
    assert any(name.startswith("scene/") for name in attachments)
