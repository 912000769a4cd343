"""What the bus hands out: subscriptions, servers, mailboxes, presence, and its counters.

Shared by every bus (`shared.bus.ZenohBus`, `shared.testing.memory_bus.InMemoryBus`): a
bus pushes a sample's raw bytes (`_Raw`) into these on the event loop; they decode and
validate it there (`shared.codec`), count and rate-limit what is bad, and queue what is
good for their readers.
"""

from __future__ import annotations

import asyncio
import collections
import contextlib
import logging
import time
from collections.abc import AsyncIterator, Awaitable, Callable
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

from shared.codec import decode, encode, encoding_for
from shared.errors import CableRouteError, DecodeError, RequestError
from shared.messages import ErrorCode, ErrorReply, Message

M = TypeVar("M", bound=Message)

log = logging.getLogger("cableroute.bus")

DEFAULT_FIFO_DEPTH = 256


@dataclass
class BusCounters:
    """Counters every service reports in its health."""

    received: int = 0
    published: int = 0
    decode_errors: int = 0
    overflows: int = 0
    requests_served: int = 0
    requests_failed: int = 0

    def as_dict(self) -> dict[str, int]:
        """The counters by name."""
        return dict(self.__dict__)


class RateLimitedLog:
    """Log a repeated problem at most once per `period_s` per key, with a count."""

    def __init__(self, logger: logging.Logger, period_s: float = 1.0) -> None:
        self._logger = logger
        self._period_s = period_s
        self._last: dict[str, float] = {}
        self._suppressed: collections.Counter[str] = collections.Counter()

    def warning(self, key: str, message: str, **extra: Any) -> None:
        """Warn about `key` unless warned within the period; say how many were suppressed."""
        now = time.monotonic()
        if now - self._last.get(key, -1e9) < self._period_s:
            self._suppressed[key] += 1
            return
        self._last[key] = now
        suppressed = self._suppressed.pop(key, 0)
        self._logger.warning(message, extra={"key": key, "suppressed": suppressed, **extra})


@dataclass(frozen=True)
class _Raw:
    payload: bytes
    encoding: str
    received_monotonic: float


class Subscription(Generic[M]):
    """Messages of one key, decoded on the event loop."""

    def __init__(
        self,
        key: str,
        model: type[M],
        latest_only: bool,
        depth: int,
        counters: BusCounters,
        bad_log: RateLimitedLog,
    ) -> None:
        self.key = key
        self.model = model
        self.latest_only = latest_only
        self._queue: collections.deque[tuple[M, float]] = collections.deque(
            maxlen=1 if latest_only else depth
        )
        self._event = asyncio.Event()
        self._counters = counters
        self._bad_log = bad_log
        self.received = 0
        self.decode_errors = 0
        self.overflows = 0
        self.last: M | None = None
        self.last_received_monotonic: float | None = None
        self._undeclare: Callable[[], None] | None = None

    def _push(self, raw: _Raw) -> None:
        try:
            msg = decode(self.key, raw.payload, self.model, raw.encoding)
        except DecodeError as exc:
            self.decode_errors += 1
            self._counters.decode_errors += 1
            self._bad_log.warning(self.key, f"dropped bad payload: {exc}", field=exc.field)
            return
        self.received += 1
        self._counters.received += 1
        if not self.latest_only and len(self._queue) == self._queue.maxlen:
            self.overflows += 1
            self._counters.overflows += 1
            self._bad_log.warning(self.key, "subscriber queue full: dropped the oldest sample")
        self._queue.append((msg, raw.received_monotonic))
        self.last = msg
        self.last_received_monotonic = raw.received_monotonic
        self._event.set()

    async def recv(self) -> M:
        """The next message (for LATEST: the newest one not yet taken)."""
        while not self._queue:
            self._event.clear()
            await self._event.wait()
        msg, _ = self._queue.popleft()
        return msg

    async def wait_received(self, count: int) -> None:
        """Wait until `count` valid messages have arrived in all (without taking any)."""
        while self.received < count:
            self._event.clear()
            await self._event.wait()

    def try_recv(self) -> M | None:
        """The next message if one is waiting, else None."""
        return self._queue.popleft()[0] if self._queue else None

    def age_s(self, now_monotonic: float) -> float:
        """Seconds since the newest valid message arrived (inf if none yet)."""
        if self.last_received_monotonic is None:
            return float("inf")
        return now_monotonic - self.last_received_monotonic

    def fresh(self, now_monotonic: float, max_age_s: float) -> M | None:
        """The newest message if it is at most `max_age_s` old, else None."""
        return self.last if self.age_s(now_monotonic) <= max_age_s else None

    async def __aiter__(self) -> AsyncIterator[M]:
        while True:
            yield await self.recv()

    def close(self) -> None:
        """Stop receiving."""
        if self._undeclare is not None:
            self._undeclare()
            self._undeclare = None


