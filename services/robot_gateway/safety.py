"""The robot gateway's own limits, checked before any motion and while moving (pure).

Independent of the supervisor: a motion is refused unless every goal pose lies in the
workspace box, the speed is within the limit, the path starts where the TCP is, and the
data it was computed from is fresh. While moving, the measured TCP must stay within
`max_deviation_m` of the planned polyline (the TCP's start point included).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from shared.arrays import F64Array
from shared.messages.codes import OutcomeCause
from shared.polyline import distance_to_polyline_m

__all__ = ["Limits", "Refusal", "check_motion", "distance_to_polyline_m"]


class Refusal(NamedTuple):
    """Which limit a motion breaks, and how (for people)."""

    cause: OutcomeCause
    detail: str


@dataclass(frozen=True)
class Limits:
    """Motion limits of the cell (metres, seconds)."""

    workspace_min_m: tuple[float, float, float]
    workspace_max_m: tuple[float, float, float]
    max_speed_m_s: float
    max_deviation_m: float
    max_data_age_s: float
    max_start_offset_m: float

    def __post_init__(self) -> None:
        if any(lo >= hi for lo, hi in zip(self.workspace_min_m, self.workspace_max_m, strict=True)):
            raise ValueError("workspace_min_m must be below workspace_max_m on every axis")
        if min(self.max_speed_m_s, self.max_deviation_m, self.max_data_age_s) <= 0:
            raise ValueError("speed, deviation and data-age limits must be positive")


def check_motion(
    positions_m: F64Array,
    speed_m_s: float,
    tcp_position_m: F64Array,
    data_age_s: float,
    limits: Limits,
) -> Refusal | None:
    """Why the motion must be refused, or None if it may run."""
    lo = np.asarray(limits.workspace_min_m)
    hi = np.asarray(limits.workspace_max_m)
    outside = np.nonzero(np.any((positions_m < lo) | (positions_m > hi), axis=1))[0]
    if len(outside):
        i = int(outside[0])
        where = np.round(positions_m[i], 4).tolist()
        return Refusal(OutcomeCause.WORKSPACE, f"pose {i} at {where} m is outside the workspace")
    if speed_m_s > limits.max_speed_m_s:
        return Refusal(
            OutcomeCause.SPEED_LIMIT,
            f"speed {speed_m_s:.3f} m/s exceeds the limit {limits.max_speed_m_s:.3f} m/s",
        )
    if data_age_s > limits.max_data_age_s:
        return Refusal(
            OutcomeCause.DATA_TOO_OLD,
            f"computed from data {data_age_s:.3f} s old (limit {limits.max_data_age_s:.3f} s)",
        )
    if data_age_s < -1.0:
        return Refusal(
            OutcomeCause.CLOCK_SKEW,
            f"data stamp {-data_age_s:.3f} s in the future: clocks disagree",
        )
    start = float(np.linalg.norm(positions_m[0] - tcp_position_m))
    step = float(np.linalg.norm(np.diff(positions_m, axis=0), axis=1).max(initial=0.0))
    if start > max(limits.max_start_offset_m, step + limits.max_deviation_m):
        return Refusal(
            OutcomeCause.START_OFFSET,
            f"path starts {start:.4f} m from the TCP (limit {limits.max_start_offset_m:.4f} m)",
        )
    return None
