"""Routes back to back in ONE simulated cell, watching every service for leaks and drift.

Brings the shipped simulated cell (deploy/graphs/sim.yaml) up once, built from `--scene`
(default deploy/scenarios/default.yaml), and routes on it again and again until
`--duration-s` or `--routes`. A simulated cell simulates the one scene it was built from
(`cableroute start` refuses any other), so of the `--scenes` folder (default
deploy/suites/public) only the scenes with the same world (cable, clips, obstacles) are
routed, in turn; their planner settings may differ. The cell's world is not reset between
routes: each route starts where the last one left the robot and the cable.

After every route it records the outcome, cause and wall time, and per service (and for
this process, which holds the cell's router): RSS (VmRSS, kB), open file descriptors and
threads from /proc; the recorder's largest lag over its last flush period (ms, its health)
and its file's size; the router's Zenoh sessions (its admin space). It prints a table and,
with `--json OUT`, writes every sample with the medians and the growth (soak_check in
services/commands): the least-squares slope over the second half, in % per hour of the
value after route 3. Exit status: 0 no checked series grew too fast, 1 one did, 2 bad
input, 3 the cell did not come up.

    .venv/bin/python benchmarks/soak.py --duration-s 3600 --json soak.json
"""

from __future__ import annotations

import argparse
import asyncio
import json
import statistics
import sys
import tempfile
from dataclasses import asdict
from pathlib import Path

from services.commands.packaged import default_graph
from services.commands.soak_check import MIN_ROUTES, growth, is_checked
from services.commands.soak_run import Soak, same_world_scenes, soak_cell
from shared.cell_config import load_cell
from shared.deployment.launcher import LaunchError
from shared.errors import BusError, ConfigError
from shared.logs import setup_logging
from shared.scene import load_scene

REPO = Path(__file__).resolve().parents[1]


def summary_rows(soak: Soak) -> list[dict[str, object]]:
    """Per series: first, after route 3, last, median, growth (%/h, None: too few routes or
    a baseline of 0) and, for a checked quantity, whether it failed."""
    rows: list[dict[str, object]] = []
    for name, samples in sorted(soak.series.items()):
        times = [t for t, _ in samples]
        values = [v for _, v in samples]
        row: dict[str, object] = {
            "series": name,
            "first": values[0],
            "after_3": values[2] if len(values) >= 3 else None,
            "last": values[-1],
            "median": statistics.median(values),
            "slope_pct_per_h": None,
            "failed": None,
        }
        if len(values) >= MIN_ROUTES and values[2] > 0:
            g = growth(times, values)
            row["slope_pct_per_h"] = g.slope_pct_per_h
            if is_checked(name):
                row["failed"] = g.failed
        rows.append(row)
    return rows


def _number(v: object) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "FAIL" if v else "ok"
    return f"{v:.1f}" if isinstance(v, float) else str(v)


def print_table(soak: Soak, rows: list[dict[str, object]]) -> None:
    """The per-series table, after the per-route lines."""
    walls = [r.wall_s for r in soak.routes]
    outcomes = {
        o: sum(r.outcome == o for r in soak.routes) for o in ("routed", "aborted", "failed")
    }
    print(
        f"\n{len(soak.routes)} routes, median wall {statistics.median(walls):.1f} s, "
        + ", ".join(f"{k} {v}" for k, v in outcomes.items())
        + f", restarts {sum(soak.restarts.values())}"
    )
    head = ("series", "first", "after 3", "last", "median", "%/h", "check")
    print(f"{head[0]:<28}" + "".join(f"{h:>12}" for h in head[1:]))
    for row in rows:
        cells = [row[k] for k in ("first", "after_3", "last", "median", "slope_pct_per_h")]
        print(
            f"{row['series']!s:<28}"
            + "".join(f"{_number(c):>12}" for c in cells)
            + f"{_number(row['failed']):>12}"
        )


def main(argv: list[str] | None = None) -> int:
    """Run the soak; exit 0 when every checked series stays under the growth limit."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scene", default=str(REPO / "deploy/scenarios/default.yaml"))
    p.add_argument("--scenes", default=str(REPO / "deploy/suites/public"))
    p.add_argument("--duration-s", type=float)
    p.add_argument("--routes", type=int)
    p.add_argument("--timeout-s", type=float, default=600.0, help="per route")
    p.add_argument("--json", help="write every sample, the medians and the growth here")
    p.add_argument(
        "--one-bus",
        action="store_true",
        help="route on one client session throughout (default: one per route, as `start`)",
    )
    p.add_argument("--out-dir", help="keep the recording and service logs here (default: none)")
    args = p.parse_args(argv)
    if args.duration_s is None and args.routes is None:
        p.error("give --duration-s or --routes")
    if args.routes is not None and args.routes < 1:
        p.error(f"--routes must be >= 1, got {args.routes}")
    setup_logging("soak", "WARNING", "text")
    graph = default_graph()
    try:
        scene = load_scene(args.scene, load_cell(graph.cell_file).board)
        scenes = same_world_scenes(scene, Path(args.scenes), graph.cell_file)
    except ConfigError as exc:
        print(f"soak: {exc}", file=sys.stderr)
        return 2
    print(
        f"routing {', '.join(s.name for s in scenes)} in turn in one cell built from {scene.name}"
    )
    with tempfile.TemporaryDirectory(prefix="cableroute-soak-") as tmp:
        out = Path(args.out_dir or tmp)
        out.mkdir(parents=True, exist_ok=True)
        try:
            soak = asyncio.run(
                soak_cell(
                    scene,
                    scenes,
                    routes=args.routes,
                    duration_s=args.duration_s,
                    timeout_s=args.timeout_s,
                    out=out,
                    one_bus=args.one_bus,
                )
            )
        except (LaunchError, BusError) as exc:
            print(f"soak: {exc} (service logs in {out / 'logs'})", file=sys.stderr)
            return 3
    rows = summary_rows(soak)
    print_table(soak, rows)
    if args.json:
        data = {"routes": [asdict(r) for r in soak.routes], "series": soak.series, "rows": rows}
        Path(args.json).write_text(json.dumps(data, indent=1))
    return 1 if any(row["failed"] for row in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
