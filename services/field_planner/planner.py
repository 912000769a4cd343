"""The fixed-step gradient planner of paper Section V.

From p_E the planner moves a fixed step (0.4 cm in the paper) along the normalised
direction field −∇P (descending, z_OT < z_E) or +∇P (ascending, z_OT > z_E), in the
horizontal plane, and stops when it is within the tolerance of O_T horizontally.

Valley floors. Where a repulsive bump meets the attraction, the field's direction turns
round within far less than a 4 mm step, so plain fixed steps bounce across the floor of
the valley that runs round the bump, creeping along it by a fraction of a step per bounce
(and a head-on approach looks like a dead end). When the new direction opposes the previous
one (a negative dot product) the step is taken along their sum instead, normalised: the
across-valley parts cancel and what is left points along the valley floor, the way the
continuous gradient flow goes. The step length stays fixed. At a true local minimum the
sum cancels too (or points back and forth), and the detection below ends the walk.

It always ends, in one of three ways:

- REACHED: within `tolerance_m` of O_T;
- NO_PROGRESS: stuck in a local minimum (maximum when climbing) of P. Fixed normalised
  steps never come to rest there: they oscillate around it. We detect that as
  (a) a zero (or non-finite) gradient, or
  (b) a return to within a quarter step of a point visited two or more steps before
      (an oscillation or a closed loop), or
  (c) `patience` steps in a row without getting half a step closer to O_T than the best
      distance so far (a slow drift or a wide orbit);
  the outcome records where it happened;
- MAX_STEPS: the step budget ran out while still making progress.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from services.field_planner.field import PotentialField
from shared.arrays import F64Array


class PlanOutcome(StrEnum):
    """How a planning step ended."""

    REACHED = "reached"
    NO_PROGRESS = "no_progress"
    MAX_STEPS = "max_steps"


@dataclass(frozen=True)
class Walk:
    """The planner's raw result: (k, 2) points from p_E, and where it got stuck, if it did."""

    outcome: PlanOutcome
    points_xy_m: F64Array
    stuck_at_xy_m: F64Array | None
    closest_index: int


REFRESH = 8
"""Steps between searches for the bumps within reach (`Bumps.nearby`)."""


def default_patience(step_m: float, falloff_m: float) -> int:
    """Steps without progress tolerated: enough to skirt one repulsive region, 2·d_h/step."""
    return max(10, math.ceil(2.0 * falloff_m / step_m))


def walk(
    field: PotentialField,
    goal_xy_m: F64Array,
    step_m: float,
    tolerance_m: float,
    max_steps: int,
    patience: int,
) -> Walk:
    """Follow the field from field.tcp_position_m towards goal_xy_m (2,); always ends."""
    if not (step_m > 0 and tolerance_m > 0 and max_steps >= 1 and patience >= 1):
        raise ValueError(
            f"need step_m > 0, tolerance_m > 0, max_steps >= 1, patience >= 1; got "
            f"{step_m}, {tolerance_m}, {max_steps}, {patience}"
        )
    gx, gy = float(goal_xy_m[0]), float(goal_xy_m[1])
    points = np.empty((max_steps + 1, 2))
    x, y = float(field.tcp_position_m[0]), float(field.tcp_position_m[1])
    points[0] = (x, y)
    best = math.hypot(x - gx, y - gy)
    reference = best
    closest = 0
    since_progress = 0
    revisit = 0.25 * step_m
    visited: dict[tuple[int, int], list[int]] = {_cell(x, y, revisit): [0]}
    # Bumps that can act within the next REFRESH steps, re-found every REFRESH steps.
    reach = field.bumps.reach_m + REFRESH * step_m
    candidates: list[int] = []
    if best <= tolerance_m:
        return Walk(PlanOutcome.REACHED, points[:1].copy(), None, 0)
    px, py = 0.0, 0.0  # the previous normalised direction
    for k in range(1, max_steps + 1):
        if (k - 1) % REFRESH == 0:
            candidates = field.bumps.nearby(x, y, reach)
        dx, dy = field.uphill_at(x, y, candidates)
        norm = math.hypot(dx, dy)
        if not (norm > 1e-12 and math.isfinite(norm)):
            return _stuck(points[:k], x, y, closest)
        dx, dy = dx / norm, dy / norm
        sx, sy = dx, dy
        if dx * px + dy * py < 0.0:  # overshot a valley floor: slide along it
            sx, sy = dx + px, dy + py
            slide = math.hypot(sx, sy)
            sx, sy = (sx / slide, sy / slide) if slide > 1e-9 else (dx, dy)
        px, py = dx, dy
        x += step_m * sx
        y += step_m * sy
        points[k] = (x, y)
        dist = math.hypot(x - gx, y - gy)
        if dist <= tolerance_m:
            return Walk(PlanOutcome.REACHED, points[: k + 1].copy(), None, k)
        if dist < best:
            best, closest = dist, k
        if dist < reference - 0.5 * step_m:
            reference, since_progress = dist, 0
        else:
            since_progress += 1
        if _revisits(visited, points, x, y, k, revisit):
            return _stuck(points[: k + 1], x, y, closest)
        if since_progress >= patience:
            return _stuck(points[: k + 1], x, y, closest)
    return Walk(PlanOutcome.MAX_STEPS, points.copy(), None, closest)


def _cell(x: float, y: float, size: float) -> tuple[int, int]:
    return math.floor(x / size), math.floor(y / size)


def _revisits(
    visited: dict[tuple[int, int], list[int]],
    points: F64Array,
    x: float,
    y: float,
    k: int,
    radius: float,
) -> bool:
    """Is (x, y), step k, within `radius` of a point of step ≤ k − 2? Then record it.

    Points are hashed into square cells of side `radius`, so only the 9 cells around
    (x, y) are searched: constant work per step.
    """
    cx, cy = _cell(x, y, radius)
    r2 = radius * radius
    for i in (cx - 1, cx, cx + 1):
        for j in (cy - 1, cy, cy + 1):
            for idx in visited.get((i, j), ()):
                if idx <= k - 2:
                    px, py = points[idx]
                    if (px - x) ** 2 + (py - y) ** 2 < r2:
                        return True
    visited.setdefault((cx, cy), []).append(k)
    return False


def _stuck(points: F64Array, x: float, y: float, closest: int) -> Walk:
    return Walk(PlanOutcome.NO_PROGRESS, points.copy(), np.array([x, y]), closest)
