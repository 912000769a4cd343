"""The bounded queue between the bus and the recorder's writer, and what it had to drop.

It holds at most `max_messages` samples in arrival order. When a sample arrives at a full
queue, the oldest queued sample of a state stream (a `LATEST` topic, or a key outside the
topic table) is dropped to make room; when only commands and events are queued, the
arriving sample is dropped instead, so what is recorded of a command/event stream is
always a gap-free prefix. Every drop is counted per key (a channel's topic). The bound
and the policy: `docs/recorder-queue.md`.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class Sample:
    """One sample as the bus handed it over: bytes as sent, times in ns."""

    key: str
    payload: bytes
    encoding: str
    received_ns: int
    source_stamp_ns: int | None


class HandOver:
    """A FIFO of at most `max_messages` samples; state streams give way first when full."""

    def __init__(self, max_messages: int, is_state: Callable[[str], bool]) -> None:
        if max_messages < 1:
            raise ValueError(f"max_messages must be >= 1, got {max_messages}")
        self.max_messages = max_messages
        self._is_state = is_state
        self._state: deque[tuple[int, Sample]] = deque()
        self._every: deque[tuple[int, Sample]] = deque()
        self._arrivals = 0
        self.dropped: dict[str, int] = {}  # key → samples dropped
        self.seen: set[str] = set()  # every key handed over, kept or dropped
        self.high_water = 0  # the most samples queued at once

    def __len__(self) -> int:
        return len(self._state) + len(self._every)

    @property
    def dropped_total(self) -> int:
        """Samples dropped on every key."""
        return sum(self.dropped.values())

    def put(self, sample: Sample) -> Sample | None:
        """Queue `sample`; returns the sample dropped to keep the bound (None if none was)."""
        self.seen.add(sample.key)
        self._arrivals += 1
        state = self._is_state(sample.key)
        victim: Sample | None = None
        if len(self) >= self.max_messages:
            if not self._state:
                self._count(sample)
                return sample
            victim = self._state.popleft()[1]
            self._count(victim)
        (self._state if state else self._every).append((self._arrivals, sample))
        self.high_water = max(self.high_water, len(self))
        return victim

    def take(self, n: int) -> list[Sample]:
        """Up to `n` queued samples, oldest first (in the order they arrived)."""
        out: list[Sample] = []
        state, every = self._state, self._every
        while len(out) < n and (state or every):
            if not every or (state and state[0][0] < every[0][0]):
                out.append(state.popleft()[1])
            else:
                out.append(every.popleft()[1])
        return out

    def _count(self, sample: Sample) -> None:
        self.dropped[sample.key] = self.dropped.get(sample.key, 0) + 1
