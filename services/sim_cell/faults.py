"""Fault injection on the simulated cell's output streams (pure: times are arguments).

A `FaultyStream` stands between the simulation and the bus for one stream (`sim/robot`,
`sim/pads`): every message offered to it is dropped, delayed (a fixed delay plus a
uniform jitter, so messages overtake each other), duplicated or held back behind the next
one (reordered) with the probabilities of its `StreamFaults`, or swallowed while the
stream is frozen (a device that stops answering). `due(now_s)` hands out what is due, in
release order. The random draws come from the generator given, so a seeded run repeats.
"""

from __future__ import annotations

import heapq
import itertools
from dataclasses import dataclass, field
from typing import Generic, TypeVar

import numpy as np

from shared.messages import StreamFaults

T = TypeVar("T")


@dataclass
class FaultCounts:
    """What the stage did to the stream so far."""

    offered: int = 0
    dropped: int = 0
    duplicated: int = 0
    reordered: int = 0
    frozen: int = 0


@dataclass
class FaultyStream(Generic[T]):
    """One output stream with its faults."""

    rng: np.random.Generator
    faults: StreamFaults = field(default_factory=StreamFaults)
    counts: FaultCounts = field(default_factory=FaultCounts)
    _queue: list[tuple[float, int, T]] = field(default_factory=list)
    _held: T | None = None
    _order: itertools.count[int] = field(default_factory=itertools.count)

    def offer(self, now_s: float, item: T) -> None:
        """One message from the simulation, at `now_s`."""
        f = self.faults
        self.counts.offered += 1
        if f.frozen:
            self.counts.frozen += 1
            return
        if f.drop and self.rng.random() < f.drop:
            self.counts.dropped += 1
            return
        copies = 1
        if f.duplicate and self.rng.random() < f.duplicate:
            copies = 2
            self.counts.duplicated += 1
        held, self._held = self._held, None
        if f.reorder and held is None and self.rng.random() < f.reorder:
            self._held = item  # goes out right after the next message
            self.counts.reordered += 1
            return
        for _ in range(copies):
            self._push(now_s, item)
        if held is not None:
            self._push(now_s, held)

    def _push(self, now_s: float, item: T) -> None:
        f = self.faults
        delay = f.delay_s + (self.rng.uniform(0.0, f.jitter_s) if f.jitter_s else 0.0)
        heapq.heappush(self._queue, (now_s + delay, next(self._order), item))

    def due(self, now_s: float) -> list[T]:
        """The messages to publish now, in release order."""
        out: list[T] = []
        while self._queue and self._queue[0][0] <= now_s:
            out.append(heapq.heappop(self._queue)[2])
        return out

    def set_faults(self, faults: StreamFaults) -> None:
        """New faults from now on; a held-back message is released with the next one."""
        self.faults = faults
        if faults.frozen:
            self._queue.clear()  # a frozen device sends nothing more, not even late
            self._held = None
