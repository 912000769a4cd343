"""`cableroute plan`: one planning step of paper Section V from the command line.

cableroute plan SCENE.yaml --clipped 1,5 --tcp X Y Z QW QX QY QZ --tcp-arc S
    --lookahead-m D [--cell CELL.yaml] [planner overrides] [--json OUT.json] [--plot OUT.png]

The TCP is taken as already aligned with the cable; D is Δχ. The command first estimates
the global shape S_F (`services.shape_estimator`; --clipped lists the clips holding the
cable, 1-based as users see them, with the first and the last; S is the TCP's arc length
from the last clip passed), then plans with the scene's clips and obstacles and the cell's
gripper (--cell: a cell file; default the simulated cell's gripper). `--no-shape` skips the
estimate and plans towards O_L only. The plot draws every solid grown by each gripper body
that meets it.

Exit status: 0 when O_T was reached, 1 when the planner ended without reaching it
(no_progress, max_steps), 2 for bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pydantic import ValidationError

from services.commands.exit_codes import EXIT_BAD_INPUT, EXIT_DONE, EXIT_FAILED, fail
from services.commands.outputs import output_file, picture_file
from shared.cell_config import gripper_of
from shared.errors import ConfigError, SceneError
from shared.gripper import GripperGeometry
from shared.params import FieldParams
from shared.scene import Scene, load_scene

if TYPE_CHECKING:
    from services.field_planner import PlanResult
    from shared.curve import CableCurve

# FieldParams fields that have a command-line flag of the same name (--falloff-m, ...)
_OVERRIDES = (
    "falloff_m",
    "gamma_min_m",
    "w_local",
    "w_global",
    "step_m",
    "tolerance_m",
    "mu_m",
    "max_steps",
    "waypoint_spacing_m",
    "slerp_blend",
    "repulsive_gain",
)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `plan` subcommand."""
    p = sub.add_parser(
        "plan",
        help="plan one potential-field step from a TCP pose",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scene", type=Path, help="scene file (YAML or JSON)")
    p.add_argument("--clipped", default="", help="clips already holding the cable, e.g. 1,5")
    p.add_argument(
        "--tcp",
        nargs=7,
        type=float,
        required=True,
        metavar=("X", "Y", "Z", "QW", "QX", "QY", "QZ"),
        help="TCP position (m) and orientation quaternion (w, x, y, z)",
    )
    p.add_argument(
        "--tcp-arc",
        type=float,
        default=None,
        metavar="S",
        help="arc length of the cable from the last clip passed to the TCP (m)",
    )
    p.add_argument("--lookahead-m", type=float, required=True, metavar="D", help="Δχ (m)")
    p.add_argument(
        "--cell",
        type=Path,
        metavar="CELL.yaml",
        help="cell file whose gripper to plan with (default: the simulated cell's)",
    )
    p.add_argument(
        "--no-shape",
        action="store_true",
        help="skip the global shape estimate: plan towards O_L only",
    )
    g = p.add_argument_group("planner overrides (default: the scene's planner.field)")
    g.add_argument("--falloff-m", type=float, help="d_h, repulsive region radius")
    g.add_argument("--gamma-min-m", type=float, help="Γ_min, smallest ellipse minor axis")
    g.add_argument("--no-reshape", action="store_true", help="keep repulsive sections round")
    g.add_argument("--w-local", type=float, help="W_L")
    g.add_argument("--w-global", type=float, help="W_G")
    g.add_argument("--step-m", type=float, help="planner step")
    g.add_argument("--tolerance-m", type=float, help="stop within this of O_T")
    g.add_argument("--mu-m", type=float, help="μ, minimum |z_OT − z_E|")
    g.add_argument("--max-steps", type=int, help="planner step budget")
    g.add_argument("--waypoint-spacing-m", type=float, help="spacing of goal poses")
    g.add_argument("--slerp-blend", type=float, help="Q_E→Q_G blend (default W_G/(W_L+W_G))")
    g.add_argument("--repulsive-gain", type=float, help="scale of every repulsive bump")
    p.add_argument("--json", type=Path, metavar="OUT.json", help="write the result as JSON")
    p.add_argument("--plot", type=Path, metavar="OUT.png", help="draw the field and the path")
    p.set_defaults(func=run)


def field_params(
    scene: Scene, args: argparse.Namespace, gripper: GripperGeometry | None = None
) -> FieldParams:
    """The scene's FieldParams with the command-line overrides, validated against the
    gripper (default the simulated cell's): every d_h must exceed its solid's radius plus
    the fingers' reach."""
    from services.field_planner import obstructions_of

    values = scene.planner.field.model_dump()
    for name in _OVERRIDES:
        value = getattr(args, name, None)
        if value is not None:
            values[name] = value
    if getattr(args, "no_reshape", False):
        values["reshape"] = False
    try:
        params = FieldParams.model_validate(values)
    except ValidationError as exc:
        raise ConfigError(f"planner overrides: {exc}") from None
    reach = (gripper or GripperGeometry()).reach_m
    for i, ob in enumerate(obstructions_of(scene)):
        d_h = ob.falloff_or(params.falloff_m)
        if d_h <= ob.radius_m + reach:
            raise ConfigError(
                f"falloff {d_h} m must exceed the radius {ob.radius_m} m of "
                f"obstruction {i + 1} (clips first, then obstacles) plus the fingers' "
                f"reach {reach:.4f} m"
            )
    return params


def parse_clipped(text: str, n_clips: int) -> tuple[int, ...]:
    """'1,5' → (0, 4): 1-based clip numbers to 0-based indices, checked against the scene."""
    if not text.strip():
        return ()
    try:
        numbers = [int(part) for part in text.split(",")]
    except ValueError:
        raise ConfigError(f"--clipped: expected numbers like 1,5, got {text!r}") from None
    bad = [n for n in numbers if not 1 <= n <= n_clips]
    if bad:
        raise ConfigError(f"--clipped: clips are numbered 1 to {n_clips}, got {bad}")
    return tuple(sorted({n - 1 for n in numbers}))


def estimate_curve(
    scene: Scene,
    clipped: tuple[int, ...],
    position_m: list[float],
    orientation_wxyz: list[float],
    tcp_arc_m: float | None,
    gripper: GripperGeometry | None = None,
) -> tuple[CableCurve, float]:
    """S_F from the shape estimator, and the TCP's arc length on it (from the cable's start).

    The TCP's arc is the last clipped clip's arc (before c_N) plus S, the arc from that clip.
    """
    import numpy as np

    from services.shape_estimator.estimate import ShapeRequestError, TcpHold, estimate_shape

    if tcp_arc_m is None:
        raise ConfigError("--tcp-arc is needed for the shape estimate (or use --no-shape)")
    hold = TcpHold(
        position_m=np.array(position_m),
        orientation_wxyz=np.array(orientation_wxyz),
        arc_from_last_clip_m=tcp_arc_m,
        held_length_m=(gripper or GripperGeometry()).pad_length_m,
    )
    try:
        shape = estimate_shape(scene, clipped, hold, scene.planner.shape, solver="fast")
    except ShapeRequestError as exc:
        raise ConfigError(f"shape estimate: {exc}") from None
    passed = [c for c in clipped if c < len(scene.clips) - 1]
    last_arc = scene.clip_arcs_m()[max(passed)] if passed else scene.clip_arcs_m()[0]
    return shape.curve, last_arc + tcp_arc_m


def result_json(result: PlanResult, plan_ms: float, shape_ms: float | None) -> dict[str, Any]:
    """The JSON document of one plan: outcome, path_m, poses, target_m, plan_ms, O_L, O_G..."""
    import numpy as np

    def vec(a: Any) -> Any:
        return None if a is None else np.asarray(a).tolist()

    return {
        "outcome": str(result.outcome),
        "ascending": result.ascending,
        "n_steps": result.n_steps,
        "plan_ms": plan_ms,
        "shape_ms": shape_ms,
        "target_m": vec(result.target_m),
        "local_point_m": vec(result.local_point_m),
        "global_point_m": vec(result.global_point_m),
        "global_at_curve_end": result.global_at_curve_end,
        "stuck_at_m": vec(result.stuck_at_m),
        "clearance_m": result.clearance_m if math.isfinite(result.clearance_m) else None,
        "path_fit": result.path_fit,
        "path_m": vec(result.path_m),
        "steps_m": vec(result.steps_m),
        "poses": [
            {"position_m": p.tolist(), "orientation_wxyz": q.tolist()}
            for p, q in zip(result.goal_positions_m, result.goal_orientations_wxyz, strict=True)
        ],
    }


def run(args: argparse.Namespace) -> int:
    """Run `cableroute plan`; returns the exit status."""
    import numpy as np

    from services.field_planner import PlanOutcome, obstructions_of, plan_step

    try:
        scene = load_scene(args.scene)
        gripper = gripper_of(args.cell)
        params = field_params(scene, args, gripper)
        clipped = parse_clipped(args.clipped, len(scene.clips))
        json_file = None if args.json is None else output_file(args.json)
        plot_file = None if args.plot is None else picture_file(args.plot)
    except (SceneError, ConfigError) as exc:
        return fail("plan", exc, EXIT_BAD_INPUT)
    position, orientation = list(args.tcp[:3]), list(args.tcp[3:])
    curve, curve_arc, shape_ms = None, None, None
    if not args.no_shape:
        start = time.perf_counter()
        try:
            curve, curve_arc = estimate_curve(
                scene, clipped, position, orientation, args.tcp_arc, gripper
            )
        except ConfigError as exc:
            return fail("plan", exc, EXIT_BAD_INPUT)
        shape_ms = (time.perf_counter() - start) * 1e3
    start = time.perf_counter()
    try:
        result = plan_step(
            np.array(position),
            np.array(orientation),
            args.lookahead_m,
            curve,
            obstructions_of(scene),
            params,
            gripper,
            tcp_arc_m=curve_arc,
        )
    except ValueError as exc:
        return fail("plan", exc, EXIT_BAD_INPUT)
    plan_ms = (time.perf_counter() - start) * 1e3
    doc = result_json(result, plan_ms, shape_ms)
    if json_file is not None:
        json_file.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    if plot_file is not None:
        from services.commands.plan_plot import plot_plan

        cable = None if curve is None else curve.sample(200)
        title = f"{scene.name}: Δχ = {args.lookahead_m * 100:.1f} cm"
        plot_plan(result, plot_file, title=title, cable_m=cable)
    sys.stdout.write(
        f"{result.outcome}: {result.n_steps} steps, {len(result.goal_positions_m)} goal poses, "
        f"O_T {np.round(result.target_m, 4).tolist()}, plan {plan_ms:.2f} ms\n"
    )
    return EXIT_DONE if result.outcome is PlanOutcome.REACHED else EXIT_FAILED
