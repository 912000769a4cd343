"""`cableroute suite DIR`: every scene of a folder as a whole route on the simulated cell.

Each scene (every `*.yaml`/`*.json` in DIR, sorted by name) is routed `--repeats` times
through the real services (`route_once`), `--workers` cells side by side, each on its own
router port and key prefix; or fanned out over a Ray cluster with `--ray ADDRESS` (the
`ray` extra). The table (`suite_table.py`) is printed and written to OUT as Markdown, CSV
and JSON, with one picture per route and a contact sheet of them all. Exit status: 0 every
route ran (whatever its outcome), 2 bad input, 3 a route could not run (its row says why;
the tables are still written).
"""

from __future__ import annotations

import argparse
import asyncio
import csv
import dataclasses
import importlib.util
import json
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from services.commands.cell_room import default_cell, refusal
from services.commands.exit_codes import EXIT_BAD_INPUT, EXIT_CANNOT_RUN, EXIT_DONE, fail
from services.commands.model_error import model_errors
from services.commands.outputs import output_folder
from services.commands.route import route_once
from services.commands.route_report import held_clips
from services.commands.suite_table import RouteRow, hose_name, markdown, summarise
from services.recorder.drivers.mcap_read import RecordingError
from shared import keys
from shared.bus import ZenohBus
from shared.bus_endpoints import Subscription
from shared.cell_config import CellConfig, load_cell
from shared.deployment.launcher import Launcher, LaunchError
from shared.errors import BusError, ConfigError, SceneError
from shared.messages import CollisionEvent, RouteSummary, SimTruth
from shared.scene import Scene, load_scene

READY_TIMEOUT_S = 120.0
"""How long a service of a suite's cell may take to come up: the simulated cell builds and
settles the hose before READY=1, which takes several times longer with cells side by side
on a loaded machine than the 30 s a lone `route` allows."""


@dataclass(frozen=True)
class Job:
    """One route of the suite: a scene and which repeat of it."""

    index: int
    name: str
    scene: Scene
    repeat: int
    recovery: bool = True


def scene_files(folder: Path) -> list[Path]:
    """The suite's scene files, sorted by name."""
    files = [p for p in folder.iterdir() if p.suffix in (".yaml", ".yml", ".json")]
    return sorted(files, key=lambda p: p.name)


def jobs_of(
    folder: Path, repeats: int, cell: CellConfig, recovery: Sequence[bool] = (True,)
) -> list[Job]:
    """Every route of the suite, placed in `cell`, once per `recovery` mode, repeats of a
    scene next to each other; SceneError names a bad scene file or one whose route would
    leave the workspace."""
    files = scene_files(folder)
    if not files:
        raise SceneError(f"{folder}: no scene files (*.yaml, *.json) in it")
    scenes = [(p.stem, load_scene(p, cell.board)) for p in files]
    for (_, scene), path in zip(scenes, files, strict=True):
        why = refusal(scene, cell)
        if why is not None:
            raise SceneError(f"{path}: refused in cell {cell.name}: {why}")
    runs = ((n, s, m, r) for m in recovery for n, s in scenes for r in range(repeats))
    return [
        Job(index=k, name=name, scene=scene, repeat=r + 1, recovery=mode)
        for k, (name, scene, mode, r) in enumerate(runs)
    ]


def row_of(
    job: Job,
    summary: RouteSummary | None,
    truth: SimTruth | None,
    collisions: Sequence[CollisionEvent],
    wall_s: float,
    error: str = "",
) -> RouteRow:
    """The table row of one route (`summary` None: it could not run, `error` says why)."""
    scene = job.scene
    failed = RouteRow(
        scene=job.name,
        repeat=job.repeat,
        hose=hose_name(scene.cable.youngs_modulus_pa),
        intermediate_clips=len(scene.clips) - 2,
        outcome="error",
        cause="could not run",
        reason=error,
        recovery=job.recovery,
        inserted=(),
        held=None,
        wall_s=wall_s,
    )
    if summary is None:
        return failed
    return dataclasses.replace(
        failed,
        outcome=summary.outcome,
        cause="" if summary.cause is None else summary.cause.name.lower(),
        reason=summary.reason,
        inserted=tuple(summary.clips_inserted),
        held=held_clips(scene, truth),
        collisions=tuple(f"{c.body}→{c.solid} {c.solid_index + 1}" for c in collisions),
        steps=summary.steps,
        recoveries={t.kind.value: (t.entered, t.recovered) for t in summary.recoveries},
        motion_s=summary.motion_s,
        compute_s=summary.compute_s,
        max_bending_strain=summary.max_bending_strain,
    )


