"""`cableroute start [SCENE]`: route on the cell `cableroute up` brought up.

The scene (default: the one the cell was brought up with) is placed by the cell's cell file
and refused, exit 2 with one line, when its route would leave the workspace box, as `route`
does. A simulated cell was built from one scene: another scene (other clips, cable,
or obstacles) is refused; its planner settings may differ. Then a RouteStart goes
to the routing supervisor, a live status line shows the route, and the summary and the
picture come as from `route`. Exit codes as `route`: 0 routed (and, in a simulated cell,
every inserted clip holding the hose in the truth), 1 not routed, 2 bad input, 3 the route
could not run (no cell up, no router or supervisor, no summary within --timeout-s).
"""

from __future__ import annotations

import argparse
import asyncio
from pathlib import Path
from typing import Any

from services.commands.cell_args import Target, open_bus, target, target_args
from services.commands.cell_room import default_cell, refusal
from services.commands.exit_codes import EXIT_BAD_INPUT, code_for, fail
from services.commands.outputs import output_file, picture_file
from services.commands.route import add_planner_overrides, with_overrides
from services.commands.route_await import route_on
from services.commands.route_report import StatusLine, report
from shared.cell_config import load_cell
from shared.errors import BusError, ConfigError
from shared.logs import setup_logging
from shared.messages import RouteSummary, SimTruth
from shared.scene import Scene, load_scene


def world_of(scene: Scene) -> dict[str, Any]:
    """What a simulated cell builds from a scene: cable, clips, obstacles (the gripper is
    the cell file's)."""
    return scene.model_dump(mode="json", exclude={"name", "planner"})


def _scene_path(args: argparse.Namespace, where: Target) -> Path:
    if args.scene:
        return Path(args.scene)
    if where.state is None or where.state.scene_file is None:
        raise ConfigError("give the scene to route (the cell has none of its own)")
    return where.state.scene_file


def _scene(args: argparse.Namespace, where: Target) -> tuple[Scene, str | None]:
    """The scene to route, placed in the cell; and why the cell refuses it (None: it may)."""
    state = where.state
    cell_path = (
        Path(args.cell_file) if args.cell_file else state.cell_file if state else default_cell()
    )
    cell = load_cell(cell_path)
    scene = with_overrides(load_scene(_scene_path(args, where), cell.board), args)
    why = refusal(scene, cell)
    if why is not None:
        return scene, f"refused: scene {scene.name} in cell {cell.name}: {why}"
    if state is not None and state.simulated and state.scene_file is not None:
        built = load_scene(state.scene_file)
        if world_of(built) != world_of(scene):
            return scene, (
                f"refused: cell {state.cell} simulates scene {built.name}, not this one "
                f"(bring it up with `cableroute up --scene {args.scene}`)"
            )
    return scene, None


async def _route(
    where: Target, scene: Scene, args: argparse.Namespace, line: StatusLine
) -> tuple[RouteSummary, SimTruth | None]:
    bus = await open_bus(where)
    try:
        return await route_on(
            bus,
            where.cell,
            scene,
            args.strategy,
            timeout_s=args.timeout_s,
            on_status=lambda _, status: line.show(status),
            recovery=not args.no_recovery,
        )
    finally:
        bus.close()


def _start(args: argparse.Namespace) -> int:
    setup_logging("start", "WARNING", "text")
    where = target(args)
    try:
        scene, why = _scene(args, where)
        json_file = None if args.json is None else output_file(args.json)
        picture = picture_file(args.plot or f"route-{scene.name}.png")
    except ConfigError as exc:  # a SceneError is one
        return fail("start", exc, EXIT_BAD_INPUT)
    if why is not None:
        return fail("start", why, EXIT_BAD_INPUT)
    line = StatusLine(len(scene.clips))
    try:
        summary, truth = asyncio.run(_route(where, scene, args, line))
    except (BusError, TimeoutError) as exc:
        line.close()
        why = f"the route failed to run: {exc} (service logs: cableroute logs)"
        return fail("start", why, code_for(exc))
    line.close()
    simulated = where.state.simulated if where.state is not None else truth is not None
    return report(
        scene, summary, truth, picture=picture, json_file=json_file, truth_required=simulated
    )


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add `start`."""
    p = sub.add_parser("start", help="route a scene on the cell brought up by `up`")
    p.add_argument("scene", nargs="?", help="scene YAML/JSON (default: the cell's own)")
    p.add_argument("--strategy", choices=("field", "local-only"), default="field")
    p.add_argument("--no-recovery", action="store_true", help="abort where the route would recover")
    p.add_argument("--json", help="write the summary as JSON here")
    p.add_argument("--plot", help="picture file (default route-<scene>.png)")
    p.add_argument("--timeout-s", type=float, default=600.0)
    p.add_argument(
        "--cell-file",
        metavar="CELL_FILE",
        help="the cell file that places the scene (default: the running cell's)",
    )
    target_args(p)
    add_planner_overrides(p)
    p.set_defaults(func=_start)
