"""Offline checks of the experiment scenes: the baseline's path and the field's steps.

Pure code only (the shape estimator and the field planner, no bus, no simulation):
- `baseline_gap_m`: the local-only baseline (ref. [3]) follows the cable by touch, so its
  TCP path is the cable's rest shape S_F from where it grasps (`START_ARC_M` past clip 1)
  to where it grasps to clip (`grasp_before_m` before the next clip's arc length); the
  smallest gripper-to-solid gap along it (negative: a body inside a clip or an obstacle);
- `field_walk`: the field strategy's steps as the routing supervisor takes them, with the
  cable aligned between the fingers (α = q = γ = 0): Δχ from equation (2) capped by the arc
  left, S_F with the gripper holding the cable, one `plan_step`, the TCP moved to the end of
  the planned path (then realigned to the cable's height and direction there, as touch
  does) and ΔS grown by its chord, until the grasp point is within the final slide
  (`FINAL_SLIDE_M`, which the supervisor slides without the field) or the planner is
  stuck far from O_T (the supervisor's `near_enough` rule otherwise moves on).
The numbers mirror the routing supervisor's defaults (`START_ARC_M`, `grasp_before_m`,
`FINAL_SLIDE_M`; the supervisor's own `near_target.near_enough`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from services.field_planner.clearance import min_gap_m
from services.field_planner.plan import (
    PlanOutcome,
    PlanResult,
    approach_split,
    obstructions_of,
    plan_step,
)
from services.routing_supervisor.clipping import grasp_before_m
from services.routing_supervisor.near_target import near_enough
from services.shape_estimator.estimate import TcpHold, estimate_shape
from shared.arrays import F64Array
from shared.curve import CableCurve
from shared.gripper import GripperGeometry
from shared.params import FieldParams
from shared.scene import Scene

GRIPPER = GripperGeometry()
"""The simulated cell's gripper, which the experiment scenes are routed with."""
START_ARC_M = 0.06
FINAL_SLIDE_M = 0.02


def rest_curve(scene: Scene, clipped: list[int]) -> CableCurve:
    """S_F of the cable held by the `clipped` clips (0-based) alone."""
    return CableCurve(estimate_shape(scene, clipped, None, scene.planner.shape).nodes_m)


def baseline_path_m(scene: Scene, clipped: list[int], last: int) -> F64Array:
    """(k, 3) TCP points of the baseline from past clip `last` to where it would clip."""
    curve = rest_curve(scene, clipped)
    a0 = curve.closest_arc(np.asarray(scene.clips[last].position_m))
    arc = scene.clips[last].arc_to_next_m or 0.0
    before = grasp_before_m(scene.clips[last + 1], GRIPPER)
    arcs = np.linspace(a0 + START_ARC_M, a0 + arc - before, 200)
    return np.asarray(curve.point(arcs), dtype=np.float64)


def baseline_gap_m(scene: Scene, clipped: list[int] | None = None, last: int = 0) -> float:
    """Smallest finger-to-solid gap along the baseline's path (negative: collision)."""
    held = clipped if clipped is not None else [0, len(scene.clips) - 1]
    return min_gap_m(baseline_path_m(scene, held, last), obstructions_of(scene), GRIPPER.stack())


@dataclass(frozen=True)
class Walk:
    """How the field strategy's steps ended: "clip", "stuck" or "budget"."""

    end: str
    tcp_m: F64Array  # (k, 3) the TCP after every step, from the grasp
    clearance_m: float  # the smallest gap along every planned path
    results: tuple[PlanResult, ...]


def _pose(point_m: F64Array, tangent: F64Array) -> F64Array:
    x = np.array([tangent[0], tangent[1], 0.0])
    x /= np.linalg.norm(x)
    yaw = float(np.arctan2(x[1], x[0]))
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


def _consistent(scene: Scene, tcp_m: F64Array, sbar_m: float) -> float:
    """ΔS kept where the cable can be: |p_E − c_1| ≤ s̄ ≤ s_1 + s_2 − |p_E − c_3| (±1 mm)."""
    first, last = np.asarray(scene.clips[0].position_m), np.asarray(scene.clips[-1].position_m)
    span = sum(c.arc_to_next_m or 0.0 for c in scene.clips)
    lower = float(np.linalg.norm(tcp_m - first)) + 0.001
    upper = span - float(np.linalg.norm(tcp_m - last)) - 0.001
    return 0.5 * (lower + upper) if lower > upper else float(np.clip(sbar_m, lower, upper))


def field_walk(scene: Scene, field: FieldParams, max_steps: int = 30) -> Walk:
    """The field strategy's sliding steps from the grasp past clip 1 to clip 2."""
    n = len(scene.clips)
    clipped = [0, n - 1]
    curve = rest_curve(scene, clipped)
    a0 = curve.closest_arc(np.asarray(scene.clips[0].position_m))
    p = np.asarray(curve.point(a0 + START_ARC_M), dtype=np.float64)
    q = _pose(p, curve.tangent(a0 + START_ARC_M))
    sbar = START_ARC_M
    before = grasp_before_m(scene.clips[1], GRIPPER)
    target = (scene.clips[0].arc_to_next_m or 0.0) - before
    la = scene.planner.lookahead
    obs, approached = approach_split(scene, 1)
    swept = scene.model_copy(update={"planner": scene.planner.model_copy(update={"field": field})})
    tcp = [p]
    results: list[PlanResult] = []
    clearance = np.inf
    for _ in range(max_steps):
        remaining = target - sbar
        if remaining <= FINAL_SLIDE_M:
            return Walk("clip", np.array(tcp), clearance, tuple(results))
        w_c = la.w_c_near_m if remaining < la.near_clip_m else la.w_c_m
        delta_chi = max(min(la.max_m, remaining, w_c * 1e9), la.min_m)  # aligned: Δχ capped
        hold = TcpHold(p, q, sbar)
        shape = estimate_shape(scene, clipped, hold, scene.planner.shape)
        r = plan_step(
            p,
            q,
            delta_chi,
            CableCurve(shape.nodes_m),
            obs,
            field,
            GRIPPER,
            approached=approached,
        )
        results.append(r)
        clearance = min(clearance, r.clearance_m)
        end_m = r.goal_positions_m[-1] if len(r.goal_positions_m) else None
        if r.outcome is not PlanOutcome.REACHED and not near_enough(
            r.target_m, p, end_m, swept, GRIPPER, 1
        ):
            return Walk("stuck", np.array(tcp), clearance, tuple(results))
        end = r.goal_positions_m[-1]
        sbar = _consistent(scene, end, sbar + float(np.linalg.norm(end - p)))
        # touch realigns the fingers: height (q) and heading (α, γ) from the cable
        shape = estimate_shape(scene, clipped, TcpHold(end, q, sbar), scene.planner.shape)
        moved = CableCurve(shape.nodes_m)
        arc = moved.closest_arc(end)
        p = np.array([end[0], end[1], float(moved.point(arc)[2])])
        q = _pose(p, moved.tangent(arc))
        tcp.append(p)
    return Walk("budget", np.array(tcp), clearance, tuple(results))


def field_half_width_m(scene: Scene) -> float:
    """The fingers' reach of the simulated cell's gripper (the scenes' cell)."""
    return GRIPPER.reach_m


__all__ = ["Walk", "baseline_gap_m", "baseline_path_m", "field_walk", "rest_curve"]
