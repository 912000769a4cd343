"""Constructed scenes for the field-planner tests and an independent clearance check."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from services.field_planner import Obstruction
from shared.arrays import F64Array

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
START = np.array([0.0, 0.0, 0.10])


def configuration_iii(gap_m: float = 0.047, top_z_m: float = 0.12) -> list[Obstruction]:
    """Two obstacles 5 cm ahead of the TCP, ±gap_m to the sides: their fields overlap.

    With the default d_h = 5 cm the round regions (reaching 5 cm) close the 4.7 cm half
    gap; reshaped with Γ_min ≤ 8.75 cm they reach at most 4.375 cm across φ.
    """
    return [
        Obstruction(np.array([0.05, gap_m, top_z_m]), 0.01),
        Obstruction(np.array([0.05, -gap_m, top_z_m]), 0.01),
    ]


def quat_z(angle_rad: float) -> F64Array:
    """(w, x, y, z) of a rotation by angle_rad about world z."""
    return np.array([np.cos(angle_rad / 2), 0.0, 0.0, np.sin(angle_rad / 2)])


def worst_gap_m(
    points_m: F64Array, obstructions: Sequence[Obstruction], half_width_m: float
) -> float:
    """Smallest (horizontal distance − r − w/2) over points below each solid's apex.

    Deliberately conservative and independent of the library: it uses the full radius r
    at every height up to the hemisphere's apex (not the narrower cap section).
    """
    worst = np.inf
    for ob in obstructions:
        below = points_m[:, 2] <= ob.top_m[2] + ob.radius_m
        if not np.any(below):
            continue
        d = np.hypot(*(points_m[below, :2] - ob.top_m[:2]).T)
        worst = min(worst, float(d.min()) - ob.radius_m - half_width_m)
    return float(worst)
