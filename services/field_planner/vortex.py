"""The vortex escape from a local minimum of P (method.md, "Escape from a local minimum";
docs/vortex-escape.md).

While the planner makes no progress, the repulsive gradient of every solid h that traps the
TCP gets a tangential component of the same magnitude, turning one way round the solid:

    ∇R_h  →  ∇R_h + s_h·J·∇R_h,   J = [[0, −1], [1, 0]] (a quarter turn about +z),

|J·∇R_h| = |∇R_h| and J·∇R_h ⊥ ∇R_h; s_h = ±1 is the sense (`Bumps.gradient_at`). The
other solids and A are untouched; with the vortex off P is the paper's, minima and all.

- Trapping: the solids whose push v_h = −∇R_h (the planner's direction field's share of
  R_h, descending or climbing) is non-zero at some point the walk took since it last made
  progress (the points the no-progress detection judged): those that hold the TCP back,
  and those that keep it from going round them sideways. Fixed steps bounce in and out
  of a ring, so the point of no progress itself may lie outside it.
- Walls: solids whose grown cores come within a step of each other (`groups`) leave no way
  between them for the fixed steps, so they turn as one solid: a trapping solid brings
  its whole group, with one sense.
- Sense: O_T's side of the solid, s = sign((p − c) × (O_T − p)) (z of the cross product),
  p the point of no progress and c the group's mean centre: s·J·(p − c) leans towards O_T,
  so the TCP goes round on O_T's side. A tie (O_T straight behind c) turns
  counter-clockwise seen from above (s = +1). A solid keeps its sense for the whole walk.
- Off: once progress resumes: the TCP half a step closer to O_T than it ever was before the
  trap (the planner's own progress test), and at a level P below the trap's (climbing: −P):
  below the lowest level sampled before the trap minus step·|∇P| there, which bounds how far
  that sample lies above the minimum between samples. The plain field's descent from
  there cannot fall back into that trap.
- No progress with the vortex on: the way round a group may lead away from O_T, so the
  planner tolerates, while the vortex is on, the steps to go half round the circle that
  holds the turning group's regions, π·max_h(|c_h − c| + d_h)/step (`patience`). No
  progress even so: the solids trapping the TCP there join the turning ones; when none is
  new, the escape has failed and the walk ends.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import csr_array
from scipy.sparse.csgraph import connected_components

from services.field_planner.field import PotentialField
from services.field_planner.repulsive import Bumps
from shared.arrays import F64Array, I32Array


def sense_of(offset_xy: F64Array, to_target_xy: F64Array) -> float:
    """s = sign(u × d) for u = p − c (2,) and d = O_T − p (2,); +1 on a tie."""
    cross = float(offset_xy[0] * to_target_xy[1] - offset_xy[1] * to_target_xy[0])
    return -1.0 if cross < 0.0 else 1.0


def pushes(pf: PotentialField, x_m: float, y_m: float) -> F64Array:
    """Each active bump's push v_h = −∇R_h at (x, y), (M, 2) (zero outside d_h)."""
    v = np.zeros((len(pf.bumps.heights_m), 2))
    for h in pf.bumps.nearby(x_m, y_m, pf.bumps.reach_m):
        v[h] = pf.bumps.gradient_at(x_m, y_m, [h])
    return -v


def trapping(pf: PotentialField, points_xy_m: F64Array) -> set[int]:
    """The active bumps whose push is non-zero at one of the (n, 2) points."""
    trap: set[int] = set()
    for x, y in np.asarray(points_xy_m, dtype=np.float64).reshape(-1, 2):
        v = pushes(pf, float(x), float(y))
        trap |= {int(h) for h in np.flatnonzero(np.any(v != 0.0, axis=1))}
    return trap


def groups(bumps: Bumps, step_m: float) -> I32Array:
    """A group label (M,) per bump: bumps whose cores r_c come within step_m of each other,
    |c_i − c_j| < r_i + r_j + step_m, and so on transitively, share one."""
    c = bumps.centres_xy_m
    near = np.hypot(*(c[:, None, :] - c[None, :, :]).transpose(2, 0, 1)) < (
        bumps.cores_m[:, None] + bumps.cores_m[None, :] + step_m
    )
    _, labels = connected_components(csr_array(near.astype(np.int8)), directed=False)
    return np.asarray(labels, dtype=np.int32)


def level(pf: PotentialField, xy_m: F64Array) -> F64Array:
    """What the planner lowers: P descending, −P climbing, at (..., 2) points, (...)."""
    value = pf.value(np.asarray(xy_m, dtype=np.float64))
    return np.asarray(-value if pf.ascending else value, dtype=np.float64)


@dataclass
class Vortex:
    """The escape's state along one walk: senses s_h, the solids turning now, the trap.

    `senses` maps a bump index to ±1 and is only ever added to; `turning` are the senses of
    the solids the vortex turns now (empty while off); `patience` the steps without
    progress tolerated while it is on; `steps` counts the walk's steps taken with the
    vortex on. The planner calls `engage` where it detects no progress and `released`
    after every step taken with the vortex on.
    """

    pf: PotentialField
    goal_xy_m: F64Array
    step_m: float
    senses: dict[int, float] = field(default_factory=dict)
    turning: dict[int, float] = field(default_factory=dict)
    patience: int = 0
    steps: int = 0
    since: int = 0
    trap_level_m: float = math.inf
    trap_distance_m: float = math.inf

    def engage(self, points_xy_m: F64Array, first: int, k: int, best_m: float) -> bool:
        """Turn the solids trapping the TCP at points_xy_m[k], the point of no progress;
        False when none of them is new (the escape cannot help, or has failed).

        points_xy_m (≥ k + 1, 2) are the walk's points, the last progress made at step
        `first`; best_m is the closest distance to O_T reached so far.
        """
        trap = trapping(self.pf, points_xy_m[first : k + 1])
        label = groups(self.pf.bumps, self.step_m)
        members = [h for h in range(len(label)) if label[h] in {label[t] for t in trap}]
        new = [h for h in members if h not in self.turning]
        if not new:
            return False
        p = points_xy_m[k]
        bumps = self.pf.bumps
        for g in {label[h] for h in new}:
            group = [h for h in members if label[h] == g]
            centre = bumps.centres_xy_m[group].mean(axis=0)
            s = sense_of(p - centre, self.goal_xy_m - p)
            for h in group:
                self.senses.setdefault(h, s)
            radius = np.hypot(*(bumps.centres_xy_m[group] - centre).T) + bumps.falloffs_m[group]
            half_round = math.ceil(math.pi * float(radius.max()) / self.step_m)
            self.patience = max(self.patience, half_round)
        if not self.turning:
            since = points_xy_m[self.since : k + 1]
            levels = level(self.pf, since)
            low = int(np.argmin(levels))
            slope = math.hypot(*self.pf.uphill_at(float(since[low, 0]), float(since[low, 1])))
            self.trap_level_m = float(levels[low]) - self.step_m * slope
            self.trap_distance_m = best_m
        self.turning = {**self.turning, **{h: self.senses[h] for h in new}}
        return True

    def released(self, x_m: float, y_m: float, distance_m: float, k: int) -> bool:
        """Switch off (True) once progress resumed at step k, (x, y), distance_m from O_T."""
        if distance_m >= self.trap_distance_m - 0.5 * self.step_m:
            return False
        if float(level(self.pf, np.array([x_m, y_m]))) >= self.trap_level_m:
            return False
        self.turning, self.patience, self.since = {}, 0, k
        return True
