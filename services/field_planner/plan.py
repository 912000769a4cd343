"""One planning step of paper Section V: from the TCP pose to a smooth, collision-free path.

`plan_step` chains the pieces: O_L, O_G and O_T (`target`; O_T moved out of any solid's
grown core, `target.out_of_cores`), the field P with the μ rule,
rules A/B/C, reshaping and mirroring (`field`), the fixed-step gradient planner
(`planner`), the path's heights (`PotentialField.path_height`), the cubic fit and the goal
poses with the Slerp from Q_E to Q_G (`path`).

The whole gripper (pads and fingers at the sliding opening, palm, housing, wrist:
`shared.gripper.GripperGeometry.stack`) grows every solid in the field by the reach of the
bodies that meet it (`field.py`), and every body's gap to every solid sets the clearance
reported with the result (`clearance.py`); a TCP that starts inside a grown solid (right
after clipping, say) is pushed out of it, and the clearance is then negative at the start
of the path. Where the cable runs closer to a tall solid than the palm reaches, O_T moves
out of the palm's core and the TCP pushes the cable aside (docs/gripper-in-the-field.md).
The footprints hold for the gripper leaning as far as it may during the step
(`lean_of_step`, `shared.footprint.Lean`): pitched by the largest of the TCP's pitch, Q_G's
and the cable's along S_F from the TCP to O_G (the fingers keep x_E along the cable), and
rolled by the TCP's or Q_G's roll.

Which planner points are fitted: when O_T is reached, the points from p_E with the last one
moved onto O_T (it is within the tolerance), so the path ends at the target; otherwise the
points up to the one closest to O_T (an oscillation around a local minimum is not a path).

With `escape` the planner turns the vortex on round the solids that trap it (`vortex.py`).
The escaped plan is kept only when it reaches O_T and every body keeps clear of every solid
along the fitted path (`clearance.keeps_clear`, from the gaps at p_E); otherwise the result
is the plan without escape (its outcome not "reached"), with the vortex's steps counted.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from services.field_planner.clearance import gaps_m, keeps_clear, min_gap_m
from services.field_planner.field import PotentialField, build_field
from services.field_planner.path import FittedPath, fit_path, goal_orientation, goal_poses
from services.field_planner.planner import PlanOutcome, Walk, default_patience, walk
from services.field_planner.repulsive import Obstruction
from services.field_planner.target import find_target, out_of_cores
from shared import rotations
from shared.arrays import F64Array
from shared.curve import CableCurve
from shared.footprint import BodyStack, Lean
from shared.gripper import GripperGeometry
from shared.params import FieldParams
from shared.scene import Clip, Scene

__all__ = [
    "Obstruction",
    "PlanOutcome",
    "PlanResult",
    "approach_split",
    "obstructions_of",
    "plan_step",
]


_CORE_MARGIN_M = 0.001


@dataclass(frozen=True)
class PlanResult:
    """The outcome of one planning step; points in m (world frame), quaternions (w, x, y, z).

    steps_m (k, 3): the planner's raw points from p_E (z from `path_height`);
    path_m (m, 3): the fitted path, about 1 mm apart; goal_positions_m (g, 3) and
    goal_orientations_wxyz (g, 4): the intermediate goal poses, the last at the path's end;
    target_m: O_T out of the grown cores and after the μ rule; local_point_m: O_L;
    global_point_m: O_G (None without a global shape); stuck_at_m: where no progress was
    detected (None otherwise);
    global_at_curve_end: S_F ended before Δχ, O_G is its end; path_fit: "cubic",
    "piecewise-cubic", "spline" or "point" (see `path.fit_path`), or "points" (the planner's
    own points, when the fit cut into a grown solid they kept out of); clearance_m: the smallest
    gap between the fingers and any solid along the fitted path (negative would mean a
    collision; +∞ with nothing in reach); escape_steps: the planner's steps with the vortex
    on (0 without escape or when none was needed): with outcome "reached" the path went
    round a trap through them, otherwise the escape failed and the plan is the one without.
    """

    outcome: PlanOutcome
    steps_m: F64Array
    path_m: F64Array
    goal_positions_m: F64Array
    goal_orientations_wxyz: F64Array
    target_m: F64Array
    local_point_m: F64Array
    global_point_m: F64Array | None
    stuck_at_m: F64Array | None
    ascending: bool
    n_steps: int
    global_at_curve_end: bool
    path_fit: str
    clearance_m: float
    field: PotentialField = field(repr=False, compare=False)
    escape_steps: int = 0


def obstructions_of(scene: Scene, passive_clips: Sequence[int] = ()) -> tuple[Obstruction, ...]:
    """Every clip (top = clip point, radius r_i) and obstacle (top p_k, radius r_k) of a scene,
    but the clips listed in `passive_clips` (0-based): `Scene.solids` as `Obstruction`s."""
    return tuple(
        Obstruction(np.array(s.top_m), s.radius_m, s.falloff_m) for s in scene.solids(passive_clips)
    )


def approach_split(
    scene: Scene, approach_clip: int | None
) -> tuple[tuple[Obstruction, ...], tuple[Obstruction, ...]]:
    """(every other obstruction, the approached clip's) for `plan_step`'s `obstructions` and
    `approached`; ValueError if `approach_clip` is not a clip of the scene."""
    if approach_clip is None:
        return obstructions_of(scene), ()
    others = obstructions_of(scene, (approach_clip,))
    return others, (_of_clip(scene.clips[approach_clip]),)


def _of_clip(clip: Clip) -> Obstruction:
    return Obstruction(np.array(clip.position_m), clip.radius_m)


_PITCH_SAMPLES = 16


def lean_of_step(
    axes: F64Array,
    q_g: F64Array,
    curve: CableCurve | None,
    tcp_arc_m: float | None,
    global_arc_m: float | None,
) -> Lean:
    """The largest lean of the approach axis during the step (`shared.footprint.Lean`):
    z_E's horizontal components along and across x_E's horizontal direction, for the TCP
    now (axes (3, 3), columns x, y, z) and at Q_G, and along it the cable's pitch |t_z| on
    S_F from the TCP to O_G (the fingers keep x_E along the cable)."""
    along = across = 0.0
    for frame in (axes, rotations.matrix(q_g)):
        x = frame[:2, 0]
        norm = float(np.hypot(x[0], x[1]))
        x_dir = x / norm if norm > 1e-6 else np.array([1.0, 0.0])
        z = frame[:2, 2]
        along = max(along, abs(float(z @ x_dir)))
        across = max(across, abs(float(z[1] * x_dir[0] - z[0] * x_dir[1])))
    if curve is not None and tcp_arc_m is not None and global_arc_m is not None:
        lo, hi = sorted((tcp_arc_m, global_arc_m))
        t = np.asarray(curve.tangent(np.linspace(lo, hi, _PITCH_SAMPLES)), dtype=np.float64)
        t = t.reshape(-1, 3)
        along = max(along, float((np.abs(t[:, 2]) / np.linalg.norm(t, axis=1)).max()))
    scale = min(1.0, (1.0 - 1e-9) / max(float(np.hypot(along, across)), 1e-300))
    return Lean(along * scale, across * scale)


def plan_step(
    tcp_position_m: F64Array,
    tcp_orientation_wxyz: F64Array,
    lookahead_m: float,
    curve: CableCurve | None,
    obstructions: Sequence[Obstruction],
    params: FieldParams,
    gripper: GripperGeometry,
    tcp_arc_m: float | None = None,
    approached: Sequence[Obstruction] = (),
    escape: bool = False,
) -> PlanResult:
    """Plan one step of Δχ = lookahead_m from the TCP pose through the field P.

    tcp_position_m (3,) m, tcp_orientation_wxyz (4,) (normalised here); curve is S_F or
    None (then O_T = O_L and Q_G = Q_E); tcp_arc_m is the TCP's arc length on S_F
    (default: the closest point of the curve). `approached` are solids the gripper slides
    towards to clip the cable into (the next clip): they repel like `obstructions` only
    while O_T lies outside their repulsive region (horizontally farther than d_h). The
    grasp point before a clip lies inside that region, short of the clip's body, and the
    region's ring is a local minimum the planner stops in, short of it (Configuration I
    with d_h ≥ 7 cm). `escape` turns the vortex on where the planner makes no progress
    (module docstring). Raises ValueError for non-finite input, a zero quaternion, Δχ ≤ 0, or
    a falloff d_h not larger than an obstruction's r plus the fingers' reach.
    """
    p_e = np.asarray(tcp_position_m, dtype=np.float64)
    q_e = np.asarray(tcp_orientation_wxyz, dtype=np.float64)
    if p_e.shape != (3,) or not np.all(np.isfinite(p_e)):
        raise ValueError(f"tcp_position_m must be a finite (3,) vector, got {tcp_position_m!r}")
    if q_e.shape != (4,) or not np.all(np.isfinite(q_e)) or np.linalg.norm(q_e) < 1e-9:
        raise ValueError(f"tcp_orientation_wxyz must be a finite non-zero (4,), got {q_e!r}")
    q_e = q_e / np.linalg.norm(q_e)
    axes = rotations.matrix(q_e)
    x_e, y_e, z_e = axes[:, 0], axes[:, 1], axes[:, 2]
    if curve is not None and tcp_arc_m is None:
        tcp_arc_m = curve.closest_arc(p_e)
    target = find_target(
        p_e, x_e, lookahead_m, curve, tcp_arc_m or 0.0, params.w_local, params.w_global
    )
    o_t_xy = target.target_m[:2]
    obstructions = [*obstructions] + [
        a
        for a in approached
        if np.linalg.norm(o_t_xy - a.top_m[:2]) > a.falloff_or(params.falloff_m)
    ]
    if curve is not None and target.global_arc_m is not None:
        q_g = goal_orientation(curve.tangent(target.global_arc_m), y_e, z_e)
    else:
        q_g = q_e
    bodies = gripper.stack()
    lean = lean_of_step(axes, q_g, curve, tcp_arc_m, target.global_arc_m)
    # The field's cores are 1 mm wider than the clearance the result must keep: the fixed
    # 4 mm steps can graze a core's edge by a fraction of a millimetre.
    grown = bodies.widened(_CORE_MARGIN_M)
    reachable = out_of_cores(target.target_m, p_e, obstructions, grown, lean)
    pf = build_field(p_e, reachable, obstructions, params, grown, x_e[:2], lean)
    o_t = pf.target_m
    patience = default_patience(params.step_m, max(params.falloff_m, pf.bumps.reach_m))
    budget = (params.step_m, params.tolerance_m, params.max_steps, patience)
    raw = walk(pf, o_t[:2], *budget, escape=escape)
    steps, fitted = _fitted(raw, pf, params.step_m, bodies, lean)
    gaps = gaps_m(fitted.points_m, pf.obstructions, bodies, lean)
    if raw.escape_steps and (
        raw.outcome is not PlanOutcome.REACHED
        or not keeps_clear(gaps, gaps_m(p_e, pf.obstructions, bodies, lean)[0])
    ):
        steps_on = raw.escape_steps
        raw = walk(pf, o_t[:2], *budget)
        raw = Walk(raw.outcome, raw.points_xy_m, raw.stuck_at_xy_m, raw.closest_index, steps_on)
        steps, fitted = _fitted(raw, pf, params.step_m, bodies, lean)
        gaps = gaps_m(fitted.points_m, pf.obstructions, bodies, lean)

    blend = params.slerp_blend
    if blend is None:
        blend = params.w_global / (params.w_local + params.w_global)
    positions, orientations = goal_poses(fitted, params.waypoint_spacing_m, q_e, q_g, blend)

    stuck = None
    if raw.stuck_at_xy_m is not None:
        stuck = np.append(raw.stuck_at_xy_m, pf.path_height(raw.stuck_at_xy_m))
    return PlanResult(
        outcome=raw.outcome,
        steps_m=steps,
        path_m=fitted.points_m,
        goal_positions_m=positions,
        goal_orientations_wxyz=orientations,
        target_m=o_t,
        local_point_m=target.local_m,
        global_point_m=target.global_m,
        stuck_at_m=stuck,
        ascending=pf.ascending,
        n_steps=len(steps) - 1,
        global_at_curve_end=target.global_at_curve_end,
        path_fit=fitted.fit,
        clearance_m=float(gaps.min()) if gaps.size else math.inf,
        field=pf,
        escape_steps=raw.escape_steps,
    )


def _fitted(
    raw: Walk, pf: PotentialField, step_m: float, bodies: BodyStack, lean: Lean
) -> tuple[F64Array, FittedPath]:
    """The walk's (k, 3) points (z from `path_height`) and the path fitted through them."""
    xy = raw.points_xy_m
    steps = np.column_stack([xy, pf.path_height(xy)])
    steps[0, 2] = pf.tcp_position_m[2]
    o_t = pf.target_m
    if raw.outcome is PlanOutcome.REACHED:
        to_fit = np.vstack([steps[:-1], o_t]) if len(steps) > 1 else np.vstack([steps, o_t])
    else:
        to_fit = steps[: raw.closest_index + 1]
    fitted = fit_path(to_fit, max_deviation_m=step_m)
    if min_gap_m(fitted.points_m, pf.obstructions, bodies, lean) < min(
        0.0, min_gap_m(to_fit, pf.obstructions, bodies, lean)
    ):
        # The smooth fit (within a step of the points) cut into a grown solid the planner's
        # own points kept out of: move through the points themselves.
        fitted = FittedPath(np.asarray(to_fit, dtype=np.float64), "points")
    return steps, fitted
