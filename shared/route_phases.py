"""What the TCP was doing along a route's executed path: the phases a `RouteSummary` marks
(pure).

approach: to the cable just past clip 1 and closing on it; sliding: sensing, aligning,
planning and sliding along the cable (the potential field's steps and the final slide);
clipping: grasping before a clip, the scripted clipping skill and reopening after it;
recovery: backing off a missed clip and moving to the cable to close on it again.
"""

from __future__ import annotations

import enum
from collections.abc import Sequence


class RoutePhase(enum.StrEnum):
    """A phase of a route's executed path."""

    APPROACH = "approach"
    SLIDING = "sliding"
    CLIPPING = "clipping"
    RECOVERY = "recovery"


def phase_starts(phases: Sequence[RoutePhase]) -> tuple[tuple[RoutePhase, int], ...]:
    """Run-length form of one phase per path sample: (phase, index of its first sample),
    each run lasting to the next one's start."""
    return tuple((p, i) for i, p in enumerate(phases) if i == 0 or p is not phases[i - 1])
