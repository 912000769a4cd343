"""Intermediate clips taking and letting go of the hose, through run-time connect equalities.

A clip captures when a point of the hose within ±10 mm of arc of the clip's s_i lies within
4 mm of the clip point and the hose there runs within 30° of the clip axis (a clip takes
whatever stretch lies in its channel; ΔS is known to a few mm only). The held vertices are
then pulled onto the clip's straight stretch, centred on that point, over 50 ms. The clip
lets go when the hose pulls out of its slot, which opens upwards, with more than
``Clip.retention_force_n``: the +z component of the hose's force on the clip, low-pass
filtered over 20 ms. Pushing the hose down or sideways, or along the clip, never frees it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from services.sim_cell.events import CableCaptured, CableLeftClip, Event
from services.sim_cell.hose_truth import HoseTruth
from services.sim_cell.mjcf.layout import CaptureSite
from shared.arrays import F64Array
from shared.scene import Scene

CAPTURE_TOLERANCE_M = 0.004
# The model of which vertices a clip then holds (those around s_i, pulled along the clip's
# axis onto the stretch taken) stays right within about an edge (9 mm) of arc of s_i.
CAPTURE_ARC_WINDOW_M = 0.01
_CAPTURE_ARC_STEP_M = 0.0005
CAPTURE_MAX_ANGLE_RAD = math.radians(30.0)
CAPTURE_RAMP_S = 0.05
"""Captured vertices are pulled from where they are to their clip positions over this time."""
RELEASE_FILTER_S = 0.02
"""Time constant of the low-pass filter on a clip's pull before it is compared to retention."""


@dataclass
class _Capture:
    eq_ids: list[int]
    start_m: F64Array
    target_m: F64Array
    elapsed_s: float = 0.0
    pull_n: float = 0.0
    pull_vec: F64Array = field(default_factory=lambda: np.zeros(3))


class ClipCaptures:
    """The capture state of a scene's intermediate clips (``sites``)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        scene: Scene,
        sites: tuple[CaptureSite, ...],
        hose: HoseTruth,
        events: list[Event],
    ) -> None:
        self.model, self.data = model, data
        self.scene = scene
        self.sites = sites
        self.hose = hose
        self._events = events
        self._captures: dict[int, _Capture] = {}

    @property
    def holding(self) -> bool:
        """True when some intermediate clip holds the hose."""
        return bool(self._captures)

    def captured(self) -> frozenset[int]:
        """Indices of the intermediate clips holding the hose now."""
        return frozenset(self._captures)

    def held_vertices(self) -> frozenset[int]:
        """The hose vertices the capturing clips hold now."""
        return frozenset(
            v for s in self.sites if s.clip_index in self._captures for v in s.vertices
        )

    def try_capture(self, clip_index: int, time_s: float) -> bool:
        """Capture the hose in intermediate clip ``clip_index`` (0-based) if it is in the clip.

        Returns True if captured (also when it already was).
        """
        site = next((s for s in self.sites if s.clip_index == clip_index), None)
        if site is None:
            raise ValueError(
                f"clip_index {clip_index} is not an intermediate clip "
                f"(1..{len(self.scene.clips) - 2})"
            )
        if clip_index in self._captures:
            return True
        clip = self.scene.clips[clip_index]
        clip_point = np.asarray(clip.position_m)
        window = np.arange(-CAPTURE_ARC_WINDOW_M, CAPTURE_ARC_WINDOW_M + 1e-12, _CAPTURE_ARC_STEP_M)
        points = self.hose.points(site.arc_m + window)
        errors = np.linalg.norm(points - clip_point, axis=1)
        best = int(np.argmin(errors))
        error = float(errors[best])
        _, tangent = self.hose.point(site.arc_m + float(window[best]))
        axis = np.asarray(clip.axis)
        if error > CAPTURE_TOLERANCE_M or float(tangent @ axis) < math.cos(CAPTURE_MAX_ANGLE_RAD):
            return False
        centre_arc = site.arc_m + float(window[best])
        arcs = self.hose.layout.arcs_m
        eq_ids = [self.model.equality(f"cap{clip_index}_{v}").id for v in site.vertices]
        start = np.array([self.data.flexvert_xpos[v] for v in site.vertices])
        target = clip_point + np.outer(arcs[list(site.vertices)] - centre_arc, axis)
        for e, s in zip(eq_ids, start, strict=True):
            self.model.eq_data[e, 0:3] = 0.0
            self.model.eq_data[e, 3:6] = s
            self.data.eq_active[e] = 1
        self._captures[clip_index] = _Capture(eq_ids, start, target)
        self._events.append(CableCaptured(time_s, clip_index, error, centre_arc - site.arc_m))
        return True

    def ramp(self, dt_s: float) -> None:
        """Before ``dt_s`` of stepping: move the new captures' anchors on towards the clip."""
        m = self.model
        for cap in self._captures.values():
            if cap.elapsed_s >= CAPTURE_RAMP_S:
                continue
            cap.elapsed_s = min(cap.elapsed_s + dt_s, CAPTURE_RAMP_S)
            t = cap.elapsed_s / CAPTURE_RAMP_S
            for k, e in enumerate(cap.eq_ids):
                m.eq_data[e, 3:6] = cap.start_m[k] + t * (cap.target_m[k] - cap.start_m[k])

    def check_release(self, dt_s: float, time_s: float) -> None:
        """After ``dt_s`` of stepping: let go where the filtered upward pull beats retention."""
        d = self.data
        rows = np.nonzero(d.efc_type == int(mujoco.mjtConstraint.mjCNSTR_EQUALITY))[0]
        ids = d.efc_id[rows]
        alpha = dt_s / (RELEASE_FILTER_S + dt_s)
        for index in list(self._captures):
            cap = self._captures[index]
            mine = rows[np.isin(ids, cap.eq_ids)]
            force = -d.efc_force[mine].reshape(-1, 3).sum(axis=0) if len(mine) else np.zeros(3)
            cap.pull_vec = force
            outward = max(float(force[2]), 0.0)  # the clip's slot opens upwards (+z)
            if cap.elapsed_s < CAPTURE_RAMP_S:
                cap.pull_n = outward  # the filter starts after the ramp
                continue
            cap.pull_n += alpha * (outward - cap.pull_n)
            if cap.pull_n > self.scene.clips[index].retention_force_n:
                for e in cap.eq_ids:
                    d.eq_active[e] = 0
                del self._captures[index]
                self._events.append(CableLeftClip(time_s, index, cap.pull_n))

    def forces(self, end_clamps_n: F64Array) -> F64Array:
        """Force (n_clips, 3) in N that the hose exerts on each clip, in {W}.

        Capturing clips: from their connect constraints (0 when not holding). End clips:
        ``end_clamps_n`` (2, 3), the pinned stretches' reactions.
        """
        out = np.zeros((len(self.scene.clips), 3))
        out[0], out[-1] = end_clamps_n[0], end_clamps_n[-1]
        for index, cap in self._captures.items():
            out[index] = cap.pull_vec
        return out
