"""The bus: the one bridge between Zenoh's callback threads and asyncio.

Zenoh callbacks (on its own threads) only copy the bytes out and hand them to the event
loop (`call_soon_threadsafe`); decoding and validation happen there, and bad payloads are
counted, logged at a limited rate and dropped.

- `publish(key, msg)`: stamps `seq` and `stamp_ns`, encodes, puts (commands and events
  block under congestion; state streams drop).
- `subscribe(key, model, latest_only=...)`: the newest sample only, or a bounded FIFO
  (overflow counted, never silent).
- `request(key, req, reply_model)` / `serve(key, request_model, handler)`: request/reply
  over a queryable; an `ErrorReply` becomes a `RequestError`.
- `declare_alive(key)` / `watch_alive(key_expr)`: liveliness tokens for presence;
  `mailbox(key, depth)`: the newest samples, undecoded, taken when the taker wants them.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import logging
import time
from collections.abc import Awaitable, Callable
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
from shared.codec import encode, encoding_for
from shared.errors import BusError
from shared.messages import Message
from shared.zenoh_config import zenoh_reason

M = TypeVar("M", bound=Message)
R = TypeVar("R", bound=Message)

log = logging.getLogger("cableroute.bus")


class ZenohBus:
    """The bus over a Zenoh session. Use as `async with ZenohBus.open(config) as bus:`."""

    def __init__(self, session: zenoh.Session, loop: asyncio.AbstractEventLoop) -> None:
        self._session = session
        self._loop = loop
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._seq: dict[str, itertools.count[int]] = {}
        self._closables: list[Callable[[], None]] = []
        self._tokens: list[zenoh.LivelinessToken] = []
        self.counters = BusCounters()
        self._bad_log = RateLimitedLog(log)
        self._closed = False

    @classmethod
    async def open(cls, config: zenoh.Config) -> ZenohBus:
        """Open a session (off the loop: opening may take a while)."""
        try:
            session = await asyncio.to_thread(zenoh.open, config)
        except zenoh.ZError as exc:
            raise BusError(f"cannot open Zenoh session: {zenoh_reason(exc)}") from None
        return cls(session, asyncio.get_running_loop())

    async def __aenter__(self) -> ZenohBus:
        return self

    async def __aexit__(self, *exc: object) -> None:
        self.close()

    @property
    def session(self) -> zenoh.Session:
        """The underlying Zenoh session."""
        return self._session

    def _post(self, fn: Callable[..., None], *args: Any) -> None:
        # On Zenoh threads: hand over to the loop, never block (RuntimeError: loop closed).
        if not self._closed:
            with contextlib.suppress(RuntimeError):
                self._loop.call_soon_threadsafe(fn, *args)

    def _publisher(self, key: str, model: type[Message], reliable: bool) -> zenoh.Publisher:
        pub = self._publishers.get(key)
        if pub is None:
            pub = self._session.declare_publisher(
                key,
                encoding=zenoh.Encoding(encoding_for(model)),
                congestion_control=(
                    zenoh.CongestionControl.BLOCK if reliable else zenoh.CongestionControl.DROP
                ),
            )
            self._publishers[key] = pub
            self._seq[key] = itertools.count(1)
        return pub

    def publish(self, key: str, message: Message, *, reliable: bool = True) -> Message:
        """Stamp, encode and put `message` on `key`; returns the stamped message.

        Commands and events (`reliable`) go out with `Session.put`, blocking under
        congestion: measured here, a declared publisher lost 7 of 60 first samples sent
        right after its matching status turned true, `Session.put` none. State streams use
        a declared publisher that drops under congestion (only the newest sample matters).
        """
        pub = self._publisher(key, type(message), reliable)
        stamped = message.model_copy(
            update={"seq": next(self._seq[key]), "stamp_ns": time.time_ns()}
        )
        encoding = zenoh.Encoding(encoding_for(type(message)))
        if reliable:
            self._session.put(
                key,
                encode(stamped),
                encoding=encoding,
                congestion_control=zenoh.CongestionControl.BLOCK,
            )
        else:
            pub.put(encode(stamped), encoding=encoding)
        self.counters.published += 1
        return stamped

    async def wait_for_subscribers(
        self, key: str, model: type[Message], *, reliable: bool = True, timeout_s: float = 5.0
    ) -> None:
        """Wait until some subscriber matches `key` (a put sent before that may be lost)."""
        await _matched(self._publisher(key, model, reliable), self._post, key, timeout_s)

    def put_raw(self, key: str, payload: bytes, encoding: str) -> None:
        """Put bytes as they are (replay, fault injection), blocking under congestion."""
        self._session.put(
            key,
            payload,
            encoding=zenoh.Encoding(encoding),
            congestion_control=zenoh.CongestionControl.BLOCK,
        )

    def subscribe(
        self, key: str, model: type[M], *, latest_only: bool, depth: int = DEFAULT_FIFO_DEPTH
    ) -> Subscription[M]:
        """Subscribe to `key` as `model`; latest-only for state, FIFO for commands/events."""
        sub = Subscription(key, model, latest_only, depth, self.counters, self._bad_log)

        def on_sample(sample: zenoh.Sample) -> None:
            raw = _Raw(sample.payload.to_bytes(), str(sample.encoding), time.monotonic())
            self._post(sub._push, raw)

        zsub = self._session.declare_subscriber(key, on_sample)
        sub._undeclare = zsub.undeclare
        self._closables.append(sub.close)
        return sub

    def subscribe_raw(
        self, key_expr: str, on_sample: Callable[[str, bytes, str, int | None], None]
    ) -> Callable[[], None]:
        """Every sample under `key_expr`, undecoded, delivered on the loop (the recorder).

        `on_sample(key, payload, encoding, source_stamp_ns)`; returns an undeclare function.
        """

        def cb(sample: zenoh.Sample) -> None:
            stamp = sample.timestamp
            stamp_ns = None if stamp is None else int(stamp.get_time().timestamp() * 1e9)
            self._post(
                on_sample,
                str(sample.key_expr),
                sample.payload.to_bytes(),
                str(sample.encoding),
                stamp_ns,
            )

        zsub = self._session.declare_subscriber(key_expr, cb)
        self._closables.append(zsub.undeclare)
        return zsub.undeclare

    def mailbox(self, key_expr: str, depth: int) -> Mailbox:
        """A Mailbox of the newest `depth` samples under `key_expr` (undeclared on close)."""
        box = Mailbox(depth)

        def cb(sample: zenoh.Sample) -> None:
            box.put(
                RawSample(str(sample.key_expr), sample.payload.to_bytes(), str(sample.encoding))
            )

        zsub = self._session.declare_subscriber(key_expr, cb)
        self._closables.append(zsub.undeclare)
        return box

    def serve(
        self, key: str, model: type[M], handler: Callable[[M], Awaitable[Message]]
    ) -> Server[M]:
        """Declare a queryable on `key`; run `server.run()` in the service's TaskGroup."""
        server = Server(key, model, handler, self.counters, self._bad_log)

        def on_query(query: zenoh.Query) -> None:
            payload = query.payload.to_bytes() if query.payload is not None else b""
            encoding = str(query.encoding) if query.encoding is not None else ""
            raw = _Raw(payload, encoding, time.monotonic())
            reply_key = query.key_expr

            def reply(data: bytes, enc: str) -> None:
                try:
                    query.reply(reply_key, data, encoding=zenoh.Encoding(enc))
                finally:
                    query.drop()  # type: ignore[no-untyped-call]  # finalise now, or the caller waits for its timeout

            self._post(server._push, raw, reply)

        zq = self._session.declare_queryable(key, on_query)
        server._undeclare = zq.undeclare
        self._closables.append(server.close)
        return server

    async def request(
        self, key: str, request: Message, reply_model: type[R], *, timeout_s: float = 5.0
    ) -> R:
        """Send `request` to the queryable on `key` and return its reply as `reply_model`."""
        stamped = request.model_copy(update={"stamp_ns": time.time_ns()})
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
        """Send bytes as they are as a request (fault injection); decode the reply."""
        done: asyncio.Future[list[_Raw | str]] = self._loop.create_future()
        replies: list[_Raw | str] = []

        def on_reply(reply: zenoh.Reply) -> None:
            ok = reply.ok
            if ok is not None:
                replies.append(_Raw(ok.payload.to_bytes(), str(ok.encoding), time.monotonic()))
            else:
                err = reply.err
                replies.append(err.payload.to_string() if err is not None else "error")

        def finish() -> None:
            if not done.done():
                done.set_result(list(replies))

        def on_done() -> None:
            self._post(finish)

        self._session.get(
            key,
            zenoh.handlers.Callback(on_reply, on_done),
            payload=payload,
            encoding=zenoh.Encoding(encoding),
            timeout=timeout_s,
        )
        try:
            # asyncio.timeout, not wait_for: on Python 3.11 wait_for drops a cancellation
            # that arrives in the turn of the loop the reply does.
            async with asyncio.timeout(timeout_s + 1.0):
                got = await done
        except TimeoutError:
            raise BusError(f"{key}: no reply within {timeout_s} s") from None
        return _first_reply(key, got, reply_model)

    def declare_alive(self, key: str) -> None:
        """Declare a liveliness token on `key` for as long as the bus is open."""
        self._tokens.append(self._session.liveliness().declare_token(key))

    def watch_alive(self, key_expr: str) -> Presence:
        """Track which liveliness tokens under `key_expr` are alive (with history)."""
        presence = Presence()

        def cb(sample: zenoh.Sample) -> None:
            self._post(presence.apply, str(sample.key_expr), sample.kind == zenoh.SampleKind.PUT)

        zsub = self._session.liveliness().declare_subscriber(key_expr, cb, history=True)
        self._closables.append(zsub.undeclare)
        return presence

    def close(self) -> None:
        """Undeclare everything and close the session (idempotent)."""
        if self._closed:
            return
        self._closed = True
        for undeclare in reversed(self._closables):
            undeclare()
        for token in self._tokens:
            token.undeclare()  # type: ignore[no-untyped-call]
        for pub in self._publishers.values():
            pub.undeclare()  # type: ignore[no-untyped-call]
        self._session.close()  # type: ignore[no-untyped-call]