@dataclass(frozen=True)
class Outcome:
    """A job and how its route ended (`summary` and `truth` None: it could not run)."""

    job: Job
    row: RouteRow
    summary: RouteSummary | None
    truth: SimTruth | None


async def route_job(job: Job, out: Path, timeout_s: float) -> Outcome:
    """Route one job on a cell of its own, its recording in out/recordings and its services'
    logs in out/logs/<cell>; never raises for a route that could not run."""
    seen: list[Subscription[CollisionEvent]] = []

    async def watch(launcher: Launcher, bus: ZenohBus) -> None:
        key = keys.topic("robot.collision").key(cell)
        seen.append(bus.subscribe(key, CollisionEvent, latest_only=False))

    cell = f"suite{job.index}"
    started = time.monotonic()
    try:
        summary, truth = await route_once(
            job.scene,
            "field",
            timeout_s=timeout_s,
            cell=cell,
            env={"RECORDER_OUTPUT_DIR": str(out / "recordings")},
            on_up=watch,
            log_dir=out / "logs" / cell,
            ready_timeout_s=READY_TIMEOUT_S,
            recovery=job.recovery,
        )
    except (BusError, LaunchError, TimeoutError, OSError) as exc:
        row = row_of(job, None, None, (), time.monotonic() - started, str(exc))
        return Outcome(job, row, None, None)
    collisions: list[CollisionEvent] = []
    for sub in seen:
        while (c := sub.try_recv()) is not None:
            collisions.append(c)
    row = row_of(job, summary, truth, collisions, time.monotonic() - started)
    return Outcome(job, dataclasses.replace(row, extra=model_error_of(out, cell)), summary, truth)


def model_error_of(out: Path, cell: str) -> dict[str, float]:
    """Median and worst, over the route's estimates made with the gripper holding the cable,
    of the model's largest distance from the simulated hose (m); {} without a recording."""
    files = sorted((out / "recordings").glob(f"{cell}_*.mcap"))
    if not files:
        return {}
    try:
        held = [e.max_m for e in model_errors(files[-1]) if e.gripper_holds]
    except RecordingError:
        return {}
    if not held:
        return {}
    return {"model_error_median_m": statistics.median(held), "model_error_max_m": max(held)}


async def run_local(
    jobs: Sequence[Job],
    workers: int,
    out: Path,
    timeout_s: float,
    done: Callable[[Outcome], None],
) -> list[Outcome]:
    """Every job, `workers` cells at a time; results in job order."""
    gate = asyncio.Semaphore(workers)

    async def one(job: Job) -> Outcome:
        async with gate:
            result = await route_job(job, out, timeout_s)
        done(result)
        return result

    return list(await asyncio.gather(*(one(j) for j in jobs)))


def run_ray(
    jobs: Sequence[Job],
    address: str,
    workers: int,
    out: Path,
    timeout_s: float,
    done: Callable[[Outcome], None],
) -> list[Outcome]:
    """Every job as a Ray task (one CPU each) on the cluster at `address` ("local": a
    Ray instance started here with `workers` CPUs); results in job order."""
    from services.commands.suite_ray import run_on_ray

    return run_on_ray(jobs, address, out, timeout_s, done, num_cpus=workers)


