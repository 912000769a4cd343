"""`cableroute scenes generate --seed S --count N --out DIR`: a suite of generated boards.

Draws and checks scenes with `scene_generator` in the cell of `--cell` (its workspace box
and board height; the palm's bottom from `cell_room.palm_bottom_m`), writes every
accepted board twice (`gen-S-KKK-soft.yaml`, `gen-S-KKK-pa12.yaml`: the same board with
each hose) in its board's frame with its pose and seed, and prints a Markdown report: the
rejections by reason and what the suite holds. Never overwrites a file (exit 2).
"""

from __future__ import annotations

import argparse
import collections
import itertools
import math
import sys
from pathlib import Path

import numpy as np
import yaml

from services.commands.cell_room import default_cell, generator_cell
from services.commands.exit_codes import EXIT_BAD_INPUT, EXIT_DONE, fail
from services.commands.outputs import output_folder
from services.commands.scene_checks import Problem, Reason
from services.commands.scene_draw import HOSES, Ranges, stand_in_route
from services.commands.scene_generator import GENERATOR, Candidate, Generation, generate
from shared.cell_config import load_cell
from shared.errors import ConfigError
from shared.scene import Generated, Obstacle, Scene, SceneFile


class _Dumper(yaml.SafeDumper):
    """YAML with vectors on one line (`position_m: [0.1, 0.0, 0.1]`), as the scenarios are."""


def _sequence(dumper: yaml.SafeDumper, data: list[object]) -> yaml.Node:
    flat = all(not isinstance(v, list | dict) for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flat)


_Dumper.add_representer(list, _sequence)
_HOSE_WORDS = {"soft": "the soft tube (E = 1e8 Pa)", "pa12": "the PA12 hose (E = 1e9 Pa)"}


def scene_file(candidate: Candidate, hose: str) -> SceneFile:
    """The file of `candidate` with `hose`: the board, its pose, its provenance."""
    scene = Scene.model_validate(candidate.hosed(hose).model_dump())
    generated = Generated(
        generator=GENERATOR,
        seed=candidate.seed,
        scene=candidate.index,
        attempt=candidate.attempt,
        hose=hose,
    )
    return SceneFile(scene=scene, board=candidate.pose, generated=generated)


def scene_file_text(candidate: Candidate, hose: str) -> str:
    """The YAML text written for `candidate` with `hose` (a comment, then the file)."""
    header = (
        f"# A generated board ({GENERATOR}): scene {candidate.index} of seed {candidate.seed} "
        f"(attempt {candidate.attempt}),\n# with {_HOSE_WORDS.get(hose, hose)}. Drawn in the "
        "board's frame (clip 1 at the origin);\n# `board` places it in the cell. SI units.\n"
    )
    body = yaml.dump(scene_file(candidate, hose).data(), Dumper=_Dumper, sort_keys=False)
    return header + body


def _turns_deg(scene: Scene) -> list[float]:
    return [
        math.degrees(abs(math.remainder(b.heading_rad - a.heading_rad, 2 * math.pi)))
        for a, b in itertools.pairwise(scene.clips)
    ]


def _slacks(scene: Scene) -> list[float]:
    return [
        (a.arc_to_next_m or 0.0) / math.dist(a.position_m, b.position_m) - 1.0
        for a, b in itertools.pairwise(scene.clips)
    ]


def _span(values: list[float], unit: str, scale: float = 1.0) -> str:
    if not values:
        return "none"
    lo, hi = min(values) * scale, max(values) * scale
    return f"{lo:.1f} to {hi:.1f} {unit} (median {float(np.median(values)) * scale:.1f})"


def _bins(values: list[float], edges: tuple[float, ...], unit: str) -> str:
    """How many values fall below each edge and past the last: "below 1 %: 3, 1 to 5 %: 7, …"."""
    counts = np.bincount(np.searchsorted(edges, values, side="right"), minlength=len(edges) + 1)
    names = [f"below {edges[0]:g} {unit}"]
    names += [f"{a:g} to {b:g} {unit}" for a, b in itertools.pairwise(edges)]
    names.append(f"{edges[-1]:g} {unit} and more")
    return ", ".join(f"{name}: {int(n)}" for name, n in zip(names, counts, strict=True))


