"""The recorder service shell: every key of the cell into one MCAP file per run.

It subscribes to `cableroute/<cell>/**` undecoded and writes each sample as it arrived
(`drivers/mcap_file.py`). At the start it stores its own settings, the graph file it runs
in (every service as metadata, the file as an attachment), the settings file and the
configuring environment as metadata/attachments, and the scene file if one is set; every
SceneAnnouncement on the scene topic becomes an attachment too. It closes the open chunk
every `flush_period_s` (≤ 1 s), so a SIGKILL loses at most about that much; on SIGTERM
the file is finished (summary, indexes, footer).

Samples wait for the writer in a bounded queue (`handover.py`, `queue_max_messages`); what
it drops is counted per key, in the heartbeat (`dropped`) and, when the file is finished,
in the metadata record `recording.dropped` (key → count, every key seen). A SIGKILL loses
that record with the footer: a recovered file has no drop counts ("unknown").
"""

from __future__ import annotations

import asyncio
import logging
import os
import socket
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path

from services.recorder.drivers.mcap_file import (
    DROPPED_METADATA,
    McapSink,
    env_metadata,
    settings_metadata,
)
from services.recorder.handover import HandOver, Sample
from services.recorder.naming import recording_name
from services.recorder.settings import Settings
from shared import keys
from shared.bus_endpoints import RateLimitedLog
from shared.codec import decode
from shared.deployment.service_table import load_graph
from shared.errors import ConfigError, DecodeError
from shared.messages import Health, SceneAnnouncement
from shared.runtime import ServiceContext, service_main
from shared.settings import SETTINGS_FILE_ENV

log = logging.getLogger("cableroute.recorder")

_MAX_ATTEMPTS = 100
WRITE_BATCH = 256  # samples written per turn of the event loop (the bus gets it in between)
# Whose `<SERVICE>_` variables configure the cell (beside the graph's services).
SERVICE_NAMES = (*keys.SERVICES, keys.SIM_CELL, keys.SIM_DEVICES, keys.RECORDER, keys.VIEWER)


def open_recording(settings: Settings, started: datetime) -> tuple[McapSink, Path]:
    """A new file `<output_dir>/<cell>_<UTC time>Z.mcap` (a suffix if that name is taken)."""
    for attempt in range(_MAX_ATTEMPTS):
        path = settings.output_dir / recording_name(settings.cell, started, attempt)
        try:
            sink = McapSink.create(
                path,
                chunk_size_bytes=settings.chunk_size_bytes,
                compression=settings.compression,
                fsync=settings.fsync,
            )
        except FileExistsError:
            continue
        except OSError as exc:
            raise ConfigError(f"{path}: cannot create the recording: {exc.strerror}") from None
        return sink, path
    raise ConfigError(f"{settings.output_dir}: {_MAX_ATTEMPTS} recordings in the same second")


def _read_file(what: str, path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"{what} {path}: cannot read: {exc.strerror}") from None


def _media_type(path: Path) -> str:
    return {".json": "application/json", ".yaml": "application/yaml"}.get(
        path.suffix.lower(), "application/yaml" if path.suffix.lower() == ".yml" else "text/plain"
    )


def describe_run(sink: McapSink, settings: Settings, started: datetime, now_ns: int) -> None:
    """Metadata and attachments written once, at the start of a recording."""
    sink.add_metadata(
        "recording",
        {
            "cell": settings.cell,
            "started_utc": started.isoformat(),
            "host": socket.gethostname(),
            "recorder_pid": str(os.getpid()),
        },
    )
    sink.add_metadata("settings.recorder", settings_metadata(settings))
    names = list(SERVICE_NAMES)
    if settings.graph_file is not None:
        graph = load_graph(settings.graph_file)
        sink.add_attachment(
            f"graph/{settings.graph_file.name}",
            "application/yaml",
            _read_file("graph file", settings.graph_file),
            now_ns,
        )
        for spec in graph.services:
            sink.add_metadata(
                f"graph.{spec.name}",
                {
                    "module": spec.module,
                    "about": spec.about,
                    "after": ",".join(spec.after),
                    "restart_limit": str(spec.restart.limit),
                    "stop_timeout_s": str(spec.stop_timeout_s),
                    "watchdog_s": str(spec.watchdog_s),
                },
            )
        names += [n for n in graph.names if n not in names]
    prefixes = ["CABLEROUTE_", *(f"{name.upper()}_" for name in names)]
    sink.add_metadata("environment", env_metadata(dict(os.environ), prefixes))
    settings_file = os.environ.get(SETTINGS_FILE_ENV)
    if settings_file:
        path = Path(settings_file)
        data = _read_file("settings file", path)
        sink.add_attachment(f"settings/{path.name}", _media_type(path), data, now_ns)
    if settings.scene_file is not None:
        data = _read_file("scene file", settings.scene_file)
        name = f"scene/{settings.scene_file.name}"
        sink.add_attachment(name, _media_type(settings.scene_file), data, now_ns)


