"""The consistency checks of a scene: every message names its field (`clips[2]...`).

A cable longer than `MAX_CABLE_LENGTH_M` or a clip farther than `MAX_CLIP_DISTANCE_M` from
the world origin means the file was written in millimetres; then that is the only problem
reported.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from shared.scene.model import Scene

# Limits of a scene in metres, a robot cell's size (the paper's 0.73 m hose is 730 in mm).
MAX_CABLE_LENGTH_M = 10.0
MAX_CLIP_DISTANCE_M = 5.0
MILLIMETRES_HINT = "the lengths look like millimetres (SI metres expected)"


def _millimetre_problems(scene: Scene) -> list[str]:
    """The cable or clips too far out for a robot cell, as one problem saying why (mm)."""
    found: list[str] = []
    if scene.cable.length_m > MAX_CABLE_LENGTH_M:
        found.append(f"cable.length_m {scene.cable.length_m:g} m > {MAX_CABLE_LENGTH_M:g} m")
    for i, clip in enumerate(scene.clips):
        distance = math.hypot(*clip.position_m)
        if distance > MAX_CLIP_DISTANCE_M:
            found.append(
                f"clips[{i}].position_m {distance:.4g} m from the origin"
                f" > {MAX_CLIP_DISTANCE_M:g} m"
            )
    return [f"{MILLIMETRES_HINT}: {', '.join(found)}"] if found else []


def scene_problems(scene: Scene) -> list[str]:
    """Every inconsistency of `scene`, one message each (empty: consistent)."""
    millimetres = _millimetre_problems(scene)
    if millimetres:  # every other check would only repeat the wrong unit
        return millimetres
    problems: list[str] = []
    last = len(scene.clips) - 1
    for i, clip in enumerate(scene.clips):
        if i < last and clip.arc_to_next_m is None:
            problems.append(f"clips[{i}].arc_to_next_m: required on every clip but the last")
        if i == last and clip.arc_to_next_m is not None:
            problems.append(f"clips[{i}].arc_to_next_m: must be absent on the last clip")
        if i < last and clip.arc_to_next_m is not None:
            nxt = scene.clips[i + 1]
            gap = math.dist(clip.position_m, nxt.position_m)
            if clip.arc_to_next_m < gap:
                problems.append(
                    f"clips[{i}].arc_to_next_m: {clip.arc_to_next_m:.4f} m is shorter than the "
                    f"{gap:.4f} m between clips {i + 1} and {i + 2}"
                )
        for k, obstacle in enumerate(scene.obstacles):
            dxy = math.dist(clip.position_m[:2], obstacle.top_m[:2])
            top = obstacle.top_m[2] + obstacle.radius_m
            if dxy < obstacle.radius_m and clip.position_m[2] <= top:
                problems.append(
                    f"clips[{i}].position_m: inside obstacles[{k}] "
                    f"({dxy:.4f} m from its axis, radius {obstacle.radius_m:.4f} m)"
                )
    if not problems:
        used = scene.clip_arcs_m()[-1]
        if used > scene.cable.length_m:
            problems.append(
                f"cable.length_m: {scene.cable.length_m:.4f} m is shorter than the "
                f"{used:.4f} m that first_clip_arc_m and the clips' arc_to_next_m need"
            )
    return problems + _falloff_problems(scene)


def _falloff_problems(scene: Scene) -> list[str]:
    """Every repulsive region must reach past its solid."""
    problems: list[str] = []
    falloff = scene.planner.field.falloff_m
    for i, c in enumerate(scene.clips):
        if falloff <= c.radius_m:
            problems.append(
                f"planner.field.falloff_m: {falloff} m must exceed clips[{i}].radius_m "
                f"({c.radius_m} m)"
            )
    for i, o in enumerate(scene.obstacles):
        d_h = scene.obstacle_falloff_m(i)
        if d_h <= o.radius_m:
            own = o.falloff_m is not None
            where = f"obstacles[{i}].falloff_m" if own else "planner.field.falloff_m"
            problems.append(
                f"{where}: {d_h} m must exceed obstacles[{i}].radius_m ({o.radius_m} m)"
            )
    return problems
