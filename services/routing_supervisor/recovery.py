"""Recovery instead of abort: which recovery an abort calls for, its budget, and the
geometry of going back to the cable (pure). Lengths in m, times in s.

A recovery is entered at most `tries` times per clip approached and lasts at most `time_s`
each time; `RecoveryLog` counts, per kind, how many were entered and how many came back
into the loop. Re-acquiring goes up to a travel height that clears every solid with the
fingers' bottom, over the cable where S_F puts it at an arc whose descent keeps every
gripper body clear of every solid, and down (`descent_gap_m`, `clear_arc_m`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from shared.abort_reasons import AbortReason, RecoveryKind
from shared.arrays import F64Array
from shared.footprint import BodyStack
from shared.scene import Solid

_FROM_ABORT = {
    AbortReason.CABLE_LOST: RecoveryKind.CABLE_LOST,
    AbortReason.INSERTION_MISSED: RecoveryKind.MISSED_INSERTION,
}


def recovery_for(reason: AbortReason, enabled: bool, uses_field: bool) -> RecoveryKind | None:
    """The recovery an abort raised in the loop calls for (None: end the route).

    Only a field route recovers: finding the cable again needs S_F, and the local-only
    baseline is the paper's reference [3] as it is."""
    if not (enabled and uses_field):
        return None
    return _FROM_ABORT.get(reason)


@dataclass(frozen=True)
class Budget:
    """At most `tries` entries per clip approached, each at most `time_s` long."""

    tries: int
    time_s: float

    def __post_init__(self) -> None:
        if self.tries < 0 or not self.time_s > 0:
            raise ValueError(f"a budget needs tries >= 0 and time_s > 0, got {self}")


@dataclass
class RecoveryLog:
    """Per route: tries per (kind, clip) and, per kind, entered and recovered counts."""

    tries: dict[tuple[RecoveryKind, int], int] = field(default_factory=dict)
    entered: dict[RecoveryKind, int] = field(default_factory=dict)
    recovered: dict[RecoveryKind, int] = field(default_factory=dict)

    def enter(self, kind: RecoveryKind, clip: int, budget: Budget) -> bool:
        """Count an entry towards `clip` (0-based); False once its tries are spent."""
        used = self.tries.get((kind, clip), 0)
        if used >= budget.tries:
            return False
        self.tries[(kind, clip)] = used + 1
        self.entered[kind] = self.entered.get(kind, 0) + 1
        return True

    def came_back(self, kind: RecoveryKind) -> None:
        """The recovery of `kind` entered last brought the route back into the loop."""
        if self.recovered.get(kind, 0) >= self.entered.get(kind, 0):
            raise ValueError(f"{kind}: recovered more often than entered")
        self.recovered[kind] = self.recovered.get(kind, 0) + 1

    def used(self, kind: RecoveryKind, clip: int) -> int:
        """Entries of `kind` towards `clip` so far."""
        return self.tries.get((kind, clip), 0)


def travel_height_m(
    solids: tuple[Solid, ...], stack: BodyStack, clearance_m: float, *heights_m: float
) -> float:
    """The TCP height at which every body of `stack` clears every solid's top by
    `clearance_m`, and no lower than any of `heights_m` (where the move starts and ends).

    z = max(max_h z_h − min_b bottom_b + clearance, heights)."""
    lowest = float(np.min(stack.bottoms_m))
    tops = [s.top_m[2] - lowest + clearance_m for s in solids]
    return float(max([*tops, *heights_m]))


def descent_gap_m(point_m: F64Array, solids: tuple[Solid, ...], stack: BodyStack) -> float:
    """The smallest horizontal gap between a gripper body and a solid with the TCP at
    `point_m` (3,): over each body b reaching below a solid's top z_h,
    |p_xy − p_h,xy| − r_h − ρ_b (+inf when no body reaches below any top)."""
    gap = np.inf
    p = np.asarray(point_m, dtype=np.float64)
    for s in solids:
        top = np.asarray(s.top_m, dtype=np.float64)
        below = p[2] + stack.bottoms_m < top[2]
        if not np.any(below):
            continue
        d = float(np.linalg.norm(p[:2] - top[:2])) - s.radius_m
        gap = min(gap, d - float(np.max(stack.reaches_m[below])))
    return float(gap)


def clear_arc_m(
    points_m: F64Array, arcs_m: F64Array, wanted_m: float, clearance_m: float, gaps_m: F64Array
) -> float | None:
    """The arc of `arcs_m` (n,) nearest `wanted_m` whose descent gap `gaps_m` (n,) is at
    least `clearance_m` (None: none is); `points_m` (n, 3) are the cable's points there."""
    if len(points_m) != len(arcs_m) or len(arcs_m) != len(gaps_m):
        raise ValueError("one point and one gap per arc")
    ok = np.flatnonzero(np.asarray(gaps_m) >= clearance_m)
    if ok.size == 0:
        return None
    arcs = np.asarray(arcs_m, dtype=np.float64)
    return float(arcs[ok[np.argmin(np.abs(arcs[ok] - wanted_m))]])


def search_offsets_m(opening_m: float, cable_diameter_m: float) -> tuple[float, ...]:
    """Offsets along the TCP's y axis at which to close, in order: on the predicted cable,
    then half a capture width either side. Closing from `opening_m` takes a cable lying
    within ±(opening − d)/2 of the TCP, so the three closings sweep a band 1.5 times as wide."""
    half = 0.5 * (opening_m - cable_diameter_m)
    if half <= 0:
        raise ValueError(f"an opening of {opening_m} m does not take a {cable_diameter_m} m cable")
    return (0.0, half, -half)
