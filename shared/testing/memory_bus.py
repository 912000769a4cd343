"""An in-memory bus for unit tests (implements `shared.bus_protocol.Bus`).

What crosses it is encoded and decoded by `shared.codec` exactly as on the wire: payloads
reach subscriptions and queryables through the same `Subscription`/`Server` decode path the
Zenoh bus uses, so a schema-invalid or malformed payload (`put_raw`) is counted and dropped
as there. Delivery is on the event loop's next turn in publish order (the Zenoh bus hands
samples over with `call_soon_threadsafe`); `await bus.settled()` waits for it. Keys match
as Zenoh key expressions. Time (receive stamps, request timeouts) comes from the clock.
"""

from __future__ import annotations

import asyncio
import itertools
import logging
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar

import zenoh

from shared.bus_endpoints import (
    DEFAULT_FIFO_DEPTH,
    BusCounters,
    Mailbox,
    Presence,
    RateLimitedLog,
    RawSample,
    Server,
    Subscription,
    _Raw,
    decode_reply,
)
from shared.clock import Clock, SystemClock
from shared.codec import encode, encoding_for
from shared.errors import BusError
from shared.messages import Message
from shared.testing.fake_clock import settled

M = TypeVar("M", bound=Message)
R = TypeVar("R", bound=Message)

log = logging.getLogger("cableroute.bus.memory")

RawCallback = Callable[[str, bytes, str, int | None], None]


def _matches(a: str, b: str) -> bool:
    return bool(zenoh.KeyExpr(a).intersects(zenoh.KeyExpr(b)))


@dataclass
class _Network:
    """What every bus on one in-memory network shares (the router's view)."""

    subscriptions: list[Subscription[Any]] = field(default_factory=list)
    raw: list[tuple[str, RawCallback]] = field(default_factory=list)
    mailboxes: list[tuple[str, Mailbox]] = field(default_factory=list)
    servers: list[Server[Any]] = field(default_factory=list)
    tokens: list[str] = field(default_factory=list)
    watchers: list[tuple[str, Presence]] = field(default_factory=list)
    subscribed: asyncio.Event = field(default_factory=asyncio.Event)
    in_flight: int = 0


