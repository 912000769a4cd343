"""Clips of the simulated cell built away from the scene's positions: a misplaced clip.

``SIM_CELL_CLIP_OFFSETS_M`` maps a clip's 0-based index to an offset (3,) m in {W}. The
simulated cell builds that clip (its solid, its capture point, where it then holds the hose)
at the scene's position plus the offset; every other service keeps the scene's position.
Only intermediate clips move (the end clips hold the hose's ends from the start), each by at
most `MAX_OFFSET_M`: a misplaced clip, not one in another place (docs/faults.md).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from shared.errors import ConfigError, SceneError
from shared.scene import Scene, parse_scene

SETTING = "SIM_CELL_CLIP_OFFSETS_M"
MAX_OFFSET_M = 0.05
"""The longest offset: past the 3 cm the recovery tests sweep to; a clip moved farther than
a few of its radii is in another place, which is a different scene, not a fault."""


def offset_clips(scene: Scene, offsets_m: Mapping[int, Sequence[float]]) -> Scene:
    """The scene with clip i at ``position_m + offsets_m[i]`` (m); ConfigError naming the clip
    for an end clip, an index outside the scene, a non-finite or too long offset, or a scene
    the offsets make impossible."""
    if not offsets_m:
        return scene
    last = len(scene.clips) - 1
    clips = [c.model_dump() for c in scene.clips]
    for index, offset in sorted(offsets_m.items()):
        name = f"{SETTING}[{index}]"
        if not 0 < index < last:
            raise ConfigError(
                f"{name}: clip {index} is not an intermediate clip of the scene (0-based, "
                f"1..{last - 1}: the end clips hold the hose's ends)"
            )
        if len(offset) != 3 or not all(math.isfinite(x) for x in offset):
            raise ConfigError(f"{name}: the offset must be 3 finite numbers (m), got {offset}")
        size = math.hypot(*offset)
        if size > MAX_OFFSET_M:
            raise ConfigError(
                f"{name}: the offset is {size * 1000:.1f} mm long, more than the "
                f"{MAX_OFFSET_M * 1000:.0f} mm a clip may be misplaced by"
            )
        clips[index]["position_m"] = tuple(
            p + d for p, d in zip(scene.clips[index].position_m, offset, strict=True)
        )
    try:
        return parse_scene({**scene.model_dump(), "clips": clips})
    except SceneError as exc:
        problems = str(exc).split("\n", 1)[-1].replace("\n", "; ")
        raise ConfigError(f"{SETTING} makes the scene impossible: {problems}") from None