def report(generation: Generation, command: str, palm_bottom_m: float) -> str:
    """The Markdown report of a generation: command, rejections, what the suite holds."""
    scenes = [c.board for c in generation.scenes]
    lines = [
        f"Command: `{command}` ({GENERATOR})",
        "",
        f"{len(scenes)} boards accepted of {generation.attempts} candidates drawn; each is "
        f"written with both hoses ({', '.join(h.name for h in HOSES)}): "
        f"{len(scenes) * len(HOSES)} scene files.",
        "",
        "| rejected because | candidates |",
        "|---|---|",
    ]
    for reason in Reason:
        lines.append(f"| {reason.value} | {generation.rejected.get(reason, 0)} |")
    clips = collections.Counter(len(s.clips) for s in scenes)
    drawn: collections.Counter[int] = collections.Counter()
    for c in generation.scenes:
        drawn[len(c.board.clips)] += c.attempt + 1
    obstacles = collections.Counter(len(s.obstacles) for s in scenes)
    rises = [_rise_m(s, o) for s in scenes for o in s.obstacles]
    slacks = [v for s in scenes for v in _slacks(s)]
    turns = [v for s in scenes for v in _turns_deg(s)]
    n_tall = sum(1 for rise in rises if rise > palm_bottom_m)
    lines += [
        "",
        "| clips per board | boards | candidates drawn for them |",
        "|---|---|---|",
        *(f"| {n} | {clips[n]} | {drawn[n]} |" for n in sorted(clips)),
        "",
        "| obstacles per board | boards |",
        "|---|---|",
        *(f"| {n} | {obstacles[n]} |" for n in sorted(obstacles)),
        "",
        f"- obstacles: {len(rises)}, of which {n_tall} taller than the palm's bottom (their "
        f"apex over {palm_bottom_m * 100:.0f} cm above the route beside them)",
        f"- obstacle apex above the route: {_span(rises, 'cm', 100)}",
        f"- obstacle radii: {_span([o.radius_m for s in scenes for o in s.obstacles], 'cm', 100)}",
        f"- span slack: {_span(slacks, '%', 100)}; spans by slack: "
        + _bins([100 * v for v in slacks], (1, 5, 10), "%"),
        f"- heading turn per span: {_span(turns, '°')}; spans by turn: "
        + _bins(turns, (15, 45), "°"),
        f"- clip heights: {_span([c.position_m[2] for s in scenes for c in s.clips], 'cm', 100)}",
        f"- hose length: {_span([s.cable.length_m for s in scenes], 'cm', 100)}",
    ]
    return "\n".join(lines) + "\n"


def _rise_m(scene: Scene, obstacle: Obstacle) -> float:
    """How far the obstacle's apex stands above the stand-in route where it passes closest
    (seen from above): what `scene_draw` drew it by."""
    route = stand_in_route(scene.clips)
    nearest = int(np.argmin(np.linalg.norm(route[:, :2] - np.array(obstacle.top_m[:2]), axis=1)))
    return obstacle.top_m[2] + obstacle.radius_m - float(route[nearest, 2])


def _progress(candidate: Candidate, problem: Problem | None) -> None:
    if problem is None:
        print(
            f"scene {candidate.index}: accepted attempt {candidate.attempt} "
            f"({len(candidate.board.clips)} clips, {len(candidate.board.obstacles)} obstacles)",
            file=sys.stderr,
            flush=True,
        )


def _generate(args: argparse.Namespace) -> int:
    try:
        cell = load_cell(Path(args.cell) if args.cell else default_cell())
    except ConfigError as exc:
        return fail("scenes generate", exc, EXIT_BAD_INPUT)
    out = Path(args.out)
    if args.seed < 0 or args.count < 1:
        return fail("scenes generate", "--seed must be >= 0 and --count >= 1", EXIT_BAD_INPUT)
    room = generator_cell(cell)
    names = [f"gen-{args.seed}-{k:03d}-{h.name}.yaml" for k in range(args.count) for h in HOSES]
    taken = [n for n in names if (out / n).exists()]
    if taken:
        why = f"{out / taken[0]} exists: a suite is never regenerated over (choose another --out)"
        return fail("scenes generate", why, EXIT_BAD_INPUT)
    try:
        generation = generate(args.seed, args.count, Ranges(), room, on_candidate=_progress)
        output_folder(out)
    except (ValueError, ConfigError) as exc:
        return fail("scenes generate", exc, EXIT_BAD_INPUT)
    for candidate in generation.scenes:
        for hose in HOSES:
            name = f"gen-{args.seed}-{candidate.index:03d}-{hose.name}.yaml"
            (out / name).write_text(scene_file_text(candidate, hose.name), encoding="utf-8")
    command = f"cableroute scenes generate --seed {args.seed} --count {args.count} --out {args.out}"
    if args.cell is not None:
        command += f" --cell {args.cell}"
    print(report(generation, command, room.palm_bottom_m))
    return EXIT_DONE


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add `scenes generate`."""
    p = sub.add_parser("scenes", help="generate suites of scenes")
    scenes = p.add_subparsers(dest="scenes_command", required=True, metavar="SUBCOMMAND")
    g = scenes.add_parser("generate", help="draw feasible boards from a seed into a folder")
    g.add_argument("--seed", type=int, required=True)
    g.add_argument("--count", type=int, required=True, help="boards (each with both hoses)")
    g.add_argument("--out", required=True, help="folder to write the scene files into")
    g.add_argument("--cell", help="cell file (default the simulated cell's, deploy/cells/sim.yaml)")
    g.set_defaults(func=_generate)
