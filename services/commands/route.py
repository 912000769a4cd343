"""`cableroute route SCENARIO.yaml`: bring up the simulated cell, route, summarise.

Starts the whole graph locally (router, sim_cell, gateways, estimator, planner,
supervisor, recorder) on a free port, sends a RouteStart, waits for the RouteSummary,
prints it, saves a picture of the executed TCP path over the scene (from above and from
the side, like the bottom row of the paper's Figure 9) and exits 0 only when routed and the
simulated cell's truth agrees that every intermediate clip holds the hose (the supervisor
checks by touch that the cable is still beside a clip it has filled, which a clip that
missed the cable does not fail). Exit status: 0 routed and holding, 1 not routed, 2 bad
input (a scene, cell file or output path; a service refusing its settings), 3 the route could
not run (the cell did not come up, no summary within --timeout-s). `--video OUT.mp4` renders
the route from its recording once the cell is down (`recording_video`), never during it; a
video that cannot be made gives its error's code when the route itself succeeded.

Before anything starts, the scene is placed in the cell (a board-frame scene by its own
board pose, else by the cell file's `board`) and refused, exit code 2 and one line naming
the clip, when its route would take the TCP out of the cell's workspace box
(`workspace_check`).
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import tempfile
import time
from asyncio import FIRST_COMPLETED
from collections.abc import Awaitable, Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from services.commands.cell_room import default_cell, refusal
from services.commands.exit_codes import (
    EXIT_BAD_INPUT,
    EXIT_DONE,
    EXIT_FAILED,
    code_for,
    fail,
)
from services.commands.live_view import add_view_option, view_url, with_view
from services.commands.outputs import output_file, picture_file, video_file
from shared import keys
from shared.abort_reasons import AbortReason
from shared.bus import ZenohBus
from shared.bus_endpoints import Subscription
from shared.cell_config import load_cell
from shared.errors import BusError, ConfigError
from shared.launcher import Launcher, LaunchError, free_port
from shared.logs import setup_logging
from shared.messages import (
    MotionStatus,
    RobotState,
    RouteStart,
    RouteSummary,
    RoutingStatus,
    SimTruth,
)
from shared.scene import Scene, load_scene, parse_scene
from shared.service_table import HARDWARE_SIM_TABLE, SERVICE_TABLE, ServiceSpec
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


def held_clips(scene: Scene, truth: SimTruth | None) -> tuple[int, ...] | None:
    """The intermediate clips (numbered from 1) holding the hose in the simulated truth."""
    if truth is None:
        return None
    return tuple(k + 1 for k in range(1, len(scene.clips) - 1) if truth.captured[k])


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
    specs: Sequence[ServiceSpec] = SERVICE_TABLE,
    on_up: Callable[[Launcher, ZenohBus], Awaitable[None]] | None = None,
    log_dir: Path | None = None,
    ready_timeout_s: float = 30.0,
) -> tuple[RouteSummary, SimTruth | None]:
    """Bring the graph up on a free port, route `scene`, bring it down.

    `env` is added to every service's environment (e.g. RECORDER_OUTPUT_DIR);
    `on_status` sees every RoutingStatus while the route runs (fault-injection tests);
    `specs` are the services to run (the whole table by default); `on_up` runs once the
    cell is up, before the route starts (e.g. to start fault injection); `log_dir` takes
    every service's output (None: this process's stderr); `ready_timeout_s` is how long a
    service may take to come up.
    """
    with tempfile.TemporaryDirectory(prefix="cableroute-") as tmp:
        scene_file = Path(tmp) / "scene.yaml"
        scene_file.write_text(yaml.safe_dump(scene.model_dump(mode="json")))
        port = free_port()
        launcher = Launcher(
            specs,
            cell=cell,
            port=port,
            extra_env={"CABLEROUTE_SCENE_FILE": str(scene_file), **(env or {})},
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
                summaries = bus.subscribe(
                    keys.topic("routing.summary").key(cell), RouteSummary, latest_only=False
                )
                statuses = bus.subscribe(
                    keys.topic("routing.status").key(cell), RoutingStatus, latest_only=True
                )
                truth = bus.subscribe(keys.topic("sim.truth").key(cell), SimTruth, latest_only=True)
                start_key = keys.topic("routing.cmd.start").key(cell)
                await bus.wait_for_subscribers(start_key, RouteStart, timeout_s=30)
                if on_up is not None:
                    await on_up(launcher, bus)
                route_id = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
                bus.publish(
                    start_key,
                    RouteStart(
                        route_id=route_id,
                        scene=scene,
                        strategy="local-only" if strategy == "local-only" else "field",
                    ),
                )
                summary = await _await_summary(
                    bus, cell, route_id, summaries, statuses, timeout_s, on_status
                )
                if truth.received:
                    await asyncio.wait_for(truth.wait_received(truth.received + 1), 5)
                return summary, truth.last
            finally:
                bus.close()
        finally:
            stop.set()
            await cell_task


async def _robot_still(robot: Subscription[RobotState], *, timeout_s: float) -> None:
    """Wait until the robot gateway reports the robot not moving (at most `timeout_s`)."""

    async def still() -> None:
        while robot.last is None or robot.last.status is MotionStatus.MOVING:
            await robot.wait_received(robot.received + 1)

    with contextlib.suppress(TimeoutError):
        await asyncio.wait_for(still(), timeout_s)


def _supervisor_lost(route_id: str) -> RouteSummary:
    """The summary of a route whose supervisor went away before it could say how it ended."""
    return RouteSummary(
        route_id=route_id,
        outcome="aborted",
        cause=AbortReason.SERVICE_MISSING,
        reason=f"{AbortReason.SERVICE_MISSING}: the routing supervisor went away mid-route",
        clips_inserted=(),
        collisions=0,
        max_bending_strain=0.0,
        steps=0,
        compute_s=0.0,
        motion_s=0.0,
        executed_path_m=np.zeros((0, 3)),
    )


async def _await_summary(
    bus: ZenohBus,
    cell: str,
    route_id: str,
    summaries: Subscription[RouteSummary],
    statuses: Subscription[RoutingStatus],
    timeout_s: float,
    on_status: Callable[[ZenohBus, RoutingStatus], None] | None,
) -> RouteSummary:
    """The route's summary; statuses go to `on_status` meanwhile. A supervisor that dies
    mid-route ends it as aborted (nobody else can say how it ended)."""
    supervisor = bus.watch_alive(keys.alive(cell, keys.ROUTING_SUPERVISOR))
    robot = bus.subscribe(keys.topic("robot.state").key(cell), RobotState, latest_only=True)
    deadline = asyncio.get_running_loop().time() + timeout_s
    while True:
        left = deadline - asyncio.get_running_loop().time()
        if left <= 0:
            raise TimeoutError(f"no route summary within {timeout_s} s")
        got = await _next_of(summaries, statuses, min(left, 0.1))
        if got is None:
            if not supervisor.alive:
                await _robot_still(robot, timeout_s=2.0)  # the gateway's deadman stops it
                return _supervisor_lost(route_id)
        elif isinstance(got, RoutingStatus):
            if on_status is not None:
                on_status(bus, got)
        elif got.route_id == route_id:
            return got


async def _next_of(
    summaries: Subscription[RouteSummary],
    statuses: Subscription[RoutingStatus],
    timeout_s: float,
) -> RouteSummary | RoutingStatus | None:
    """The next summary, or else the next status, whichever comes first (None: neither
    within `timeout_s`). A summary is never lost: one received is always returned."""
    pending = summaries.try_recv()
    if pending is not None:
        return pending
    a = asyncio.ensure_future(summaries.recv())
    b = asyncio.ensure_future(statuses.recv())
    try:
        done, _ = await asyncio.wait({a, b}, timeout=timeout_s, return_when=FIRST_COMPLETED)
    finally:
        a.cancel()
        b.cancel()
    if a in done:
        if b in done:  # keep nothing lost: a status is only a progress report
            b.result()
        return a.result()
    if b in done:
        return b.result()
    return None


def summary_dict(summary: RouteSummary) -> dict[str, Any]:
    """The JSON summary."""
    return {
        "outcome": summary.outcome,
        "cause": summary.cause,
        "reason": summary.reason,
        "clips_inserted": list(summary.clips_inserted),
        "collisions": summary.collisions,
        "max_bending_strain": summary.max_bending_strain,
        "steps": summary.steps,
        "compute_s": round(summary.compute_s, 3),
        "motion_s": round(summary.motion_s, 3),
        "executed_path_m": summary.executed_path_m.round(5).tolist(),
    }


def _run(args: argparse.Namespace) -> int:
    setup_logging("route", "WARNING", "text")
    specs: Sequence[ServiceSpec] = SERVICE_TABLE
    env: dict[str, str] = {}
    try:
        cell = load_cell(Path(args.cell or args.hardware_drivers or default_cell()))
        scene = with_overrides(load_scene(args.scenario, cell.board), args)
        json_file = None if args.json is None else output_file(args.json)
        picture = picture_file(args.plot or f"route-{scene.name}.png")
        video = None if args.video is None else video_file(args.video)
        recordings = Path(os.environ.get("RECORDER_OUTPUT_DIR", "recordings")).resolve()
        before = set(recordings.glob("route_*.mcap"))
        env["RECORDER_OUTPUT_DIR"] = str(recordings)  # where to find this route's recording
        if args.hardware_drivers is not None:
            # The gateways on their hardware drivers against sim_devices' fakes, all placed
            # by that one cell file (its RWS password comes from CABLEROUTE_RWS_PASSWORD).
            specs = HARDWARE_SIM_TABLE
            env["CABLEROUTE_CELL_FILE"] = str(Path(args.hardware_drivers).resolve())
    except ConfigError as exc:  # a SceneError is one
        return fail("route", exc, EXIT_BAD_INPUT)
    why = refusal(scene, cell)
    if why is not None:
        return fail(
            "route", f"refused: scene {scene.name} in cell {cell.name}: {why}", EXIT_BAD_INPUT
        )
    specs, env = with_view(specs, env, args.view)
    if args.view is not None:
        print(f"live view          {view_url(args.view)}", flush=True)
    log_dir = Path(
        args.log_dir or f"recordings/logs/route-{time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())}"
    )
    try:
        summary, truth = asyncio.run(
            route_once(
                scene,
                args.strategy,
                timeout_s=args.timeout_s,
                specs=specs,
                env=env,
                log_dir=log_dir,
            )
        )
    except (BusError, LaunchError, TimeoutError) as exc:
        why = f"the route failed to run: {exc} (service logs in {log_dir})"
        return fail("route", why, code_for(exc))
    total = len(scene.clips) - 2
    print(
        f"outcome            {summary.outcome}" + (f" ({summary.reason})" if summary.reason else "")
    )
    print(
        f"clips inserted     {len(summary.clips_inserted)}/{total} {list(summary.clips_inserted)}"
    )
    held = held_clips(scene, truth)
    print(f"holding (truth)    {'unknown' if held is None else list(held)}")
    print(f"collisions         {summary.collisions}")
    print(f"max bending strain {summary.max_bending_strain:.4f}")
    print(f"steps              {summary.steps}")
    print(f"compute / motion   {summary.compute_s:.2f} s / {summary.motion_s:.2f} s")
    if json_file is not None:
        json_file.write_text(json.dumps(summary_dict(summary), indent=1))
    from services.commands.route_plot import plot_route

    plot_route(scene, summary, truth, str(picture))
    print(f"picture            {picture}")
    print(f"service logs       {log_dir}")
    routed = summary.outcome == "routed" and held == summary.clips_inserted
    code = EXIT_DONE if routed else EXIT_FAILED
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
