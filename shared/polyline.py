"""Distance from a point to a polyline (pure): the robot gateway's path-deviation limit and
the supervisor's resume check both need it."""

from __future__ import annotations

import numpy as np

from shared.arrays import F64Array


def distance_to_polyline_m(polyline_m: F64Array, point_m: F64Array) -> float:
    """Shortest distance from `point_m` (3,) to the polyline through `polyline_m` (n, 3)."""
    if len(polyline_m) == 1:
        return float(np.linalg.norm(point_m - polyline_m[0]))
    a = polyline_m[:-1]
    d = np.diff(polyline_m, axis=0)
    length2 = np.einsum("ij,ij->i", d, d)
    t = np.clip(np.einsum("ij,ij->i", point_m - a, d) / np.where(length2 > 0, length2, 1.0), 0, 1)
    closest = a + t[:, None] * d
    return float(np.min(np.linalg.norm(closest - point_m, axis=1)))
