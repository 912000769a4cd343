"""The MCAP file a recording goes into: one channel per (Zenoh key, encoding), bytes as sent.

- message encoding `msgpack` for our payloads (the Zenoh encoding names the schema), schema
  encoding `jsonschema` from the pydantic model's `model_json_schema()`; a payload whose
  encoding is not ours is still recorded, on a channel without a schema (schema id 0,
  empty schema encoding) whose message encoding is the Zenoh encoding itself;
- the exact Zenoh encoding string is kept in the channel metadata (`zenoh_encoding`), so a
  replay can put the bytes back as they were sent;
- publish time = the sender's `stamp_ns` (read straight from the msgpack map, without
  validating), log time = when the recorder received the sample;
- zstd chunks, closed at least every `flush()` (the recorder calls it every flush period)
  and written through to the OS, so a killed process loses at most that period.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import IO, Any

import msgpack
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType, Writer

from shared import keys
from shared.codec import MIME, parse_encoding
from shared.messages import Message

PROFILE = "cableroute"
LIBRARY = "cableroute-recorder"
ENCODING_METADATA = "zenoh_encoding"
DROPPED_METADATA = "recording.dropped"  # key → samples the recorder's queue dropped
COMPRESSION = {
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
    "none": CompressionType.NONE,
}
# mcap 1.6 has no public way to close the open chunk; the recorder must do so every flush
# period, or a crash loses up to a whole chunk. The SIGKILL test catches a rename.
_FINALIZE_CHUNK = "_Writer__finalize_chunk"
_MSGPACK_ERRORS = (
    ValueError,
    TypeError,
    msgpack.OutOfData,
    msgpack.StackError,
    msgpack.FormatError,
)


@cache
def message_types() -> dict[str, type[Message]]:
    """Every message type of the graph by schema name (topic table, queries, the models)."""
    from shared import messages

    found: list[type[Message]] = [t.message for t in keys.TOPICS]
    for q in keys.QUERIES:
        found += [q.request, q.reply]
    for name in messages.__all__:
        obj = getattr(messages, name)
        if isinstance(obj, type) and issubclass(obj, Message) and obj is not Message:
            found.append(obj)
    return {m.schema_name(): m for m in found}


def model_for_encoding(encoding: str) -> type[Message] | None:
    """The message type a Zenoh encoding names, if it is ours and at the version we know."""
    try:
        name, version = parse_encoding(encoding)
    except ValueError:
        return None
    model = message_types().get(name)
    if model is None or version != model.SCHEMA_VERSION:
        return None
    return model


@cache
def json_schema(model: type[Message]) -> bytes:
    """The JSON schema of a message type, as stored in the MCAP schema record."""
    return json.dumps(model.model_json_schema(), sort_keys=True).encode()


def read_header(payload: bytes) -> tuple[int | None, int | None]:
    """(seq, stamp_ns) from the top of a message's msgpack map, without validating it.

    Both are None-able: the payload may not be msgpack, or not one of ours.
    """
    unpacker = msgpack.Unpacker(raw=False, max_buffer_size=max(len(payload), 1))
    seq: int | None = None
    stamp: int | None = None
    try:
        unpacker.feed(payload)
        for _ in range(unpacker.read_map_header()):
            name = unpacker.unpack()
            if name in {"seq", "stamp_ns"}:
                value = unpacker.unpack()
                ok = isinstance(value, int) and not isinstance(value, bool) and value >= 0
                if name == "seq":
                    seq = value if ok else None
                else:
                    stamp = value if ok else None
                    break  # seq and stamp_ns are the first two fields of every message
            else:
                unpacker.skip()
    except _MSGPACK_ERRORS:
        return seq, None
    return seq, stamp


@dataclass
class SinkCounters:
    """What the sink has seen, reported in the recorder's health."""

    recorded: int = 0
    foreign_encoding: int = 0  # recorded without a schema
    unstamped: int = 0  # no readable stamp_ns: publish time from Zenoh or the receive time
    after_close: int = 0  # arrived once the file was finished: not recorded
    flushes: int = 0
    lag_ms_max: int = 0  # receive time − sender's stamp, largest since the last reset

    def reset_lag(self) -> int:
        """The largest lag since the last call, and start again."""
        lag, self.lag_ms_max = self.lag_ms_max, 0
        return lag

    def as_dict(self) -> dict[str, int]:
        """The counters by name."""
        return dict(self.__dict__)


@dataclass(frozen=True)
class Channel:
    """One channel of the file."""

    channel_id: int
    key: str
    encoding: str
    model: type[Message] | None