class InMemoryBus:
    """One session on an in-memory network; `peer()` opens another on the same network."""

    def __init__(self, clock: Clock | None = None, *, _network: _Network | None = None) -> None:
        self.clock: Clock = clock or SystemClock()
        self._net = _network or _Network()
        self._seq: dict[str, itertools.count[int]] = {}
        self._closables: list[Callable[[], None]] = []
        self._tokens: list[str] = []
        self._bad_log = RateLimitedLog(log)
        self._closed = False
        self.counters = BusCounters()

    def peer(self) -> InMemoryBus:
        """Another session on the same network (its own counters, tokens and `seq`)."""
        return InMemoryBus(self.clock, _network=self._net)

    async def settled(self) -> None:
        """Until every sample sent so far is delivered and every other task waits."""
        await settled()
        while self._net.in_flight:
            await settled()

    def _later(self, fn: Callable[..., None], *args: Any) -> None:
        def deliver() -> None:
            self._net.in_flight -= 1
            fn(*args)

        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:  # no loop (closed after a test): nobody is left to wait
            fn(*args)
            return
        self._net.in_flight += 1
        loop.call_soon(deliver)

    def _raw(self, payload: bytes, encoding: str) -> _Raw:
        return _Raw(payload, encoding, self.clock.monotonic())

    def publish(self, key: str, message: Message, *, reliable: bool = True) -> Message:
        """Stamp `seq` (per key, from 1) and `stamp_ns`, encode, deliver to every match."""
        del reliable  # nothing is congested in memory: state streams lose nothing either
        seq = self._seq.setdefault(key, itertools.count(1))
        stamped = message.model_copy(update={"seq": next(seq), "stamp_ns": self.clock.time_ns()})
        self.put_raw(key, encode(stamped), encoding_for(type(message)))
        self.counters.published += 1
        return stamped

    def put_raw(self, key: str, payload: bytes, encoding: str) -> None:
        """Deliver bytes as they are: subscriptions decode them (or count them as bad)."""
        for sub in self._net.subscriptions:
            if _matches(sub.key, key):
                self._later(sub._push, self._raw(payload, encoding))
        for key_expr, box in self._net.mailboxes:
            if _matches(key_expr, key):  # at once: Zenoh's thread puts it, not the loop
                box.put(RawSample(key, payload, encoding))
        stamp_ns = self.clock.time_ns()
        for key_expr, on_sample in self._net.raw:
            if _matches(key_expr, key):
                self._later(on_sample, key, payload, encoding, stamp_ns)

    async def wait_for_subscribers(
        self, key: str, model: type[Message], *, reliable: bool = True, timeout_s: float = 5.0
    ) -> None:
        """Until a subscription (decoded or raw) matches `key`; BusError after `timeout_s`."""
        del model, reliable

        def matched() -> bool:
            keys = [s.key for s in self._net.subscriptions]
            keys += [k for k, _ in self._net.raw] + [k for k, _ in self._net.mailboxes]
            return any(_matches(k, key) for k in keys)

        async def until_matched() -> None:
            while not matched():
                self._net.subscribed.clear()
                await self._net.subscribed.wait()

        if not await self._within(until_matched(), timeout_s):
            raise BusError(f"{key}: no subscriber within {timeout_s} s")

    async def _within(self, work: Awaitable[object], timeout_s: float) -> bool:
        """Whether `work` ends before the clock passes `timeout_s` from now."""
        deadline = self.clock.monotonic() + timeout_s
        done = asyncio.ensure_future(work)
        timer = asyncio.ensure_future(self.clock.sleep_until(deadline))
        try:
            await asyncio.wait((done, timer), return_when=asyncio.FIRST_COMPLETED)
        finally:
            timer.cancel()
            if not done.done():
                done.cancel()
        return done.done() and not done.cancelled()

    def subscribe(
        self, key: str, model: type[M], *, latest_only: bool, depth: int = DEFAULT_FIFO_DEPTH
    ) -> Subscription[M]:
        """Subscribe to `key` as `model`; latest-only for state, FIFO for commands/events."""
        sub = Subscription(key, model, latest_only, depth, self.counters, self._bad_log)
        self._net.subscriptions.append(sub)
        sub._undeclare = lambda: self._net.subscriptions.remove(sub)
        self._closables.append(sub.close)
        self._net.subscribed.set()
        return sub

    def subscribe_raw(self, key_expr: str, on_sample: RawCallback) -> Callable[[], None]:
        """Every sample under `key_expr`, undecoded, stamped with the clock's `time_ns`."""
        entry = (key_expr, on_sample)
        self._net.raw.append(entry)
        self._net.subscribed.set()

        def undeclare() -> None:
            if entry in self._net.raw:
                self._net.raw.remove(entry)

        self._closables.append(undeclare)
        return undeclare

    def mailbox(self, key_expr: str, depth: int) -> Mailbox:
        """A Mailbox of the newest `depth` samples under `key_expr`, filled as they are put."""
        box = Mailbox(depth)
        entry = (key_expr, box)
        self._net.mailboxes.append(entry)
        self._net.subscribed.set()
        self._closables.append(lambda: self._net.mailboxes.remove(entry))
        return box

    def serve(
        self, key: str, model: type[M], handler: Callable[[M], Awaitable[Message]]
    ) -> Server[M]:
        """Declare a queryable on `key`; run `server.run()` in a task, as in a service."""
        server = Server(key, model, handler, self.counters, self._bad_log)
        self._net.servers.append(server)
        server._undeclare = lambda: self._net.servers.remove(server)
        self._closables.append(server.close)
        return server

    async def request(
        self, key: str, request: Message, reply_model: type[R], *, timeout_s: float = 5.0
    ) -> R:
        """Send `request` to the queryable on `key` and return its reply as `reply_model`."""
        stamped = request.model_copy(update={"stamp_ns": self.clock.time_ns()})
        return await self.request_raw(
            key, encode(stamped), encoding_for(type(request)), reply_model, timeout_s=timeout_s
        )

    async def request_raw(
        self,
        key: str,
        payload: bytes,
        encoding: str,
        reply_model: type[R],
        *,
        timeout_s: float = 5.0,
    ) -> R:
        """Send bytes as a request to the first matching queryable; decode its reply.

        As on Zenoh: no queryable is BusError "no queryable answered", no reply within
        `timeout_s` (on the clock) BusError "Timeout", an `ErrorReply` a RequestError.
        """
        server = next((s for s in self._net.servers if _matches(s.key, key)), None)
        if server is None:
            raise BusError(f"{key}: no queryable answered")
        answered: asyncio.Future[_Raw] = asyncio.get_running_loop().create_future()

        def reply(data: bytes, enc: str) -> None:
            if not answered.done():
                answered.set_result(self._raw(data, enc))

        self._later(server._push, self._raw(payload, encoding), reply)
        if not await self._within(answered, timeout_s):
            raise BusError(f"{key}: Timeout")  # Zenoh's error reply on a query timeout
        return decode_reply(key, answered.result(), reply_model)

    def declare_alive(self, key: str) -> None:
        """Declare a liveliness token on `key` until `close()`."""
        self._tokens.append(key)
        self._net.tokens.append(key)
        self._tell_watchers(key)

    def watch_alive(self, key_expr: str) -> Presence:
        """Track which liveliness tokens under `key_expr` are alive (with history)."""
        presence = Presence()
        presence.alive |= {k for k in self._net.tokens if _matches(key_expr, k)}
        self._net.watchers.append((key_expr, presence))
        self._closables.append(lambda: self._net.watchers.remove((key_expr, presence)))
        return presence

    def _tell_watchers(self, key: str) -> None:
        alive = key in self._net.tokens
        for key_expr, presence in self._net.watchers:
            if _matches(key_expr, key):
                self._later(presence.apply, key, alive)

    def close(self) -> None:
        """Undeclare everything this session declared (idempotent)."""
        if self._closed:
            return
        self._closed = True
        for undeclare in reversed(self._closables):
            undeclare()
        for token in self._tokens:
            self._net.tokens.remove(token)
            self._tell_watchers(token)
