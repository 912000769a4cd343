"""`cableroute experiments`: the paper's Section VI sweeps on the simulated cell.

Configuration I: repulsive radius (falloff d_h) 5, 6, 7, 8, 9 cm, W_L = W_G = 0.5.
Configuration II: (W_L, W_G) = (1, 0), (0.7, 0.3), (0.5, 0.5), (0.3, 0.7), (0, 1), twice each.
Configuration III: Γ_min 5, 6.25, 7.5, 8.75, 10 cm twice each (the paper's five values; 10 cm =
2·d_h is no reshaping, its green path in Figure 9f), plus twice with reshaping off.
Plus the baseline (ref. [3], `local-only`) once on each configuration.
Every run is a whole route through the real services (`route_once`). The results table
(success, collisions, stuck, maximum bending strain, per run and summed) is printed and
written as Markdown and CSV, with one picture of the executed paths per configuration. A
run succeeds when the supervisor ends it routed and the simulated truth has every
intermediate clip holding the hose at the end (column `held`). The scenes are the shipped
ones unless --scenarios names a folder. Exit status: 0 the sweep ran (whatever the routes'
outcomes), 2 bad input, 3 a run could not run (its row says `error`; the rest are written).
"""

from __future__ import annotations

import argparse
import asyncio
import csv
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from services.commands.exit_codes import EXIT_BAD_INPUT, EXIT_CANNOT_RUN, EXIT_DONE, fail
from services.commands.outputs import output_folder
from services.commands.packaged import scenarios_dir
from services.commands.route import route_once
from services.commands.route_report import held_clips
from shared.abort_reasons import AbortReason
from shared.deployment.launcher import LaunchError
from shared.errors import BusError
from shared.messages import RouteSummary, SimTruth
from shared.scene import Scene, load_scene, parse_scene


@dataclass(frozen=True)
class Run:
    """One route of a sweep."""

    config: str
    label: str
    strategy: str
    field: dict[str, Any]


def sweep(repeats: int) -> list[Run]:
    """Every run of the paper's Section VI, in order."""
    runs = [
        Run("I", f"d_h {d:.2f} m", "field", {"falloff_m": d})
        for d in (0.05, 0.06, 0.07, 0.08, 0.09)
    ]
    for w_l, w_g in ((1.0, 0.0), (0.7, 0.3), (0.5, 0.5), (0.3, 0.7), (0.0, 1.0)):
        runs += [
            Run("II", f"W_L {w_l} W_G {w_g} #{k + 1}", "field", {"w_local": w_l, "w_global": w_g})
            for k in range(repeats)
        ]
    for g in (0.05, 0.0625, 0.075, 0.0875, 0.10):
        runs += [
            Run("III", f"Γ_min {g:.4f} m #{k + 1}", "field", {"reshape": True, "gamma_min_m": g})
            for k in range(repeats)
        ]
    runs += [
        Run("III", f"no reshaping #{k + 1}", "field", {"reshape": False}) for k in range(repeats)
    ]
    runs += [Run(c, "baseline (local only)", "local-only", {}) for c in ("I", "II", "III")]
    return runs


def _scene(base: Scene, field: dict[str, Any]) -> Scene:
    data = base.model_dump(mode="json")
    data["planner"]["field"].update(field)
    return parse_scene(data, "experiment")


Result = tuple[Run, RouteSummary | None, tuple[int, ...] | None]
CONFIGURATIONS = {"I": "config-1.yaml", "II": "config-2.yaml", "III": "config-3.yaml"}


def _row(run: Run, summary: RouteSummary | None, held: tuple[int, ...] | None) -> dict[str, Any]:
    if summary is None:
        return {
            "config": run.config,
            "run": run.label,
            "strategy": run.strategy,
            "outcome": "error",
            "reason": "failed to run",
            "success": 0,
            "collisions": 0,
            "stuck": 0,
            "clips": "",
            "held": "",
            "max_bending_strain": "",
            "steps": 0,
        }
    return {
        "config": run.config,
        "run": run.label,
        "strategy": run.strategy,
        "outcome": summary.outcome,
        "reason": summary.reason,
        "success": int(summary.outcome == "routed" and held == summary.clips_inserted),
        "collisions": summary.collisions,
        "stuck": int(summary.cause is AbortReason.PLANNER_STUCK),
        "clips": " ".join(map(str, summary.clips_inserted)),
        "held": "?" if held is None else " ".join(map(str, held)),
        "max_bending_strain": round(summary.max_bending_strain, 4),
        "steps": summary.steps,
    }


