"""What services ask of the bus: `ZenohBus` and the in-memory `shared.testing` bus both
satisfy this, so a service takes a `Bus` and a test hands it the double."""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from typing import Protocol, TypeVar

from shared.bus_endpoints import (
    DEFAULT_FIFO_DEPTH,
    BusCounters,
    Mailbox,
    Presence,
    Server,
    Subscription,
)
from shared.messages import Message

M = TypeVar("M", bound=Message)
R = TypeVar("R", bound=Message)


class Bus(Protocol):
    """Publish/subscribe, request/reply and liveliness, as `shared.bus` describes them."""

    @property
    def counters(self) -> BusCounters:
        """Counters every service reports in its health."""
        ...

    def publish(self, key: str, message: Message, *, reliable: bool = True) -> Message:
        """Stamp, encode and put `message` on `key`; returns the stamped message."""
        ...

    def put_raw(self, key: str, payload: bytes, encoding: str) -> None:
        """Put bytes as they are (replay, fault injection)."""
        ...

    async def wait_for_subscribers(
        self, key: str, model: type[Message], *, reliable: bool = True, timeout_s: float = 5.0
    ) -> None:
        """Wait until some subscriber matches `key`; BusError after `timeout_s`."""
        ...

    def subscribe(
        self, key: str, model: type[M], *, latest_only: bool, depth: int = DEFAULT_FIFO_DEPTH
    ) -> Subscription[M]:
        """Subscribe to `key` as `model`; latest-only for state, FIFO for commands/events."""
        ...

    def subscribe_raw(
        self, key_expr: str, on_sample: Callable[[str, bytes, str, int | None], None]
    ) -> Callable[[], None]:
        """Every sample under `key_expr`, undecoded; returns an undeclare function."""
        ...

    def mailbox(self, key_expr: str, depth: int) -> Mailbox:
        """The newest `depth` samples under `key_expr`, undecoded, taken when wanted."""
        ...

    def serve(
        self, key: str, model: type[M], handler: Callable[[M], Awaitable[Message]]
    ) -> Server[M]:
        """Declare a queryable on `key`; run `server.run()` in the service's TaskGroup."""
        ...

    async def request(
        self, key: str, request: Message, reply_model: type[R], *, timeout_s: float = 5.0
    ) -> R:
        """Send `request` to the queryable on `key` and return its reply as `reply_model`."""
        ...

    async def request_raw(
        self,
        key: str,
        payload: bytes,
        encoding: str,
        reply_model: type[R],
        *,
        timeout_s: float = 5.0,
    ) -> R:
        """Send bytes as they are as a request; decode the reply."""
        ...

    def declare_alive(self, key: str) -> None:
        """Declare a liveliness token on `key` for as long as the bus is open."""
        ...

    def watch_alive(self, key_expr: str) -> Presence:
        """Track which liveliness tokens under `key_expr` are alive (with history)."""
        ...

    def close(self) -> None:
        """Undeclare everything (idempotent)."""
        ...
