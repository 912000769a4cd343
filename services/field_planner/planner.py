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

With `escape` the walk does not end at its first no-progress detection: it switches the
vortex on round the solids trapping the TCP (`vortex.py`) and keeps descending within the
same budget of `max_steps` steps computed. Going on, it sets out again from the point
closest to O_T (the oscillation at the trap is dropped from the path); the detection starts
afresh (its memory of visited points is cleared when the vortex goes on, grows or goes
off). No progress with the vortex on turns the solids trapping the TCP there too, and ends
the walk when none is new. Without `escape` the walk is the one above, step for step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from services.field_planner.field import PotentialField
from services.field_planner.vortex import Vortex
from shared.arrays import F64Array


class PlanOutcome(StrEnum):
    """How a planning step ended."""

    REACHED = "reached"
    NO_PROGRESS = "no_progress"
    MAX_STEPS = "max_steps"


@dataclass(frozen=True)
class Walk:
    """The planner's raw result: (k, 2) points from p_E, and where it got stuck, if it did;
    escape_steps of the steps were taken with the vortex on."""

    outcome: PlanOutcome
    points_xy_m: F64Array
    stuck_at_xy_m: F64Array | None
    closest_index: int
    escape_steps: int = 0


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
    escape: bool = False,
) -> Walk:
    """Follow the field from field.tcp_position_m towards goal_xy_m (2,); always ends.

    `escape`: turn the vortex on where no progress is made (module docstring).
    """
    if not (step_m > 0 and tolerance_m > 0 and max_steps >= 1 and patience >= 1):
        raise ValueError(
            f"need step_m > 0, tolerance_m > 0, max_steps >= 1, patience >= 1; got "
            f"{step_m}, {tolerance_m}, {max_steps}, {patience}"
        )
    goal = np.asarray(goal_xy_m, dtype=np.float64)
    run = _Run(field, goal, step_m, tolerance_m, np.empty((max_steps + 1, 2)))
    run.points[0] = field.tcp_position_m[:2]
    run.best = math.hypot(run.points[0, 0] - goal[0], run.points[0, 1] - goal[1])
    if run.best <= tolerance_m:
        return Walk(PlanOutcome.REACHED, run.points[:1].copy(), None, 0)
    vortex = Vortex(field, goal, step_m) if escape else None
    turning: dict[int, float] | None = None  # the vortex's senses while it is on
    taken = 0  # steps computed, the ones dropped by setting out again included
    while True:
        start = run.k
        wait = patience if vortex is None or turning is None else max(patience, vortex.patience)
        outcome = run.descend(max_steps - taken, vortex, turning, wait)
        taken += run.k - start
        if outcome is None:  # the vortex went off
            turning = None
            continue
        steps_on = 0 if vortex is None else vortex.steps
        k = run.k
        if outcome is PlanOutcome.NO_PROGRESS:
            if vortex is not None and vortex.engage(run.points, run.progressed, k, run.best):
                if turning is None:  # on: set out from the closest point, not the oscillation
                    run.k, run.px, run.py = run.closest, 0.0, 0.0
                turning = vortex.turning
                continue
            stuck = run.points[k].copy()
            return Walk(outcome, run.points[: k + 1].copy(), stuck, run.closest, steps_on)
        return Walk(outcome, run.points[: k + 1].copy(), None, run.closest, steps_on)


@dataclass
class _Run:
    """A walk in the making: its points (max_steps + 1, 2), the last one k, the previous
    direction (px, py), the best distance to O_T and its step, the step that last made
    progress."""

    field: PotentialField
    goal: F64Array
    step_m: float
    tolerance_m: float
    points: F64Array
    k: int = 0
    px: float = 0.0
    py: float = 0.0
    best: float = math.inf
    closest: int = 0
    progressed: int = 0

    def descend(
        self,
        budget: int,
        vortex: Vortex | None,
        turning: dict[int, float] | None,
        patience: int,
    ) -> PlanOutcome | None:
        """Walk on from point k with the vortex turning `turning` (None: off) until O_T is
        reached, no progress is detected (`patience` steps without), `budget` steps were
        taken (MAX_STEPS), or (None) the vortex goes off; the detection starts afresh here."""
        field, points, step_m = self.field, self.points, self.step_m
        gx, gy = float(self.goal[0]), float(self.goal[1])
        k, px, py, best, closest = self.k, self.px, self.py, self.best, self.closest
        x, y = float(points[k, 0]), float(points[k, 1])
        reference, since_progress, progressed = math.hypot(x - gx, y - gy), 0, k
        revisit = 0.25 * step_m
        visited: dict[tuple[int, int], list[int]] = {_cell(x, y, revisit): [k]}
        # Bumps that can act within the next REFRESH steps, re-found every REFRESH steps.
        reach = field.bumps.reach_m + REFRESH * step_m
        candidates: list[int] = []
        outcome: PlanOutcome | None = PlanOutcome.MAX_STEPS
        for n in range(budget):
            k += 1
            if n % REFRESH == 0:
                candidates = field.bumps.nearby(x, y, reach)
            dx, dy = field.uphill_at(x, y, candidates, turning)
            norm = math.hypot(dx, dy)
            if not (norm > 1e-12 and math.isfinite(norm)):
                k -= 1  # stuck where it stands
                outcome = PlanOutcome.NO_PROGRESS
                break
            dx, dy = dx / norm, dy / norm
            sx, sy = dx, dy
            if dx * px + dy * py < 0.0:  # overshot a valley floor: slide along it
                sx, sy = dx + px, dy + py
                slide = math.hypot(sx, sy)
                sx, sy = (sx / slide, sy / slide) if slide > 1e-9 else (dx, dy)
            px, py = dx, dy
            x, y = x + step_m * sx, y + step_m * sy
            points[k] = (x, y)
            dist = math.hypot(x - gx, y - gy)
            if turning is not None and vortex is not None:
                vortex.steps += 1
                if dist > self.tolerance_m and vortex.released(x, y, dist, k):
                    outcome = None
            if dist <= self.tolerance_m:
                outcome = PlanOutcome.REACHED
                break
            if dist < best:
                best, closest = dist, k
            if outcome is None:
                break
            if dist < reference - 0.5 * step_m:
                reference, since_progress, progressed = dist, 0, k
            else:
                since_progress += 1
            if _revisits(visited, points, x, y, k, revisit) or since_progress >= patience:
                outcome = PlanOutcome.NO_PROGRESS
                break
        self.k, self.px, self.py = k, px, py
        self.best, self.closest, self.progressed = best, closest, progressed
        return outcome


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