def _markdown(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| config | run | strategy | outcome | clips | held | collisions | stuck | max strain |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        outcome = r["outcome"] + (f" ({r['reason']})" if r["reason"] else "")
        lines.append(
            f"| {r['config']} | {r['run']} | {r['strategy']} | {outcome} | "
            f"{r['clips']} | {r['held']} | {r['collisions']} | {r['stuck']} | "
            f"{r['max_bending_strain']} |"
        )
    lines += [
        "",
        "| config | strategy | succeeded | collisions | stuck | runs |",
        "|---|---|---|---|---|---|",
    ]
    for config in ("I", "II", "III"):
        for strategy in ("field", "local-only"):
            part = [r for r in rows if r["config"] == config and r["strategy"] == strategy]
            if part:
                lines.append(
                    f"| {config} | {strategy} | {sum(r['success'] for r in part)} | "
                    f"{sum(r['collisions'] for r in part)} | {sum(r['stuck'] for r in part)} | "
                    f"{len(part)} |"
                )
    return "\n".join(lines) + "\n"


async def _run_all(
    runs: list[Run], scenes: dict[str, Scene], out: Path, timeout_s: float
) -> list[Result]:
    from tqdm import tqdm

    results: list[Result] = []
    bar = tqdm(total=len(runs), unit="route", file=sys.stderr, dynamic_ncols=True)
    succeeded = 0
    for k, run in enumerate(runs):
        bar.set_description_str(f"configuration {run.config}: {run.label}")
        scene = _scene(scenes[run.config], run.field)
        truth: SimTruth | None
        try:
            summary, truth = await route_once(
                scene,
                run.strategy,
                timeout_s=timeout_s,
                cell=f"exp{k}",
                env={"RECORDER_OUTPUT_DIR": str(out / "recordings")},
            )
        except (BusError, LaunchError, TimeoutError) as exc:
            bar.write(f"[{k + 1}/{len(runs)}] {run.config} {run.label}: failed to run: {exc}")
            results.append((run, None, None))
            bar.update(1)
            continue
        held = held_clips(scene, truth)
        succeeded += summary.outcome == "routed"
        bar.write(
            f"[{k + 1}/{len(runs)}] {run.config} {run.label}: {summary.outcome} "
            f"{summary.reason} (holding: {held})"
        )
        bar.set_postfix_str(f"routed {succeeded}/{k + 1}")
        bar.update(1)
        results.append((run, summary, held))
    bar.close()
    return results


def _pictures(results: list[Result], scenes: dict[str, Scene], out: Path) -> None:
    from services.commands.route_plot import plot_routes

    for config, scene in scenes.items():
        done = [(r.label, s) for r, s, _ in results if r.config == config and s is not None]
        if done:
            plot_routes(scene, done, str(out / f"config-{config}.png"))


def load_scenes(folder: Path | None) -> dict[str, Scene]:
    """The scene of every configuration, from `folder` (None: the shipped scenes)."""
    base = scenarios_dir() if folder is None else folder
    return {config: load_scene(base / name) for config, name in CONFIGURATIONS.items()}


def _run(args: argparse.Namespace) -> int:
    only = [c.strip() for c in args.only.split(",")] if args.only else list(CONFIGURATIONS)
    unknown = [c for c in only if c not in CONFIGURATIONS]
    if unknown:
        return fail("experiments", f"--only: {unknown} not among I, II, III", EXIT_BAD_INPUT)
    scenes = load_scenes(None if args.scenarios is None else Path(args.scenarios))
    out = output_folder(args.out)
    runs = [r for r in sweep(args.repeats) if r.config in only]
    results = asyncio.run(_run_all(runs, scenes, out, args.timeout_s))
    rows = [_row(r, s, held) for r, s, held in results]
    table = _markdown(rows)
    print(table)
    (out / "experiments.md").write_text(table)
    with (out / "experiments.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    _pictures(results, scenes, out)
    failed = sum(summary is None for _, summary, _ in results)
    if failed:
        return fail(
            "experiments", f"{failed} of {len(results)} runs failed to run", EXIT_CANNOT_RUN
        )
    return EXIT_DONE


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add `experiments`."""
    p = sub.add_parser("experiments", help="the paper's Section VI sweeps on the simulated cell")
    p.add_argument("--out", default="out/experiments", help="table, CSV and pictures go here")
    p.add_argument("--scenarios", help="folder of config-1..3.yaml (default: the shipped scenes)")
    p.add_argument("--repeats", type=int, default=2, help="runs per parameter value (paper: 2)")
    p.add_argument("--only", help="configurations to run, e.g. I,III")
    p.add_argument("--timeout-s", type=float, default=300.0)
    p.set_defaults(func=_run)