async def _matched(
    pub: zenoh.Publisher, post: Callable[..., None], key: str, timeout_s: float
) -> None:
    """Return once `pub` matches a subscriber; BusError after `timeout_s`."""
    matched = asyncio.Event()

    def on_status(status: zenoh.MatchingStatus) -> None:
        if status.matching:
            post(matched.set)

    listener = pub.declare_matching_listener(on_status)
    try:
        # eclipse-zenoh 1.10 returns a MatchingStatus here (its stub says bool).
        status: object = pub.matching_status
        if not bool(getattr(status, "matching", status)):
            await asyncio.wait_for(matched.wait(), timeout_s)
    except TimeoutError:
        raise BusError(f"{key}: no subscriber within {timeout_s} s") from None
    finally:
        listener.undeclare()  # type: ignore[no-untyped-call]


def _first_reply(key: str, got: list[_Raw | str], reply_model: type[R]) -> R:
    """The first answer of a query decoded as `reply_model`; an `ErrorReply` raises
    RequestError, errors only (or nothing) BusError."""
    answers = [r for r in got if isinstance(r, _Raw)]
    if not answers:
        detail = "; ".join(r for r in got if isinstance(r, str)) or "no queryable answered"
        raise BusError(f"{key}: {detail}")
    return decode_reply(key, answers[0], reply_model)
