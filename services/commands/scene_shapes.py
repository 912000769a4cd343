"""The cable's shape at every stage of a route, and how far it stays from each solid.

Pure (numpy and the shape estimator's pure `estimate_shape`). Stage j (0-based, j = 0 …
N − 2) is the rest shape S_F with clips 1 … j + 1 and clip N holding the cable and no
gripper: stage 0 is the rest shape (only the ends held), stage N − 2 the routed shape
(every clip holding). The TCP slides to clip j + 2 along stage j.

A solid (a clip's or an obstacle's: a vertical cylinder of radius r up to z_p, capped by a
hemisphere) is the set of points within r of the half-line {(x_p, y_p, t): t ≤ z_p}, so a
point q stands g(q) = sqrt(ρ² + max(z_q − z_p, 0)²) − r from its surface, ρ the horizontal
distance to the axis (negative inside).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from services.shape_estimator.estimate import estimate_shape
from shared.arrays import F64Array
from shared.curve import CableCurve
from shared.scene import Scene, Solid

SAMPLE_STEP_M = 0.002
"""Arc spacing at which a stage's curve is sampled for the checks (m)."""


@dataclass(frozen=True)
class Stage:
    """One stage's shape: the clips holding (0-based), S_F, and each clip's arc on S_F."""

    holding: tuple[int, ...]
    curve: CableCurve
    clip_arcs_m: tuple[float, ...]

    def samples(self, from_arc_m: float = 0.0, to_arc_m: float | None = None) -> F64Array:
        """Points (k, 3) of S_F every SAMPLE_STEP_M of arc from `from_arc_m` to `to_arc_m`
        (default: the whole cable), both ends included."""
        end = self.curve.length_m if to_arc_m is None else to_arc_m
        count = max(int(np.ceil((end - from_arc_m) / SAMPLE_STEP_M)), 1) + 1
        return self.curve.point(np.linspace(from_arc_m, end, count))

    def sample_arcs_m(self) -> F64Array:
        """The arcs (k,) of `samples()` over the whole cable."""
        count = max(int(np.ceil(self.curve.length_m / SAMPLE_STEP_M)), 1) + 1
        return np.linspace(0.0, self.curve.length_m, count)


def stage_shapes(scene: Scene) -> tuple[Stage, ...]:
    """The N − 1 stages of `scene` (N clips); ShapeRequestError when a solve fails.

    A clip's arc on S_F is where S_F passes closest to its point when it holds the cable,
    else the previous clip's arc plus the scene's s_i (the cable's arc between them).
    """
    n = len(scene.clips)
    arcs = scene.clip_arcs_m()
    stages = []
    for j in range(n - 1):
        holding = (*range(j + 1), n - 1)
        estimate = estimate_shape(scene, holding, None, scene.planner.shape)
        curve = estimate.curve
        on_curve: list[float] = []
        for i, clip in enumerate(scene.clips):
            if i in holding:
                on_curve.append(curve.closest_arc(np.asarray(clip.position_m)))
            else:
                on_curve.append(on_curve[-1] + arcs[i] - arcs[i - 1])
        stages.append(Stage(holding=holding, curve=curve, clip_arcs_m=tuple(on_curve)))
    return tuple(stages)


def surface_gaps_m(points_m: F64Array, solids: tuple[Solid, ...]) -> F64Array:
    """g (k, M) in m from each of k points (k, 3) to each solid's surface (negative inside)."""
    pts = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    if not solids:
        return np.zeros((len(pts), 0))
    tops = np.array([s.top_m for s in solids], dtype=np.float64)
    radii = np.array([s.radius_m for s in solids], dtype=np.float64)
    rho = np.linalg.norm(pts[:, None, :2] - tops[None, :, :2], axis=2)
    above = np.clip(pts[:, None, 2] - tops[None, :, 2], 0.0, None)
    gaps: F64Array = np.hypot(rho, above) - radii[None, :]
    return gaps
