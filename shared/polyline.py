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


def distances_to_polyline_m(polyline_m: F64Array, points_m: F64Array) -> F64Array:
    """Shortest distance from each of `points_m` (k, 3) to the polyline `polyline_m` (n, 3):
    (k,) in m. Each point is projected on every segment, t clipped to [0, 1]."""
    pts = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    if len(polyline_m) == 1:
        return np.asarray(np.linalg.norm(pts - polyline_m[0], axis=1), dtype=np.float64)
    a = polyline_m[:-1]
    d = np.diff(polyline_m, axis=0)
    length2 = np.where((l2 := np.einsum("ij,ij->i", d, d)) > 0, l2, 1.0)
    rel = pts[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("kij,ij->ki", rel, d) / length2, 0.0, 1.0)
    gap = rel - t[:, :, None] * d[None, :, :]
    return np.asarray(np.min(np.linalg.norm(gap, axis=2), axis=1), dtype=np.float64)