class McapSink:
    """An MCAP file being recorded. Not thread-safe: use it from the event loop only."""

    def __init__(
        self,
        stream: IO[bytes],
        *,
        chunk_size_bytes: int = 1024 * 1024,
        compression: str = "zstd",
        fsync: bool = False,
    ) -> None:
        self._stream = stream
        self._writer = Writer(
            stream,
            chunk_size=chunk_size_bytes,
            compression=COMPRESSION[compression],
        )
        self._finalize_chunk: Callable[[], None] = getattr(self._writer, _FINALIZE_CHUNK)
        self._fsync = fsync
        self._channels: dict[tuple[str, str], Channel] = {}
        self._schemas: dict[type[Message], int] = {}
        self.counters = SinkCounters()
        self.closed = False
        self._writer.start(profile=PROFILE, library=LIBRARY)

    @classmethod
    def create(
        cls,
        path: Path,
        *,
        chunk_size_bytes: int = 1024 * 1024,
        compression: str = "zstd",
        fsync: bool = False,
    ) -> McapSink:
        """Start a new file at `path` (which must not exist yet)."""
        path.parent.mkdir(parents=True, exist_ok=True)
        stream = path.open("xb")
        return cls(stream, chunk_size_bytes=chunk_size_bytes, compression=compression, fsync=fsync)

    @property
    def channels(self) -> Iterable[Channel]:
        """The channels opened so far."""
        return self._channels.values()

    def _schema_id(self, model: type[Message]) -> int:
        schema_id = self._schemas.get(model)
        if schema_id is None:
            schema_id = self._writer.register_schema(
                name=model.schema_name(),
                encoding=SchemaEncoding.JSONSchema,
                data=json_schema(model),
            )
            self._schemas[model] = schema_id
        return schema_id

    def channel(self, key: str, encoding: str) -> Channel:
        """The channel of `key` with `encoding`, opened on first use."""
        found = self._channels.get((key, encoding))
        if found is not None:
            return found
        model = model_for_encoding(encoding)
        schema_id = 0 if model is None else self._schema_id(model)
        mime = encoding.partition(";")[0]
        message_encoding = MessageEncoding.MessagePack if mime == MIME else encoding
        metadata = {ENCODING_METADATA: encoding}
        if model is not None:
            metadata["schema_version"] = str(model.SCHEMA_VERSION)
        channel_id = self._writer.register_channel(
            topic=key, message_encoding=message_encoding, schema_id=schema_id, metadata=metadata
        )
        found = Channel(channel_id, key, encoding, model)
        self._channels[(key, encoding)] = found
        return found

    def write(
        self,
        key: str,
        payload: bytes,
        encoding: str,
        log_time_ns: int,
        source_stamp_ns: int | None = None,
    ) -> Channel | None:
        """Record one sample as it was sent; returns its channel (None once closed)."""
        if self.closed:
            self.counters.after_close += 1
            return None
        channel = self.channel(key, encoding)
        if channel.model is None:
            self.counters.foreign_encoding += 1
        seq, stamp_ns = read_header(payload)
        if stamp_ns is None:
            self.counters.unstamped += 1
            stamp_ns = source_stamp_ns if source_stamp_ns is not None else log_time_ns
        else:
            lag_ms = (log_time_ns - stamp_ns) // 1_000_000
            self.counters.lag_ms_max = max(self.counters.lag_ms_max, lag_ms)
        self._writer.add_message(
            channel_id=channel.channel_id,
            log_time=log_time_ns,
            data=payload,
            publish_time=stamp_ns,
            sequence=(seq or 0) & 0xFFFFFFFF,
        )
        self.counters.recorded += 1
        return channel

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """A metadata record (string to string)."""
        if not self.closed:
            self._writer.add_metadata(name, data)

    def add_attachment(self, name: str, media_type: str, data: bytes, log_time_ns: int) -> None:
        """An attachment (a scene file, a settings file)."""
        if not self.closed:
            self._writer.add_attachment(
                create_time=log_time_ns,
                log_time=log_time_ns,
                name=name,
                media_type=media_type,
                data=data,
            )

    def flush(self) -> None:
        """Close the open chunk and hand everything written so far to the OS."""
        if self.closed:
            return
        self._finalize_chunk()
        self._stream.flush()
        self.counters.flushes += 1

    def sync(self) -> None:
        """fsync the file if asked to (call it off the event loop: it may block)."""
        if self._fsync and not self.closed:
            os.fsync(self._stream.fileno())

    def close(self) -> None:
        """Finish the file: summary, indexes, footer (idempotent)."""
        if self.closed:
            return
        self.closed = True
        self._writer.finish()  # type: ignore[no-untyped-call]
        self._stream.flush()
        if self._fsync:
            os.fsync(self._stream.fileno())
        self._stream.close()


def settings_metadata(settings: Any) -> dict[str, str]:
    """A pydantic model's fields as MCAP metadata (JSON values), secrets left out."""
    dumped = settings.model_dump(mode="json")
    return {
        name: json.dumps(value)
        for name, value in sorted(dumped.items())
        if "password" not in name and "secret" not in name
    }


def env_metadata(environ: dict[str, str], prefixes: Iterable[str]) -> dict[str, str]:
    """The environment variables that configure services (secrets left out)."""
    wanted = tuple(prefixes)
    return {
        name: value
        for name, value in sorted(environ.items())
        if name.startswith(wanted) and "PASSWORD" not in name and "SECRET" not in name
    }
