"""Simulated-cell speed: real-time factor with the gripper sliding along the hose.

Run: .venv/bin/python benchmarks/sim_cell.py [--repeats N] [--edges 80,60] [--sample-every K]

Scene: the paper's hose held straight between two clips 0.6 m apart. "slide": the
gripper pinches the hose with 1 N and slides 20 cm along it at 150 mm/s, the taxel image
read every 10 ms as the tactile driver would (SimWorld.step(10) + pad_forces()). The
baseline, in the same run: "hose alone", the same hose with no gripper in the model,
stepped for the same simulated time. Setup and the grasp are not timed. The real-time
factor is simulated time / elapsed time; "wall" uses time.perf_counter, "cpu" uses
time.process_time (MuJoCo runs on one thread, so cpu is the one-core figure and is less
sensitive to a busy machine). Medians and best over the repeats. Target: slide ≥ 2 at 80
edges.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import statistics
import time
from pathlib import Path

import numpy as np

from services.sim_cell.world import SimWorld
from shared.deployment.launcher import Launcher, running_cell
from shared.gripper import GripperGeometry
from shared.scene import Scene, parse_scene

SLIDE_M = 0.2
SPEED_M_S = 0.15
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def straight_scene() -> Scene:
    """The paper's hose, straight between clips at (0, 0, 0.2) and (0.6, 0, 0.2)."""
    cable = {
        "length_m": 0.73,
        "mass_kg": 0.018,
        "outer_diameter_m": 0.008,
        "inner_diameter_m": 0.006,
        "youngs_modulus_pa": 1.0e9,
    }
    clip = {"heading_rad": 0.0, "radius_m": 0.015}
    return parse_scene(
        {
            "cable": cable,
            "clips": [
                {**clip, "position_m": [0.0, 0.0, 0.2], "arc_to_next_m": 0.6},
                {**clip, "position_m": [0.6, 0.0, 0.2]},
            ],
        }
    )


def _run_moves(world: SimWorld) -> None:
    while not world.motion_done:
        world.step(10)


def slide_once(n_edges: int, sample_every: int) -> tuple[float, float, float]:
    """(wall RTF, cpu RTF, lowest 10 ms pad force in N) of one timed 20 cm slide."""
    world = SimWorld(
        straight_scene(),
        GripperGeometry(),
        rng=None,
        n_edges=n_edges,
        tcp_start_m=(0.15, 0, 0.26),
        sample_every_steps=sample_every,
    )
    point, _ = world.hose_point(0.155)
    world.move_linear(point + np.array([0.0, 0.0, 0.04]), IDENTITY, SPEED_M_S)
    world.move_linear(point, IDENTITY, 0.1)
    _run_moves(world)
    world.set_gripper(pinch_force_n=1.0)
    world.step(300)
    world.pad_forces(reset=True)
    world.move_linear(point + np.array([SLIDE_M, 0.0, 0.0]), IDENTITY, SPEED_M_S)
    t0, wall0, cpu0 = world.time_s, time.perf_counter(), time.process_time()
    weakest = np.inf
    while not world.motion_done:
        world.step(10)
        weakest = min(weakest, float(world.pad_forces(reset=True).sum(axis=(1, 2)).min()))
    sim_s = world.time_s - t0
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    return sim_s / wall, sim_s / cpu, weakest


def hose_alone_once(n_edges: int) -> tuple[float, float]:
    """(wall RTF, cpu RTF) of the hose alone (no gripper) over the slide's simulated time."""
    world = SimWorld(straight_scene(), None, rng=None, n_edges=n_edges, settle_s=0.5)
    steps = round(SLIDE_M / SPEED_M_S / world.timestep_s)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    for _ in range(steps // 10):
        world.step(10)
    sim_s = (steps // 10) * 10 * world.timestep_s
    return sim_s / (time.perf_counter() - wall0), sim_s / (time.process_time() - cpu0)


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of a process so far (from /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


async def _gateways_cpu(seconds: float, scene_file: Path) -> list[tuple[str, float]]:
    """CPU share of the sim cell and both gateways, running as services for `seconds`."""
    from services.commands.packaged import default_graph

    names = ("sim_cell", "tactile_gateway", "robot_gateway")
    env = {"CABLEROUTE_SCENE_FILE": str(scene_file)}
    async with running_cell(
        [default_graph().service(n) for n in names], cell="bench", extra_env=env
    ) as launcher:
        return await _measure(launcher, names, seconds)


async def _measure(
    launcher: Launcher, names: tuple[str, ...], seconds: float
) -> list[tuple[str, float]]:
    """CPU share of each named child over `seconds` of running."""
    pids = {}
    for n in names:
        proc = launcher.children[n].process
        if proc is None:
            raise RuntimeError(f"{n} did not start")
        pids[n] = proc.pid
    start = {n: _cpu_s(p) for n, p in pids.items()}
    t0 = time.perf_counter()
    await asyncio.sleep(seconds)  # the measurement window
    wall = time.perf_counter() - t0
    return [(n, (_cpu_s(p) - start[n]) / wall) for n, p in pids.items()]


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--edges", default="80,60", help="comma-separated hose edge counts")
    parser.add_argument(
        "--sample-every", type=int, default=2, help="SimWorld sample_every_steps (contacts)"
    )
    parser.add_argument(
        "--gateways-s",
        type=float,
        default=10.0,
        help="seconds to run sim cell + gateways as services for their CPU share (0: skip)",
    )
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error("--repeats must be >= 1")
    edges = [int(e) for e in args.edges.split(",")]
    header = (
        f"{'edges':>5} {'case':<11} {'RTF wall med':>12} {'best':>6} "
        f"{'RTF cpu med':>11} {'best':>6} {'vs hose alone (cpu)':>20}"
    )
    lines = [header, "-" * len(header)]
    for n in edges:
        base = [hose_alone_once(n) for _ in range(args.repeats)]
        slide = [slide_once(n, args.sample_every) for _ in range(args.repeats)]
        base_cpu = statistics.median(b[1] for b in base)
        slide_cpu = statistics.median(s[1] for s in slide)
        lines.append(
            f"{n:>5} {'hose alone':<11} {statistics.median(b[0] for b in base):>12.2f} "
            f"{max(b[0] for b in base):>6.2f} {base_cpu:>11.2f} {max(b[1] for b in base):>6.2f} "
            f"{1.0:>20.2f}"
        )
        lines.append(
            f"{n:>5} {'slide':<11} {statistics.median(s[0] for s in slide):>12.2f} "
            f"{max(s[0] for s in slide):>6.2f} {slide_cpu:>11.2f} "
            f"{max(s[1] for s in slide):>6.2f} {slide_cpu / base_cpu:>20.2f}"
        )
        lines.append(
            f"{'':>5} {'':<11} lowest 10 ms pad force while sliding: "
            f"{min(s[2] for s in slide):.2f} N (pinch 1 N)"
        )
    if args.gateways_s > 0:
        scene_file = Path(__file__).resolve().parents[1] / "deploy" / "scenarios" / "default.yaml"
        shares = asyncio.run(_gateways_cpu(args.gateways_s, scene_file))
        lines.append("")
        lines.append(f"CPU share as services over {args.gateways_s:.0f} s (1.00 = one core):")
        lines += [f"  {name:<16} {share:5.2f}" for name, share in shares]
    load = os.getloadavg()[0]
    lines.append(f"load average (1 min) {load:.1f} on {os.cpu_count()} CPUs at the end of the run")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