@dataclass(frozen=True)
class RawSample:
    """A sample as it arrived: its key, payload bytes and encoding string."""

    key: str
    payload: bytes
    encoding: str


class Mailbox:
    """The newest `depth` samples of a key expression, put by Zenoh's thread, taken by anyone.

    The callback only copies the bytes into a bounded deque (thread-safe appends): it wakes
    nothing, and a sample arriving at a full box pushes the oldest out (`dropped` counts it).
    """

    def __init__(self, depth: int) -> None:
        if depth < 1:
            raise ValueError(f"depth must be >= 1, got {depth}")
        self._box: collections.deque[RawSample] = collections.deque(maxlen=depth)
        self.arrived = 0
        self.taken = 0

    def put(self, sample: RawSample) -> None:
        """Keep `sample`, pushing out the oldest when full (called on Zenoh's thread)."""
        self.arrived += 1
        self._box.append(sample)

    def take(self) -> list[RawSample]:
        """Every sample kept, oldest first; the box is then empty."""
        taken: list[RawSample] = []
        with contextlib.suppress(IndexError):
            while True:
                taken.append(self._box.popleft())
        self.taken += len(taken)
        return taken

    @property
    def dropped(self) -> int:
        """Samples pushed out before they were taken."""
        return self.arrived - self.taken - len(self._box)


Handler = Callable[[M], Awaitable[Message]]


class Server(Generic[M]):
    """Requests of one queryable, answered one at a time by `run()` (in a TaskGroup)."""

    def __init__(
        self,
        key: str,
        model: type[M],
        handler: Callable[[M], Awaitable[Message]],
        counters: BusCounters,
        bad_log: RateLimitedLog,
    ) -> None:
        self.key = key
        self.model = model
        self._handler = handler
        self._counters = counters
        self._bad_log = bad_log
        self._queue: asyncio.Queue[tuple[_Raw, Callable[[bytes, str], None]]] = asyncio.Queue(
            maxsize=64
        )
        self._undeclare: Callable[[], None] | None = None

    def _push(self, raw: _Raw, reply: Callable[[bytes, str], None]) -> None:
        try:
            self._queue.put_nowait((raw, reply))
        except asyncio.QueueFull:
            self._counters.requests_failed += 1
            err = ErrorReply(code=ErrorCode.BUSY, detail=f"{self.key}: too many requests waiting")
            reply(encode(err), encoding_for(ErrorReply))

    async def handle(self, raw: _Raw) -> Message:
        """Decode one request and compute its reply (an ErrorReply for bad requests)."""
        try:
            request = decode(self.key, raw.payload, self.model, raw.encoding)
        except DecodeError as exc:
            self._counters.decode_errors += 1
            self._counters.requests_failed += 1
            self._bad_log.warning(self.key, f"bad request: {exc}", field=exc.field)
            return ErrorReply(code=ErrorCode.INVALID_REQUEST, detail=str(exc))
        request_id = getattr(request, "request_id", None)
        try:
            reply = await self._handler(request)
        except RequestError as exc:
            self._counters.requests_failed += 1
            return ErrorReply(code=exc.code, detail=exc.detail, request_id=request_id)
        except CableRouteError as exc:
            self._counters.requests_failed += 1
            return ErrorReply(code=ErrorCode.IMPOSSIBLE, detail=str(exc), request_id=request_id)
        self._counters.requests_served += 1
        return reply

    async def run(self) -> None:
        """Answer requests until cancelled; a bug in the handler propagates (and crashes)."""
        while True:
            raw, reply = await self._queue.get()
            answer = await self.handle(raw)
            reply(encode(answer), encoding_for(type(answer)))

    def close(self) -> None:
        """Stop serving."""
        if self._undeclare is not None:
            self._undeclare()
            self._undeclare = None


def decode_reply(key: str, raw: _Raw, reply_model: type[M]) -> M:
    """A query's answer as `reply_model`; an `ErrorReply` raises RequestError."""
    if raw.encoding == encoding_for(ErrorReply):
        err = decode(key, raw.payload, ErrorReply, raw.encoding)
        raise RequestError(err.code, err.detail)
    return decode(key, raw.payload, reply_model, raw.encoding)


@dataclass
class Presence:
    """Which liveliness tokens under a key expression are alive right now."""

    alive: set[str] = field(default_factory=set)
    changed: asyncio.Event = field(default_factory=asyncio.Event)

    def apply(self, key: str, put: bool) -> None:
        """A token on `key` appeared (`put`) or went away."""
        if put:
            self.alive.add(key)
        else:
            self.alive.discard(key)
        self.changed.set()

    async def wait_for(self, keys: set[str]) -> None:
        """Wait until every key in `keys` is alive."""
        while not keys <= self.alive:
            self.changed.clear()
            await self.changed.wait()

    async def wait_gone(self, key: str) -> None:
        """Wait until `key` is no longer alive."""
        while key in self.alive:
            self.changed.clear()
            await self.changed.wait()
