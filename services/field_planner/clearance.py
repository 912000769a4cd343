"""How far every gripper body stays from every clip's and obstacle's solid along a path.

At a TCP point at height z, body b of the gripper's stack (bottom z + lo_b, reach ρ_b;
`shared.footprint`) meets the solid of obstruction h (cylinder of radius r_h up to z_h,
hemisphere on top) where the solid's section at the body's bottom is r_b(z) = r_h for
z + lo_b ≤ z_h, sqrt(r_h² − (z + lo_b − z_h)²) up to z_h + r_h, none above; the gap is
|p − p_h|_xy − r_b(z) − ρ_b (+∞ where the body passes above the solid). A path is
collision-free when its smallest gap over every body is ≥ 0. With a lean the footprint is
swept along x_E and y_E (`shared.footprint`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from services.field_planner.repulsive import Obstruction
from shared.arrays import F64Array
from shared.footprint import UPRIGHT, BodyStack, Lean, gaps_by_body_m


def body_gaps_m(
    points_m: F64Array,
    obstructions: Sequence[Obstruction],
    gripper: BodyStack,
    lean: Lean = UPRIGHT,
) -> F64Array:
    """Gap between each body, leaning by up to `lean`, and each solid, (n, M, B) in m, for
    (n, 3) TCP points."""
    pts = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    if not obstructions:
        return np.full((len(pts), 0, len(gripper.names)), np.inf)
    tops = np.array([ob.top_m for ob in obstructions])
    radii = np.array([ob.radius_m for ob in obstructions])
    return gaps_by_body_m(pts, tops, radii, gripper, lean)


def gaps_m(
    points_m: F64Array,
    obstructions: Sequence[Obstruction],
    gripper: BodyStack,
    lean: Lean = UPRIGHT,
) -> F64Array:
    """Gap between the whole gripper and each solid, (n, M) in m: the nearest body's."""
    gaps = body_gaps_m(points_m, obstructions, gripper, lean)
    return np.asarray(gaps.min(axis=2), dtype=np.float64)


def min_gap_m(
    points_m: F64Array,
    obstructions: Sequence[Obstruction],
    gripper: BodyStack,
    lean: Lean = UPRIGHT,
) -> float:
    """The smallest body-to-solid gap along the points (+∞ with nothing in reach)."""
    gaps = gaps_m(points_m, obstructions, gripper, lean)
    return float(gaps.min()) if gaps.size else float("inf")


def keeps_clear(gaps_along_m: F64Array, gaps_at_start_m: F64Array) -> bool:
    """Does every body keep a gap to each solid h of at least min(0, its gap at the start)
    along a path? gaps_along_m (n, M) and gaps_at_start_m (M,) from `gaps_m`. Out of a
    solid the gripper stays out; from inside one (right after clipping, say) it may only
    come out."""
    along = np.asarray(gaps_along_m, dtype=np.float64)
    if along.size == 0:
        return True
    return bool(np.all(along.min(axis=0) >= np.minimum(0.0, gaps_at_start_m)))