def state_streams(cell: str) -> Callable[[str], bool]:
    """Whether a key is a state stream: not a command/event topic of the table (`EVERY`)."""
    every = frozenset(t.key(cell) for t in keys.TOPICS if t.delivery is keys.Delivery.EVERY)
    return lambda key: key not in every


class Recorder:
    """Queues every sample it is handed, writes them; keeps scenes and each service's health."""

    def __init__(
        self, sink: McapSink, cell: str, time_ns: Callable[[], int], handover: HandOver
    ) -> None:
        self.sink = sink
        self.handover = handover
        self.pending = asyncio.Event()  # set when samples are queued
        self._time_ns = time_ns
        self._scene_key = keys.topic("routing.scene").key(cell)
        self._heartbeats = {t.key(cell) for t in keys.TOPICS if t.message is Health}
        self.last_health: dict[str, Health] = {}
        self.bad_payloads = 0
        self.failure: OSError | None = None
        self._bad_log = RateLimitedLog(log)
        self._drop_log = RateLimitedLog(log, period_s=10.0)

    def on_sample(
        self, key: str, payload: bytes, encoding: str, source_stamp_ns: int | None
    ) -> None:
        """One sample from the bus (on the event loop): into the queue."""
        if self.failure is not None:
            return
        sample = Sample(key, payload, encoding, self._time_ns(), source_stamp_ns)
        dropped = self.handover.put(sample)
        if dropped is not None:
            self._drop_log.warning(
                dropped.key,
                f"recorder queue full ({self.handover.max_messages} samples): sample dropped",
                dropped=self.handover.dropped[dropped.key],
            )
        self.pending.set()

    def write_queued(self, n: int) -> int:
        """Write up to `n` queued samples, oldest first; how many were taken."""
        batch = self.handover.take(n)
        for sample in batch:
            self.write(sample)
        return len(batch)

    def write(self, sample: Sample) -> None:
        """Write one sample; a scene becomes an attachment, a heartbeat the last health."""
        if self.failure is not None:
            return
        key, payload, encoding = sample.key, sample.payload, sample.encoding
        try:
            channel = self.sink.write(
                key, payload, encoding, sample.received_ns, sample.source_stamp_ns
            )
        except OSError as exc:  # disk full, file gone: the flush loop ends the service
            self.failure = exc
            return
        if channel is None:
            return
        if key == self._scene_key:
            self._attach_scene(key, payload, encoding, sample.received_ns)
        elif key in self._heartbeats:
            self._keep_health(key, payload, encoding)

    def _attach_scene(self, key: str, payload: bytes, encoding: str, now_ns: int) -> None:
        try:
            msg = decode(key, payload, SceneAnnouncement, encoding)
        except DecodeError as exc:
            self._bad(exc)
            return
        data = msg.scene.model_dump_json(indent=2).encode()
        name = f"scene/{msg.route_id or 'route'}-{msg.seq}.json"
        self.sink.add_attachment(name, "application/json", data, now_ns)
        log.info("scene recorded", extra={"key": key, "seq": msg.seq, "route_id": msg.route_id})

    def _keep_health(self, key: str, payload: bytes, encoding: str) -> None:
        try:
            msg = decode(key, payload, Health, encoding)
        except DecodeError as exc:
            self._bad(exc)
            return
        self.last_health[msg.service] = msg

    def _bad(self, exc: DecodeError) -> None:
        self.bad_payloads += 1
        self._bad_log.warning(exc.key, f"recorded, but cannot read it: {exc}", field=exc.field)

    def dropped_metadata(self) -> dict[str, str]:
        """The drop counts by key, every key seen (0 for those that lost nothing)."""
        dropped = self.handover.dropped
        return {key: str(dropped.get(key, 0)) for key in sorted(self.handover.seen)}

    def finish(self) -> None:
        """Write what is queued, the last metadata (drops, health, counters), the footer."""
        while self.write_queued(WRITE_BATCH):
            pass
        self.sink.add_metadata(DROPPED_METADATA, self.dropped_metadata())
        for service, health in sorted(self.last_health.items()):
            self.sink.add_metadata(
                f"health.{service}",
                {
                    "pid": str(health.pid),
                    "state": health.state,
                    "healthy": str(health.healthy),
                    "uptime_s": f"{health.uptime_s:.3f}",
                    "counters": ",".join(f"{k}={v}" for k, v in sorted(health.counters.items())),
                    "detail": health.detail,
                },
            )
        counters = {**self.counters(), "queue_max": self.handover.max_messages}
        self.sink.add_metadata(
            "recording.end",
            {
                "ended_utc": datetime.fromtimestamp(self._time_ns() / 1e9, UTC).isoformat(),
                **{k: str(v) for k, v in counters.items()},
            },
        )
        self.sink.close()

    def counters(self) -> dict[str, int]:
        """The sink's counters, bad payloads, drops and the queue's high-water mark."""
        return {
            **self.sink.counters.as_dict(),
            "bad_payloads": self.bad_payloads,
            "dropped": self.handover.dropped_total,
            "queued_max": self.handover.high_water,
        }


