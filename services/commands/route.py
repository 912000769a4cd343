"""`cableroute route SCENARIO.yaml`: bring up the simulated cell, route, summarise.

Places the scene in the cell (its board pose, else the cell file's `board`) and refuses,
exit 2, a route leaving the workspace box (`workspace_check`); starts the shipped graph
(deploy/graphs/sim.yaml) on a free port, sends a RouteStart, shows a status line, prints
the RouteSummary and draws the executed TCP path (`--plot`). Exit status: 0 routed and
every inner clip holding in the simulated truth, 1 not, 2 bad input, 3 could not run (the
cell did not come up, no summary within --timeout-s). `--video OUT.mp4` renders the route
from its recording once the cell is down.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import tempfile
import time
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

import yaml

from services.commands.cell_room import refusal
from services.commands.exit_codes import EXIT_BAD_INPUT, EXIT_DONE, code_for, fail
from services.commands.live_view import add_view_option, view_url, with_view
from services.commands.outputs import output_file, picture_file, video_file
from services.commands.packaged import HARDWARE_SIM_GRAPH, default_graph
from services.commands.route_await import route_on
from services.commands.route_report import StatusLine, report
from shared.bus import ZenohBus
from shared.cell_config import load_cell
from shared.deployment.graph_env import graph_environment
from shared.deployment.launcher import Launcher, LaunchError, free_port
from shared.deployment.service_table import Graph
from shared.errors import BusError, ConfigError
from shared.logs import setup_logging
from shared.messages import RouteSummary, RoutingStatus, SimTruth
from shared.scene import Scene, load_scene, parse_scene
from shared.zenoh_config import client_config

OVERRIDES: dict[str, tuple[str, str, type]] = {
    "falloff_m": ("field", "falloff_m", float),
    "gamma_min_m": ("field", "gamma_min_m", float),
    "w_local": ("field", "w_local", float),
    "w_global": ("field", "w_global", float),
    "step_m": ("field", "step_m", float),
    "tolerance_m": ("field", "tolerance_m", float),
    "speed_m_s": ("motion", "speed_limit_m_s", float),
    "max_steps": ("motion", "max_steps", int),
    "links": ("shape", "n_links", int),
}


def add_planner_overrides(parser: argparse.ArgumentParser) -> None:
    """--falloff-m, --gamma-min-m, --w-local, ... and --no-reshape."""
    for name, (_, _, kind) in OVERRIDES.items():
        parser.add_argument(f"--{name.replace('_', '-')}", type=kind, dest=name)
    parser.add_argument("--no-reshape", action="store_true", help="no elliptical reshaping")


def with_overrides(scene: Scene, args: argparse.Namespace) -> Scene:
    """The scene with the command line's planner overrides (validated again)."""
    data: dict[str, Any] = scene.model_dump(mode="json")
    planner = data["planner"]
    for name, (group, field_name, _) in OVERRIDES.items():
        value = getattr(args, name, None)
        if value is not None:
            planner[group][field_name] = value
    if getattr(args, "no_reshape", False):
        planner["field"]["reshape"] = False
    return parse_scene(data, "command line overrides")


async def route_once(
    scene: Scene,
    strategy: str,
    *,
    timeout_s: float,
    cell: str = "route",
    env: dict[str, str] | None = None,
    on_status: Callable[[ZenohBus, RoutingStatus], None] | None = None,
    graph: Graph | None = None,
    on_up: Callable[[Launcher, ZenohBus], Awaitable[None]] | None = None,
    log_dir: Path | None = None,
    ready_timeout_s: float = 30.0,
    recovery: bool = True,
) -> tuple[RouteSummary, SimTruth | None]:
    """Bring the graph up on a free port, route `scene`, bring it down.

    `graph` is what runs (default the shipped simulated cell; its cell file and
    environment go to every service); `env` is added to every service's environment
    (e.g. RECORDER_OUTPUT_DIR); `on_status` sees every RoutingStatus while the route runs
    (fault-injection tests); `on_up` runs once the cell is up, before the route starts
    (e.g. to start fault injection); `log_dir` takes every service's output (None: this
    process's stderr); `ready_timeout_s` is how long a service may take to come up;
    `recovery` False: the route aborts where it would recover.
    """
    graph = graph if graph is not None else default_graph()
    with tempfile.TemporaryDirectory(prefix="cableroute-") as tmp:
        scene_file = Path(tmp) / "scene.yaml"
        scene_file.write_text(yaml.safe_dump(scene.model_dump(mode="json")))
        launcher = Launcher(
            graph.services,
            cell=cell,
            port=free_port(),
            extra_env={**graph_environment(graph, Path(tmp), scene_file), **(env or {})},
            log_dir=log_dir,
            ready_timeout_s=ready_timeout_s,
        )
        stop = asyncio.Event()
        cell_task = asyncio.create_task(launcher.run(stop))
        try:
            up = asyncio.create_task(launcher.up.wait())
            await asyncio.wait({up, cell_task}, return_when=asyncio.FIRST_COMPLETED)
            if cell_task.done():  # it went down before it was up
                why = f"the cell did not come up: {launcher.failure}"
                raise LaunchError(why, cell_task.result())
            bus = await ZenohBus.open(client_config([launcher.endpoint]))
            try:

                async def before_start() -> None:
                    if on_up is not None:
                        await on_up(launcher, bus)

                return await route_on(
                    bus,
                    cell,
                    scene,
                    strategy,
                    timeout_s=timeout_s,
                    on_status=on_status,
                    before_start=before_start,
                    recovery=recovery,
                )
            finally:
                bus.close()
        finally:
            stop.set()
            await cell_task


