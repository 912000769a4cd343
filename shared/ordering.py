"""Keep a device stream in order: drop samples not newer than the last (pure).

A sample duplicated or overtaken in transit carries a source time not after the newest one
taken; it is dropped and counted. A source clock that goes back by more than `restart_s`
means the device restarted: its samples are taken again from there.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class NewerOnly:
    """Accepts source times in increasing order only."""

    restart_s: float = 1.0
    last_s: float | None = None
    dropped: int = 0
    restarts: int = 0

    def accept(self, source_s: float) -> bool:
        """Whether the sample stamped `source_s` is new; remembers it if so."""
        last = self.last_s
        if last is not None and source_s <= last:
            if last - source_s <= self.restart_s:
                self.dropped += 1
                return False
            self.restarts += 1
        self.last_s = source_s
        return True
