"""One simulated cell up for many routes: route, sample every service, repeat (the soak).

The cell is the shipped simulated graph built from one scene; each route gets a client
session of its own, as `cableroute start` does. After every route: outcome, cause, wall
time, and per service RSS, file descriptors and threads (soak_probe), the recorder's lag
and file size, and the router's Zenoh sessions. `benchmarks/soak.py` prints and checks it.
"""

from __future__ import annotations

import asyncio
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from services.commands.cell_room import refusal
from services.commands.packaged import default_graph
from services.commands.route_await import route_on
from services.commands.soak_probe import (
    process_sample,
    recorder_lag_ms,
    recording_bytes,
    router_sessions,
)
from services.commands.start import world_of
from shared.bus import ZenohBus
from shared.cell_config import load_cell
from shared.deployment.graph_env import graph_environment
from shared.deployment.launcher import Launcher, LaunchError, free_port
from shared.errors import BusError, ConfigError
from shared.scene import Scene, load_scene
from shared.zenoh_config import client_config

ROUTER = "router"  # this process: the launcher and the cell's router


@dataclass
class Route:
    """One route: its scene, how it ended, when (s since the cell came up) and how long."""

    scene: str
    outcome: str  # routed, aborted, or failed (no summary: timeout, bus error)
    cause: str | None
    collisions: int
    wall_s: float
    end_s: float


@dataclass
class Soak:
    """Every route and, per series `service.quantity`, its samples (s since the cell came
    up, value) after the routes (a process that was gone at a sample has none there)."""

    routes: list[Route] = field(default_factory=list)
    series: dict[str, list[tuple[float, float]]] = field(default_factory=dict)
    restarts: dict[str, int] = field(default_factory=dict)

    def add(self, name: str, value: float) -> None:
        """Append one sample to a series, at the end of the last route."""
        self.series.setdefault(name, []).append((self.routes[-1].end_s, value))


def same_world_scenes(cell_scene: Scene, folder: Path, cell_file: Path) -> list[Scene]:
    """The scenes of `folder` the cell built from `cell_scene` simulates, and the cell may
    route (sorted by file name; the cell's own scene when none does)."""
    cell = load_cell(cell_file)
    scenes = []
    for path in sorted(folder.glob("*.yaml")):
        try:
            scene = load_scene(path, cell.board)
        except ConfigError:
            continue  # not a scene (a suite's README is not YAML; other YAML files)
        if world_of(scene) == world_of(cell_scene) and refusal(scene, cell) is None:
            scenes.append(scene)
    return scenes or [cell_scene]


async def _sample(soak: Soak, launcher: Launcher, bus: ZenohBus, out: Path) -> None:
    """One value per series of the services, after a route."""
    for name, child in launcher.children.items():
        if child.pid is not None:
            _sample_process(soak, name, child.pid)
    lag = await recorder_lag_ms(bus, launcher.cell)
    if lag is not None:
        soak.add("recorder.lag_ms", lag)
    soak.add("recorder.file_bytes", recording_bytes(out))
    router = launcher._router  # the in-process router: only its own admin space lists sessions
    if router is not None:
        soak.add(f"{ROUTER}.sessions", await router_sessions(router))
    soak.restarts = {name: max(child.starts - 1, 0) for name, child in launcher.children.items()}


def _sample_process(soak: Soak, name: str, pid: int) -> None:
    try:
        values = process_sample(pid)
    except FileNotFoundError:  # exited between the route and now
        return
    for quantity, value in values.items():
        soak.add(f"{name}.{quantity}", value)


async def _route(bus: ZenohBus, cell: str, scene: Scene, timeout_s: float, t0: float) -> Route:
    start = time.monotonic()
    try:
        summary, _ = await route_on(bus, cell, scene, "field", timeout_s=timeout_s)
    except (BusError, TimeoutError) as exc:
        now = time.monotonic()
        return Route(scene.name, "failed", str(exc), 0, now - start, now - t0)
    now = time.monotonic()
    cause = None if summary.cause is None else str(summary.cause)
    return Route(scene.name, summary.outcome, cause, summary.collisions, now - start, now - t0)


async def soak_cell(
    scene: Scene,
    scenes: list[Scene],
    *,
    routes: int | None,
    duration_s: float | None,
    timeout_s: float,
    out: Path,
    one_bus: bool = False,
    progress: bool = True,
) -> Soak:
    """Bring one cell up (built from `scene`), route `scenes` in turn until `routes` routes
    or `duration_s` have passed, sample after every route, bring the cell down. Each route
    gets a client session of its own, as `cableroute start` does (`one_bus`: one for all);
    recordings and service logs go to `out`."""
    graph = default_graph()
    soak = Soak()
    cell = "soak"
    scene_file = out / "scene.yaml"
    scene_file.write_text(yaml.safe_dump(scene.model_dump(mode="json")))
    launcher = Launcher(
        graph.services,
        cell=cell,
        port=free_port(),
        extra_env={
            **graph_environment(graph, out, scene_file),
            "RECORDER_OUTPUT_DIR": str(out),
        },
        log_dir=out / "logs",
    )
    stop = asyncio.Event()
    cell_task = asyncio.create_task(launcher.run(stop))
    try:
        up = asyncio.create_task(launcher.up.wait())
        await asyncio.wait({up, cell_task}, return_when=asyncio.FIRST_COMPLETED)
        if cell_task.done():
            raise LaunchError(f"the cell did not come up: {launcher.failure}")
        kept = await ZenohBus.open(client_config([launcher.endpoint])) if one_bus else None
        try:
            t0 = time.monotonic()
            while routes is None or len(soak.routes) < routes:
                if duration_s is not None and time.monotonic() - t0 >= duration_s:
                    break
                bus = kept or await ZenohBus.open(client_config([launcher.endpoint]))
                try:
                    scene_n = scenes[len(soak.routes) % len(scenes)]
                    soak.routes.append(await _route(bus, cell, scene_n, timeout_s, t0))
                    await _sample(soak, launcher, bus, out)
                finally:
                    if bus is not kept:
                        bus.close()
                _sample_process(soak, ROUTER, os.getpid())  # with no session of a route
                if progress:
                    print(route_line(len(soak.routes), soak.routes[-1]), flush=True)
                if launcher.failure is not None:
                    break  # the cell is going down
        finally:
            if kept is not None:
                kept.close()
    finally:
        stop.set()
        await cell_task
    return soak


def route_line(n: int, r: Route) -> str:
    """One line of the progress: route number, scene, outcome, cause, wall time, end."""
    cause = r.cause or "-"
    return (
        f"{n:>4}  {r.scene:<16} {r.outcome:<8} {cause:<28} {r.wall_s:8.1f} s  at {r.end_s:8.1f} s"
    )