async def write_loop(recorder: Recorder) -> None:
    """Write queued samples in batches of WRITE_BATCH, yielding the loop between them."""
    while True:
        await recorder.pending.wait()
        if recorder.write_queued(WRITE_BATCH) < WRITE_BATCH:
            recorder.pending.clear()  # the queue is empty
        await asyncio.sleep(0)  # let the bus hand over what arrived meanwhile


async def run(ctx: ServiceContext) -> None:
    """Record until cancelled; the file is finished on the way out."""
    settings = ctx.settings
    if not isinstance(settings, Settings):
        raise ConfigError(f"recorder needs its own settings, got {type(settings).__name__}")
    started = datetime.fromtimestamp(ctx.clock.time_ns() / 1e9, UTC)
    sink, path = open_recording(settings, started)
    handover = HandOver(settings.queue_max_messages, is_state=state_streams(settings.cell))
    recorder = Recorder(sink, settings.cell, ctx.clock.time_ns, handover)
    try:
        describe_run(sink, settings, started, ctx.clock.time_ns())
        ctx.bus.subscribe_raw(keys.everything(settings.cell), recorder.on_sample)
        ctx.counters.update(recorder.counters())
        ctx.ready()
        log.info("recording", extra={"path": str(path), "cell": settings.cell})
        async with asyncio.TaskGroup() as tg:
            tg.create_task(write_loop(recorder))
            await _flush_loop(ctx, settings, recorder, path)
    finally:
        try:
            recorder.finish()
        except OSError as exc:
            log.error("cannot finish the recording", extra={"path": str(path), "error": str(exc)})
            raise
        log.info("recording finished", extra={"path": str(path), **sink.counters.as_dict()})


async def _flush_loop(
    ctx: ServiceContext, settings: Settings, recorder: Recorder, path: Path
) -> None:
    sink = recorder.sink
    lag_log = RateLimitedLog(log, period_s=10.0)
    deadline = ctx.clock.monotonic()
    while True:
        deadline += settings.flush_period_s
        await ctx.clock.sleep_until(deadline)
        if recorder.failure is not None:
            raise recorder.failure
        sink.flush()
        if settings.fsync:
            await asyncio.to_thread(sink.sync)
        ctx.counters.update(recorder.counters())
        lag_ms = sink.counters.reset_lag()  # per flush period: how far behind it runs
        if lag_ms > settings.lag_warning_ms:
            lag_log.warning(str(path), f"recording {lag_ms} ms behind the senders", lag_ms=lag_ms)


def main(argv: list[str] | None = None) -> None:
    """Entry point of `python -m services.recorder`."""
    service_main(Settings, run, argv)
