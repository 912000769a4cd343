"""Is a scene feasible as a board? Clips apart, solids apart, no solid on the cable.

Pure. Each check returns a `Problem` (a typed `Reason` and a sentence naming the clip or
obstacle, 1-based) or None:

- `clips_overlap`: two clips' enclosing cylinders (radius r_i) overlap seen from above;
- `obstacles_overlap`: an obstacle's cylinder overlaps a clip's or another obstacle's;
- `solid_on_cable`: the hose (its centreline grown by its outer radius) runs into a solid
  at some stage of the route (`scene_shapes`). A clip holding the cable at that stage has
  it inside its solid around the clip point: the stretch from the clip point out to where
  S_F first leaves the solid, either way, is the clip's own; S_F entering it anywhere else
  is a crossing. A clip not holding it, and every obstacle, must stay off the whole cable,
  and the hose off the board it lies over (the plane z = `floor_z_m`);
- `obstacle_gaps_m`: each obstacle's smallest surface gap to S_F's centreline over some
  stages (the generator asks for the rest and routed shapes).
"""

from __future__ import annotations

import enum
import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from services.commands.scene_shapes import Stage, surface_gaps_m
from shared.arrays import F64Array
from shared.scene import Clip, Obstacle, Scene, Solid


class Reason(enum.Enum):
    """Why a candidate scene was rejected (the generator's histogram counts these)."""

    CLIPS_OVERLAP = "clips_overlap"
    OUTSIDE_WORKSPACE = "outside_workspace"
    NO_SHAPE = "no_shape_estimate"
    CLIP_ON_CABLE = "clip_on_cable"
    OBSTACLES_OVERLAP = "obstacles_overlap"
    OBSTACLE_ON_CABLE = "obstacle_on_cable"
    CABLE_ON_BOARD = "cable_on_board"
    OBSTACLE_TOO_CLOSE = "obstacle_too_close"
    OBSTACLE_TOO_FAR = "obstacle_too_far"


@dataclass(frozen=True)
class Problem:
    """A rejected candidate: the reason and a sentence for people."""

    reason: Reason
    detail: str


def _xy(p: tuple[float, float, float]) -> F64Array:
    return np.array(p[:2], dtype=np.float64)


def clips_overlap(scene: Scene) -> Problem | None:
    """The first pair of clips whose enclosing cylinders overlap seen from above."""
    for (i, a), (j, b) in itertools.combinations(enumerate(scene.clips), 2):
        gap = float(np.linalg.norm(_xy(a.position_m) - _xy(b.position_m)))
        if gap < a.radius_m + b.radius_m:
            return Problem(
                Reason.CLIPS_OVERLAP,
                f"clips {i + 1} and {j + 1} overlap: {gap:.4f} m apart, radii "
                f"{a.radius_m:.4f} and {b.radius_m:.4f} m",
            )
    return None


def obstacles_overlap(clips: Sequence[Clip], obstacles: Sequence[Obstacle]) -> Problem | None:
    """The first obstacle whose cylinder overlaps a clip's or an earlier obstacle's."""
    others = [(f"clip {i + 1}", c.position_m, c.radius_m) for i, c in enumerate(clips)]
    for k, o in enumerate(obstacles):
        for name, top, radius in others:
            gap = float(np.linalg.norm(_xy(o.top_m) - _xy(top)))
            if gap < o.radius_m + radius:
                return Problem(
                    Reason.OBSTACLES_OVERLAP,
                    f"obstacle {k + 1} overlaps {name}: axes {gap:.4f} m apart, radii "
                    f"{o.radius_m:.4f} and {radius:.4f} m",
                )
        others.append((f"obstacle {k + 1}", o.top_m, o.radius_m))
    return None


def _own_stretch(inside: np.typing.NDArray[np.bool_], at: int) -> tuple[int, int]:
    """[lo, hi) of the run of True samples around index `at` (empty if `at` is outside)."""
    if not inside[at]:
        return at, at
    outside = np.flatnonzero(~inside)
    before = outside[outside < at]
    after = outside[outside > at]
    lo = int(before[-1]) + 1 if len(before) else 0
    hi = int(after[0]) if len(after) else len(inside)
    return lo, hi


def solid_on_cable(
    scene: Scene, stages: Sequence[Stage], stage_names: Sequence[str], floor_z_m: float
) -> Problem | None:
    """The first solid the hose runs into at any of `stages` (named for the message), the
    board below it (at height `floor_z_m`) last."""
    radius = 0.5 * scene.cable.outer_diameter_m
    clips = tuple(Solid(c.position_m, c.radius_m) for c in scene.clips)
    obstacles = tuple(Solid(o.top_m, o.radius_m) for o in scene.obstacles)
    for stage, stage_name in zip(stages, stage_names, strict=True):
        arcs = stage.sample_arcs_m()
        points = stage.curve.point(arcs)
        inside = surface_gaps_m(points, clips) < radius
        for i in range(len(clips)):
            hit = inside[:, i].copy()
            if i in stage.holding:
                at = int(np.argmin(np.abs(arcs - stage.clip_arcs_m[i])))
                lo, hi = _own_stretch(hit, at)
                hit[lo:hi] = False
            if hit.any():
                s = float(arcs[int(np.flatnonzero(hit)[0])])
                return Problem(
                    Reason.CLIP_ON_CABLE,
                    f"the {stage_name} runs into clip {i + 1} at arc {s:.4f} m",
                )
        gaps = surface_gaps_m(points, obstacles)
        for k in range(len(obstacles)):
            j = int(np.argmin(gaps[:, k]))
            if gaps[j, k] < radius:
                return Problem(
                    Reason.OBSTACLE_ON_CABLE,
                    f"the {stage_name} runs into obstacle {k + 1} at arc {arcs[j]:.4f} m "
                    f"(centreline {gaps[j, k]:.4f} m from its surface)",
                )
        low = int(np.argmin(points[:, 2]))
        if points[low, 2] - floor_z_m < radius:
            return Problem(
                Reason.CABLE_ON_BOARD,
                f"the {stage_name} sags onto the board at arc {arcs[low]:.4f} m "
                f"(centreline {points[low, 2] - floor_z_m:.4f} m above it)",
            )
    return None


def obstacle_gaps_m(scene: Scene, stages: Sequence[Stage]) -> F64Array:
    """Each obstacle's smallest surface gap (m) to S_F's centreline over `stages`, (K,)."""
    obstacles = tuple(Solid(o.top_m, o.radius_m) for o in scene.obstacles)
    gaps = np.full(len(obstacles), np.inf)
    for stage in stages:
        gaps = np.minimum(gaps, surface_gaps_m(stage.samples(), obstacles).min(axis=0))
    return gaps
