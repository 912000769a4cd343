"""Whether a planning step that stopped short of O_T is still a step to take (pure).

The fixed-step planner ends in "no progress" wherever the field's minimum is not O_T
itself. Two cases look alike in the outcome and differ in what they mean:

- O_T lies inside a solid's repulsive region (the cable runs close to a clip or an
  obstacle): the bump pushes the minimum of P off O_T, away from the solid, by up to the
  width of its ring, d_h − r_h − ρ_fingers (the solid grown by the fingers' reach; a
  solid taller than the palm's bottom has its core grown by the palm's reach instead and
  its region, d_h measured from that core, by as much: the ring keeps its width).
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
from shared.footprint import grow
from shared.gripper import GripperGeometry
from shared.scene import Scene

NEAR_FRACTION = 0.3
"""A path ending within this fraction of the way to O_T is near enough."""


def ring_slack_m(
    target_m: F64Array,
    scene: Scene,
    gripper: GripperGeometry,
    approach_clip: int | None = None,
    z_m: float | None = None,
) -> float:
    """The widest ring (d_h − r_h − ρ_fingers, m) of the solids whose repulsive region
    (d_h past the fingers' core, grown as the gripper's bodies meet the solid at TCP height
    `z_m`, default the target's) holds O_T (3,) horizontally, the approached clip left
    out; 0 when O_T lies in none."""
    reach = gripper.reach_m
    falloff = scene.planner.field.falloff_m
    xy = np.asarray(target_m, dtype=np.float64)[:2]
    solids = scene.solids(() if approach_clip is None else (approach_clip,))
    if not solids:
        return 0.0
    tops = np.array([s.top_m for s in solids], dtype=np.float64)
    radii = np.array([s.radius_m for s in solids], dtype=np.float64)
    z = float(np.asarray(target_m)[2]) if z_m is None else z_m
    extra = grow(tops, radii, z, gripper.stack()).extra_m
    slack = 0.0
    for s, e in zip(solids, extra, strict=True):
        d_h = falloff if s.falloff_m is None else s.falloff_m
        if float(np.linalg.norm(xy - np.asarray(s.top_m[:2]))) < d_h + e:
            slack = max(slack, d_h - s.radius_m - reach)
    return slack


def near_enough(
    target_m: F64Array,
    start_m: F64Array,
    end_m: F64Array | None,
    scene: Scene,
    gripper: GripperGeometry,
    approach_clip: int | None = None,
) -> bool:
    """Whether a path from `start_m` that ended at `end_m` (None: no path) short of O_T
    `target_m` (all (3,) m) is a usable step (module docstring)."""
    if end_m is None:
        return False
    wanted = float(np.linalg.norm(np.asarray(target_m)[:2] - np.asarray(start_m)[:2]))
    missed = float(np.linalg.norm(np.asarray(target_m)[:2] - np.asarray(end_m)[:2]))
    low = min(float(np.asarray(target_m)[2]), float(np.asarray(start_m)[2]))
    limit = max(
        NEAR_FRACTION * wanted,
        3.0 * scene.planner.field.tolerance_m,
        ring_slack_m(target_m, scene, gripper, approach_clip, low),
    )
    return missed <= limit and missed < wanted
