"""A stand-in for the Foxglove app in tests: a WebSocket client and a protobuf decoder.

`FoxgloveClient` speaks the app's side of foxglove-sdk's `foxglove.sdk.v1` subprotocol:
it reads the server's `serverInfo` and `advertise` (JSON text frames), sends `subscribe`,
and decodes binary Message Data frames (opcode 1, u32 subscription id, u64 log time in ns,
then the payload, little-endian) with the protobuf schema each channel advertised (a
FileDescriptorSet, base64 in the advertisement). `read_mcap` decodes a file the same way.
"""

from __future__ import annotations

import base64
import json
import struct
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 1
_HEADER = struct.Struct("<BIQ")  # opcode, subscription id, log time (ns)

Decoder = Callable[[bytes], dict[str, Any]]


def protobuf_decoder(schema_name: str, file_descriptor_set: bytes) -> Decoder:
    """Payload bytes → the message as a dict (protobuf JSON names, every field present)."""
    from google.protobuf import descriptor_pb2, descriptor_pool, json_format, message_factory

    pool = descriptor_pool.DescriptorPool()
    for proto in descriptor_pb2.FileDescriptorSet.FromString(file_descriptor_set).file:
        pool.Add(proto)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))

    def decode(payload: bytes) -> dict[str, Any]:
        message = cls.FromString(payload)
        out: dict[str, Any] = json_format.MessageToDict(
            message, always_print_fields_with_no_presence=True
        )
        return out

    return decode


@dataclass(frozen=True)
class Advertised:
    """A channel the server advertised."""

    id: int
    topic: str
    encoding: str
    schema_name: str
    decode: Decoder


@dataclass(frozen=True)
class Received:
    """One decoded Message Data frame."""

    topic: str
    log_time_ns: int
    message: dict[str, Any]


class FoxgloveClient:
    """`async with FoxgloveClient(url) as client:` a client of a Foxglove WebSocket server."""

    def __init__(self, url: str, open_timeout_s: float = 10.0) -> None:
        self.url = url
        self.open_timeout_s = open_timeout_s
        self.server_info: dict[str, Any] = {}
        self.channels: dict[str, Advertised] = {}
        self._subscribed: dict[int, Advertised] = {}
        self._ws: Any = None

    async def __aenter__(self) -> FoxgloveClient:
        from websockets.asyncio.client import connect
        from websockets.typing import Subprotocol

        self._ws = await connect(
            self.url,
            subprotocols=[Subprotocol(SUBPROTOCOL)],
            open_timeout=self.open_timeout_s,
            max_size=None,
        )
        if self._ws.subprotocol != SUBPROTOCOL:
            raise ConnectionError(f"{self.url}: server chose subprotocol {self._ws.subprotocol}")
        return self

    async def __aexit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        await self._ws.close()

    def _advertise(self, channels: Iterable[dict[str, Any]]) -> None:
        for c in channels:
            if c.get("schemaEncoding") != "protobuf":
                continue  # the views are all protobuf; other channels are not decoded here
            schema = base64.b64decode(c["schema"])
            self.channels[c["topic"]] = Advertised(
                c["id"],
                c["topic"],
                c["encoding"],
                c["schemaName"],
                protobuf_decoder(c["schemaName"], schema),
            )

    async def _text(self, frame: str) -> None:
        msg = json.loads(frame)
        if msg["op"] == "serverInfo":
            self.server_info = msg
        elif msg["op"] == "advertise":
            self._advertise(msg["channels"])
        elif msg["op"] == "unadvertise":
            gone = set(msg["channelIds"])
            self.channels = {t: c for t, c in self.channels.items() if c.id not in gone}

    async def wait_advertised(self, topics: Iterable[str]) -> None:
        """Read frames until every topic of `topics` is advertised."""
        wanted = set(topics)
        while not wanted <= set(self.channels):
            frame = await self._ws.recv()
            if isinstance(frame, str):
                await self._text(frame)

    async def subscribe(self, topics: Iterable[str]) -> None:
        """Subscribe to `topics` (advertised ones), one subscription id per channel."""
        subs = []
        for topic in topics:
            channel = self.channels[topic]
            sub_id = len(self._subscribed) + 1
            self._subscribed[sub_id] = channel
            subs.append({"id": sub_id, "channelId": channel.id})
        await self._ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

    async def next_message(self) -> Received:
        """The next Message Data frame of a subscription, decoded."""
        while True:
            frame = await self._ws.recv()
            if isinstance(frame, str):
                await self._text(frame)
                continue
            if frame[0] != MESSAGE_DATA:
                continue  # time, service responses: not asked for
            _, sub_id, log_time = _HEADER.unpack_from(frame)
            channel = self._subscribed[sub_id]
            payload = bytes(frame[_HEADER.size :])
            return Received(channel.topic, log_time, channel.decode(payload))


def read_mcap(path: Path, topics: Iterable[str]) -> dict[str, list[Received]]:
    """Every message of `topics` in an MCAP file written by foxglove-sdk, decoded."""
    from mcap.reader import make_reader

    wanted = list(topics)
    found: dict[str, list[Received]] = {t: [] for t in wanted}
    decoders: dict[int, Decoder] = {}
    with path.open("rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(topics=wanted):
            if schema is None:
                raise ValueError(f"{path}: channel {channel.topic} has no schema")
            if schema.id not in decoders:
                decoders[schema.id] = protobuf_decoder(schema.name, schema.data)
            decoded = decoders[schema.id](message.data)
            found[channel.topic].append(Received(channel.topic, message.log_time, decoded))
    return found