def _graph(args: argparse.Namespace) -> Graph:
    """The shipped simulated cell, or (--hardware-drivers) the gateways on their hardware
    drivers against sim_devices' fakes; --cell or --hardware-drivers names its cell file."""
    graph = default_graph(HARDWARE_SIM_GRAPH) if args.hardware_drivers else default_graph()
    cell_file = args.cell or args.hardware_drivers
    if cell_file is None:
        return graph
    return graph.model_copy(update={"cell_file": Path(cell_file).resolve()})


def _recordings_dir(graph: Graph) -> Path:
    """Where the graph's recorder writes: its own environment, the graph's, this process's."""
    env = {**os.environ, **graph.environment}
    if "recorder" in graph.names:
        env.update(graph.service("recorder").environment)
    return Path(env.get("RECORDER_OUTPUT_DIR", "recordings")).resolve()


def _run(args: argparse.Namespace) -> int:
    setup_logging("route", "WARNING", "text")
    try:
        graph = _graph(args)
        cell = load_cell(graph.cell_file)
        scene = with_overrides(load_scene(args.scenario, cell.board), args)
        json_file = None if args.json is None else output_file(args.json)
        picture = picture_file(args.plot or f"route-{scene.name}.png")
        video = None if args.video is None else video_file(args.video)
    except ConfigError as exc:  # a SceneError is one
        return fail("route", exc, EXIT_BAD_INPUT)
    why = refusal(scene, cell)
    if why is not None:
        return fail(
            "route", f"refused: scene {scene.name} in cell {cell.name}: {why}", EXIT_BAD_INPUT
        )
    try:
        graph, env = with_view(graph, {}, args.view)
    except KeyError as exc:
        return fail("route", f"--view: {exc.args[0]}", EXIT_BAD_INPUT)
    if args.view is not None:
        print(f"live view          {view_url(args.view)}", flush=True)
    recordings = _recordings_dir(graph)
    before = set(recordings.glob("route_*.mcap"))
    env["RECORDER_OUTPUT_DIR"] = str(recordings)  # where to find this route's recording
    log_dir = Path(
        args.log_dir or f"recordings/logs/route-{time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())}"
    )
    line = StatusLine(len(scene.clips))
    try:
        summary, truth = asyncio.run(
            route_once(
                scene,
                args.strategy,
                timeout_s=args.timeout_s,
                graph=graph,
                env=env,
                log_dir=log_dir,
                on_status=lambda _, status: line.show(status),
                recovery=not args.no_recovery,
            )
        )
    except (BusError, LaunchError, TimeoutError) as exc:
        line.close()
        why = f"the route failed to run: {exc} (service logs in {log_dir})"
        return fail("route", why, code_for(exc))
    line.close()
    code = report(scene, summary, truth, picture=picture, json_file=json_file)
    print(f"service logs       {log_dir}")
    if video is not None:
        from services.commands.recording_video import video_of_route

        made = video_of_route(sorted(set(recordings.glob("route_*.mcap")) - before), video)
        code = made if code == EXIT_DONE else code
    return code


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add `route`."""
    p = sub.add_parser("route", help="bring up the simulated cell and route a scenario")
    p.add_argument("scenario", help="scene YAML/JSON")
    p.add_argument("--strategy", choices=("field", "local-only"), default="field")
    p.add_argument(
        "--no-recovery",
        action="store_true",
        help="abort where the route would recover (a local minimum, a missed insertion, a "
        "lost cable, an over-pull), as the paper does",
    )
    p.add_argument("--json", help="write the summary as JSON here")
    p.add_argument("--plot", help="picture file (default route-<scene>.png)")
    p.add_argument("--timeout-s", type=float, default=600.0)
    p.add_argument("--video", metavar="OUT.mp4", help="render the route from its recording")
    p.add_argument(
        "--log-dir",
        help="every service's log goes here (default recordings/logs/route-<UTC time>)",
    )
    p.add_argument(
        "--cell",
        metavar="CELL_FILE",
        help="the cell file whose workspace box the route must stay in and whose board pose "
        "places a scene drawn in its board's frame with `board: cell` (default: the "
        "--hardware-drivers file, else the simulated cell's, deploy/cells/sim.yaml)",
    )
    p.add_argument(
        "--hardware-drivers",
        metavar="CELL_FILE",
        help="run the gateways' hardware drivers against the simulated cell's fake devices "
        "placed by this cell file (e.g. deploy/cells/sim-devices.yaml; set "
        "CABLEROUTE_RWS_PASSWORD)",
    )
    add_view_option(p)
    add_planner_overrides(p)
    p.set_defaults(func=_run)
