"""Whether a planning step that stopped short of O_T is still a step to take (pure).

The fixed-step planner ends in "no progress" wherever the field's minimum is not O_T
itself. Two cases look alike in the outcome and differ in what they mean:

- O_T lies inside a solid's repulsive region (the cable runs close to a clip or an
  obstacle): the bump pushes the minimum of P off O_T, away from the solid, by up to the
  width of its ring (d_h − r_c, r_c = r_h + w/2, the solid grown by the fingers' reach).
  The planner converges there, right beside the target: moving there is the field's way
  of going past the solid, pulling the cable away from it.
- A real trap (the planner stuck in front of two obstacles whose regions close the way):
  it ends far from O_T, and the route must stop.

So a short path is taken when it ends within `NEAR_FRACTION` of the way to O_T (or three
planner tolerances), or within the widest ring that holds O_T; and only if it got closer
to O_T than it started. The clip being approached is left out: the planner drops its
bump while O_T lies in its region (`field_planner.plan.plan_step`).
"""

from __future__ import annotations

import numpy as np

from shared.arrays import F64Array
from shared.scene import Scene

NEAR_FRACTION = 0.3
"""A path ending within this fraction of the way to O_T is near enough."""


def ring_slack_m(target_m: F64Array, scene: Scene, approach_clip: int | None = None) -> float:
    """The widest ring (d_h − r_h − w/2, m) of the solids whose repulsive region holds O_T
    (3,) horizontally, the approached clip left out; 0 when O_T lies in none."""
    reach = scene.planner.gripper.reach_m
    falloff = scene.planner.field.falloff_m
    slack = 0.0
    xy = np.asarray(target_m, dtype=np.float64)[:2]
    for s in scene.solids(() if approach_clip is None else (approach_clip,)):
        d_h = falloff if s.falloff_m is None else s.falloff_m
        if float(np.linalg.norm(xy - np.asarray(s.top_m[:2]))) < d_h:
            slack = max(slack, d_h - s.radius_m - reach)
    return slack


def near_enough(
    target_m: F64Array,
    start_m: F64Array,
    end_m: F64Array | None,
    scene: Scene,
    approach_clip: int | None = None,
) -> bool:
    """Whether a path from `start_m` that ended at `end_m` (None: no path) short of O_T
    `target_m` (all (3,) m) is a usable step (module docstring)."""
    if end_m is None:
        return False
    wanted = float(np.linalg.norm(np.asarray(target_m)[:2] - np.asarray(start_m)[:2]))
    missed = float(np.linalg.norm(np.asarray(target_m)[:2] - np.asarray(end_m)[:2]))
    limit = max(
        NEAR_FRACTION * wanted,
        3.0 * scene.planner.field.tolerance_m,
        ring_slack_m(target_m, scene, approach_clip),
    )
    return missed <= limit and missed < wanted