def write_outputs(out: Path, outcomes: Sequence[Outcome]) -> str:
    """The Markdown, CSV and JSON tables, the pictures and the contact sheet; returns the
    Markdown."""
    from services.commands.suite_sheet import contact_sheet, route_pictures

    rows = [o.row for o in outcomes]
    table = markdown(rows)
    (out / "suite.md").write_text(table, encoding="utf-8")
    flat = [r.flat() for r in rows]
    with (out / "suite.csv").open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(flat[0]))
        writer.writeheader()
        writer.writerows(flat)
    (out / "suite.json").write_text(
        json.dumps({"summary": summarise(rows), "routes": flat}, indent=1), encoding="utf-8"
    )
    pictures = route_pictures(out / "routes", outcomes)
    if pictures:
        contact_sheet(pictures, out / "contact-sheet.png")
    return table


def _progress(total: int) -> Callable[[Outcome], None]:
    from tqdm import tqdm

    bar = tqdm(total=total, unit="route", file=sys.stderr, dynamic_ncols=True)
    tally = {"ok": 0}

    def done(result: Outcome) -> None:
        row = result.row
        tally["ok"] += row.succeeded
        bar.set_postfix_str(f"succeeded {tally['ok']}/{bar.n + 1}, last {row.scene}: {row.outcome}")
        bar.update(1)
        if bar.n == total:
            bar.close()

    return done


def _usage_problem(args: argparse.Namespace) -> str | None:
    """What is wrong with the command line before anything is read (None: nothing)."""
    if not Path(args.folder).is_dir():
        return f"suite folder not found: {args.folder}"
    if args.workers < 1 or args.repeats < 1:
        return "--workers and --repeats must be at least 1"
    if args.ray and importlib.util.find_spec("ray") is None:
        return "--ray needs the ray extra: pip install 'cableroute[ray]'"
    return None


def _run(args: argparse.Namespace) -> int:
    folder = Path(args.folder)
    problem = _usage_problem(args)
    if problem is not None:
        return fail("suite", problem, EXIT_BAD_INPUT)
    try:
        cell = load_cell(Path(args.cell) if args.cell else default_cell())
        modes = {"on": (True,), "off": (False,), "both": (True, False)}[args.recovery]
        jobs = jobs_of(folder, args.repeats, cell, modes)
        out = output_folder(Path(args.out).resolve())
        output_folder(out / "recordings")
    except ConfigError as exc:  # a SceneError is one
        return fail("suite", exc, EXIT_BAD_INPUT)
    done = _progress(len(jobs))
    if args.ray:
        from services.commands.suite_ray import RayUnavailableError

        try:
            outcomes = run_ray(jobs, args.ray, args.workers, out, args.timeout_s, done)
        except RayUnavailableError as exc:
            return fail("suite", exc, EXIT_CANNOT_RUN)
    else:
        outcomes = asyncio.run(run_local(jobs, args.workers, out, args.timeout_s, done))
    print(write_outputs(out, outcomes))
    print(f"tables, pictures and recordings in {out}")
    failed = sum(o.summary is None for o in outcomes)
    if failed:
        why = f"{failed} of {len(outcomes)} routes could not run (their rows say why)"
        return fail("suite", why, EXIT_CANNOT_RUN)
    return EXIT_DONE


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add `suite`."""
    p = sub.add_parser("suite", help="route every scene of a folder on the simulated cell")
    p.add_argument("folder", help="a folder of scene files, e.g. deploy/suites/public")
    p.add_argument("--workers", type=int, default=1, help="cells side by side (default 1)")
    p.add_argument("--repeats", type=int, default=1, help="routes per scene (default 1)")
    p.add_argument(
        "--recovery",
        choices=("on", "off", "both"),
        default="on",
        help="route with recovery, without it (as the paper), or every scene both ways in "
        "this run (default on)",
    )
    p.add_argument(
        "--no-recovery",
        dest="recovery",
        action="store_const",
        const="off",
        help="the same as --recovery off",
    )
    p.add_argument("--out", default="out/suite", help="tables, pictures and recordings go here")
    p.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="run the routes on a Ray cluster (e.g. ray://head:10001, or 'local'); "
        "needs the ray extra",
    )
    p.add_argument("--timeout-s", type=float, default=600.0, help="per route")
    p.add_argument("--cell", help="the cell file placing the scenes (default the simulated cell's)")
    p.set_defaults(func=_run)
