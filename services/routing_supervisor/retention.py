"""Whether the estimated rest shape would pull the cable out of a clip (pure).

Only the upward (+z) part of the cable's pull on a clip counts against its retention force:
the clips of this cell are filled from above and release upwards; along the axis the cable
slides in the channel and across it the jaws hold it (docs/routing-supervisor.md, retention).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from shared.arrays import F64Array
from shared.scene import Scene


@dataclass(frozen=True)
class PullOut:
    """An intermediate clip the cable would be pulled out of, and with what upward pull."""

    clip_index: int  # 0-based
    pull_n: float
    retention_n: float


def pulled_out(scene: Scene, clipped: Sequence[int], clip_forces_n: F64Array) -> PullOut | None:
    """The first intermediate clip whose upward pull exceeds its retention force, if any.

    `clip_forces_n` (k, 3) N are the forces the `clipped` clips (0-based) exert on the
    cable, world frame; the cable pulls each clip with the opposite force. Clips 1 and N
    hold the cable's ends and are not checked.
    """
    forces = np.asarray(clip_forces_n, dtype=np.float64).reshape(-1, 3)
    if len(forces) != len(clipped):
        raise ValueError(f"{len(forces)} clip forces for {len(clipped)} clipped clips")
    last = len(scene.clips) - 1
    for clip_index, force in zip(clipped, forces, strict=True):
        pull = float(-force[2])  # the cable's pull on the clip, upwards
        limit = scene.clips[clip_index].retention_force_n
        if 0 < clip_index < last and pull > limit:
            return PullOut(clip_index, pull, limit)
    return None
