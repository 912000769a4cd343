"""Shape-estimator speed: the fast (Newton) solver against the paper's explicit-Euler baseline.

Run: .venv/bin/python benchmarks/shape_estimator.py [--repeats N] [--euler-repeats N]
     [--baseline REV] [--json OUT]

The four scenes of the solver-agreement tests, on the paper's hose (0.73 m, 18 g, 8/6 mm,
E = 1e9 Pa): two clips; three clips with the middle one 4 cm to the side; four clips 20 cm
apart, fully routed; the gripper raised 8.5 cm mid-way between the two end clips. For
n = 19, 50 and 200 every scene is estimated with both solvers from the same Algorithm-1
initial guess. "fast" and "Euler" time the solve alone (`solve_newton`, `solve_euler`) from
that same start, wall clock by time.perf_counter after a warm-up: the median over the scenes
of each scene's median (min in brackets, less sensitive to a busy machine). "full" times the
whole cold `estimate_shape` call (checks, layout, initial guess, solve, reactions; S_F is
built lazily and not timed); "warm" is the in-loop case, the whole call for the gripper scene
warm-started from the estimate before the TCP slid 1 cm along the cable and rose 2 mm. Euler
runs fewer repeats (it takes seconds; one per scene at n = 200); the table says how many.
"max gap" is the largest distance between the two solvers' rest nodes over the scenes.

Today's code is measured in the same process as the baseline of every threshold: "ref" is
the reference Newton solver (newton_reference.py, the solver before the fused kernel) on the
same inputs, and "warm base" the same warm request made by `estimate_shape` as it is at the
git revision `--baseline` (default main; benchmarks/baseline.py imports that revision beside
this one). Each repeat calls the new code and its baseline back to back, so both see the same
load; "×" is baseline / new; "ref gap" the largest node distance between them. Targets:
n = 19 fast ≤ 2 ms and ≥ 100× faster than Euler; n = 200 fast ≤ 20 ms; cost about linear in
n; the warm in-loop request at n = 19 ≤ 1 ms (docs/estimator-speed.md). "warm cpu" is that
request's median CPU time of this thread (time.thread_time), which preemption on a busy
machine does not inflate; it is reported beside the wall-clock median, the figure the target
is set on.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from services.shape_estimator import estimate as estimate_module
from services.shape_estimator.estimate import ShapeEstimate, TcpHold, estimate_shape
from services.shape_estimator.euler import solve_euler
from services.shape_estimator.holds import layout_nodes
from services.shape_estimator.initial_guess import initial_nodes
from services.shape_estimator.model import BoolArray, CableModel, SolveResult
from services.shape_estimator.newton import solve_newton
from services.shape_estimator.newton_reference import solve_newton_reference
from shared.params import ShapeParams
from shared.scene import Scene, parse_scene

if not __package__:  # run as a script: the repository, not benchmarks/, makes `benchmarks`
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.baseline import BaselineError, baseline_module

LINKS = (19, 50, 200)
DENSITY_KG_M = 0.018 / 0.73
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def _hose(length_m: float) -> dict[str, Any]:
    return {
        "length_m": length_m,
        "mass_kg": DENSITY_KG_M * length_m,
        "outer_diameter_m": 0.008,
        "inner_diameter_m": 0.006,
        "youngs_modulus_pa": 1.0e9,
        "first_clip_arc_m": 0.005,
    }


def _clip(x: float, y: float, arc: float | None = None) -> dict[str, Any]:
    out: dict[str, Any] = {"position_m": [x, y, 0.1], "heading_rad": 0.0, "radius_m": 0.015}
    if arc is not None:
        out["arc_to_next_m"] = arc
    return out


FOUR = parse_scene(
    {
        "cable": _hose(0.73),
        "clips": [_clip(0.3, 0, 0.21), _clip(0.5, 0.03, 0.21), _clip(0.7, 0, 0.21), _clip(0.9, 0)],
    }
)
THREE = parse_scene(
    {"cable": _hose(0.73), "clips": [_clip(0.3, 0, 0.21), _clip(0.5, 0.04, 0.21), _clip(0.7, 0)]}
)
RAISED = TcpHold(np.array([0.6, 0.0, 0.185]), IDENTITY, 0.315)
BEFORE = TcpHold(np.array([0.59, 0.0, 0.183]), IDENTITY, 0.305)
SCENES: dict[str, tuple[Scene, list[int], TcpHold | None]] = {
    "two clips": (FOUR, [0, 3], None),
    "three clips, offset": (THREE, [0, 1, 2], None),
    "gripper raised": (FOUR, [0, 3], RAISED),
    "four clips": (FOUR, [0, 1, 2, 3], None),
}


def timings_ms(call: Callable[[], object], repeats: int, warmup: int) -> tuple[float, float]:
    """(median, min) wall time of call() in ms, after `warmup` calls."""
    return paired_ms([call], repeats, warmup)[0][:2]


def paired_ms(
    calls: list[Callable[[], object]], repeats: int, warmup: int
) -> list[tuple[float, float, float]]:
    """(median, min, median CPU) ms of each call, the calls made back to back every repeat.

    Wall time by time.perf_counter; CPU time of this thread by time.thread_time, which a
    busy machine's preemptions do not inflate.
    """
    for _ in range(warmup):
        for call in calls:
            call()
    wall: list[list[float]] = [[] for _ in calls]
    cpu: list[list[float]] = [[] for _ in calls]
    for _ in range(repeats):
        for call, w, c in zip(calls, wall, cpu, strict=True):
            c0 = time.thread_time()
            t0 = time.perf_counter()
            call()
            w.append(time.perf_counter() - t0)
            c.append(time.thread_time() - c0)
    return [
        (1e3 * statistics.median(w), 1e3 * min(w), 1e3 * statistics.median(c))
        for w, c in zip(wall, cpu, strict=True)
    ]


@dataclass(frozen=True)
class Problem:
    """One scene's model, held nodes and Algorithm-1 start, as `estimate_shape` builds them."""

    model: CableModel
    held: BoolArray
    start: np.ndarray


def problem(scene: Scene, clipped: list[int], tcp: TcpHold | None, params: ShapeParams) -> Problem:
    """The solver input of estimate_shape (built with its private helpers: a benchmark only)."""
    holds = estimate_module._holds(scene, clipped, tcp)
    layout = layout_nodes(holds, scene.cable.length_m, params.n_links)
    model = CableModel.from_node_arcs(
        scene.cable,
        layout.node_arcs_m,
        layout.held_links_mask(),
        damping_n_s_per_m=params.damping_n_s_per_m,
    )
    start = initial_nodes(holds, layout, scene.cable.length_m, params.spline_points)
    return Problem(model, layout.held_mask(), start)


def _gap_m(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.linalg.norm(a - b, axis=1)))


def row(n_links: int, repeats: int, euler_repeats: int, base: ModuleType) -> dict[str, float]:
    """Timings and agreement for one n over the four scenes."""
    params = ShapeParams(n_links=n_links)
    solve_med: list[float] = []
    solve_min: list[float] = []
    ref_med: list[float] = []
    full_med: list[float] = []
    euler_med: list[float] = []
    gaps: list[float] = []
    ref_gaps: list[float] = []
    iters: list[int] = []
    steps: list[int] = []
    for scene, clipped, tcp in SCENES.values():
        p = problem(scene, clipped, tcp, params)

        def run_fast(q: Problem = p) -> SolveResult:
            return solve_newton(q.model, q.start, q.held)

        def run_ref(q: Problem = p) -> SolveResult:
            return solve_newton_reference(q.model, q.start, q.held)

        def run_full(
            s: Scene = scene, c: list[int] = clipped, t: TcpHold | None = tcp
        ) -> ShapeEstimate:
            return estimate_shape(s, c, t, params)

        euler: list[SolveResult] = []

        def run_euler(q: Problem = p, out: list[SolveResult] = euler) -> None:
            out.append(solve_euler(q.model, q.start, q.held))

        (med, low, _), (ref, _, _) = paired_ms([run_fast, run_ref], repeats, 5)
        solve_med.append(med)
        solve_min.append(low)
        ref_med.append(ref)
        full_med.append(timings_ms(run_full, repeats, 5)[0])
        euler_med.append(timings_ms(run_euler, euler_repeats, 0)[0])
        fast = run_fast()
        if not (fast.converged and euler[-1].converged):
            raise SystemExit(f"n = {n_links}: a solver did not converge")
        gaps.append(_gap_m(fast.nodes_m, euler[-1].nodes_m))
        ref_gaps.append(_gap_m(fast.nodes_m, run_ref().nodes_m))
        iters.append(fast.iterations)
        steps.append(euler[-1].iterations)
    before = estimate_shape(FOUR, [0, 3], BEFORE, params)
    nodes, arcs = before.nodes_m, before.node_arcs_m

    def warm() -> ShapeEstimate:
        return estimate_shape(
            FOUR, [0, 3], RAISED, params, warm_start_m=nodes, warm_start_arcs_m=arcs
        )

    def warm_ref() -> ShapeEstimate:
        estimate: ShapeEstimate = base.estimate_shape(
            FOUR, [0, 3], RAISED, params, warm_start_m=nodes, warm_start_arcs_m=arcs
        )
        return estimate

    try:
        warm_ref()
    except (AttributeError, TypeError) as exc:  # the revision's interface is not this one's
        raise SystemExit(f"the baseline's estimate_shape takes other arguments: {exc}") from None
    (warm_med, warm_min, warm_cpu), (warm_ref_med, _, warm_ref_cpu) = paired_ms(
        [warm, warm_ref], repeats, 5
    )
    ref_gaps.append(_gap_m(warm().nodes_m, warm_ref().nodes_m))
    fast_all = statistics.median(solve_med)
    euler_all = statistics.median(euler_med)
    return {
        "n": n_links,
        "fast_ms": fast_all,
        "fast_min_ms": statistics.median(solve_min),
        "fast_worst_ms": max(solve_med),
        "reference_ms": statistics.median(ref_med),
        "full_ms": statistics.median(full_med),
        "warm_ms": warm_med,
        "warm_min_ms": warm_min,
        "warm_reference_ms": warm_ref_med,
        "warm_cpu_ms": warm_cpu,
        "warm_reference_cpu_ms": warm_ref_cpu,
        "euler_ms": euler_all,
        "euler_repeats": euler_repeats,
        "ratio": euler_all / fast_all,
        "gap_mm": 1e3 * max(gaps),
        "reference_gap_m": max(ref_gaps),
        "iterations": max(iters),
        "steps": statistics.median(steps),
    }


def main() -> None:
    """Print the tables; with --json, write them too."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=51, help="fast-solver repeats per scene")
    parser.add_argument(
        "--euler-repeats", type=int, default=3, help="Euler repeats per scene at n = 19 and 50"
    )
    parser.add_argument(
        "--baseline", default="main", metavar="REV", help="git revision of today's code"
    )
    parser.add_argument("--json", type=Path, metavar="OUT", help="also write the figures here")
    args = parser.parse_args()
    try:
        base = baseline_module(args.baseline, "services.shape_estimator.estimate")
    except BaselineError as exc:
        raise SystemExit(f"--baseline {args.baseline}: {exc}") from None
    print(
        f"{'n':>4} | {'fast ms (min)':>14} | {'worst':>6} | {'ref ms':>7} {'×':>5} | "
        f"{'full ms':>7} | {'warm ms':>7} {'cpu':>5} | {'warm base':>9} {'×':>5} | "
        f"{'Euler ms':>9} {'(reps)':>6} | {'ratio':>6} | {'max gap mm':>10} | "
        f"{'ref gap m':>9} | {'Newton it.':>10} | {'Euler steps':>11}"
    )
    print("-" * 150)
    rows = []
    for n in LINKS:
        euler_repeats = args.euler_repeats if n < 200 else 1  # n = 200: one run per scene
        r = row(n, args.repeats, euler_repeats, base)
        rows.append(r)
        print(
            f"{n:>4} | {r['fast_ms']:>6.2f} ({r['fast_min_ms']:>5.2f}) | "
            f"{r['fast_worst_ms']:>6.2f} | {r['reference_ms']:>7.2f} "
            f"{r['reference_ms'] / r['fast_ms']:>5.2f} | {r['full_ms']:>7.2f} | "
            f"{r['warm_ms']:>7.2f} {r['warm_cpu_ms']:>5.2f} | {r['warm_reference_ms']:>9.2f} "
            f"{r['warm_reference_ms'] / r['warm_ms']:>5.2f} | {r['euler_ms']:>9.0f} "
            f"{f'({euler_repeats})':>6} | {r['ratio']:>6.0f} | {r['gap_mm']:>10.2e} | "
            f"{r['reference_gap_m']:>9.1e} | {r['iterations']:>10.0f} | {r['steps']:>11.0f}"
        )
    print(
        "fast, Euler: the solve alone from the same Algorithm-1 start, median over the 4 scenes "
        "of each scene's median (min in brackets); worst: slowest scene; ref: the reference "
        "Newton (today's solver) on the same inputs, × = ref / fast; full: the whole "
        "estimate_shape call, cold; warm: the whole call for the gripper scene warm-started "
        f"after a 1 cm slide (cpu: its CPU time), warm base: the same at {args.baseline}; "
        "ratio = Euler / "
        "fast; gap: largest node distance between the two rest shapes (ref gap: fast vs ref)"
    )
    print()
    print(
        "routing sequence: clips 1, 2 and 4 clipped, the gripper sliding from clip 2 towards "
        "clip 4 in 1 cm steps (15 requests), each request cold or warm-started from the last"
    )
    print(f"{'n':>4} | {'cold ms':>8} | {'cold it.':>8} | {'warm ms':>8} | {'warm it.':>8}")
    sequences = []
    for n in LINKS:
        r = sequence(n, max(1, args.repeats // 10))
        sequences.append({"n": n, **r})
        print(
            f"{n:>4} | {r['cold_ms']:>8.2f} | {r['cold_it']:>8.1f} | {r['warm_ms']:>8.2f} | "
            f"{r['warm_it']:>8.1f}"
        )
    print("ms: median per request (whole estimate_shape call); it.: mean Newton iterations")
    by_n = {int(r["n"]): r for r in rows}
    limits = [
        threshold(
            "warm in-loop request, n = 19 (ms)",
            by_n[19]["warm_ms"],
            1.0,
            by_n[19]["warm_reference_ms"],
        ),
        threshold(
            "warm in-loop request, n = 19 (CPU ms)",
            by_n[19]["warm_cpu_ms"],
            1.0,
            by_n[19]["warm_reference_cpu_ms"],
        ),
        threshold("fast solve, n = 19 (ms)", by_n[19]["fast_ms"], 2.0, by_n[19]["reference_ms"]),
        threshold(
            "fast solve, n = 200 (ms)", by_n[200]["fast_ms"], 20.0, by_n[200]["reference_ms"]
        ),
        threshold(
            "Euler / fast, n = 19",
            by_n[19]["ratio"],
            100.0,
            by_n[19]["euler_ms"] / by_n[19]["reference_ms"],
            higher_is_better=True,
        ),
    ]
    print()
    print(
        f"thresholds (baseline: today's code in this process, {args.baseline} for the warm "
        "request, the reference solver for the solve; × = baseline / new)"
    )
    for t in limits:
        print(
            f"  {t['name']:<36} {t['value']:>9.3f}  limit {t['limit']:>6.1f}  "
            f"{'met' if t['met'] else 'NOT met':<7}  baseline {t['baseline']:>9.3f}  "
            f"× {t['ratio_to_baseline']:.2f}"
        )
    if args.json is not None:
        figures = {
            "repeats": args.repeats,
            "baseline": args.baseline,
            "rows": rows,
            "sequence": sequences,
        }
        write_json(args.json, {**figures, "thresholds": limits})


def threshold(
    name: str, value: float, limit: float, baseline: float, *, higher_is_better: bool = False
) -> dict[str, Any]:
    """One threshold: the figure against its limit, and baseline / value (× today's code)."""
    met = value >= limit if higher_is_better else value <= limit
    ratio = value / baseline if higher_is_better else baseline / value
    return {
        "name": name,
        "value": value,
        "limit": limit,
        "met": bool(met),
        "baseline": baseline,
        "ratio_to_baseline": ratio,
    }


def write_json(path: Path, figures: dict[str, Any]) -> None:
    """The figures, with the load averages (1, 5, 15 min) and CPU count they were taken at."""
    machine = {"load_average": list(os.getloadavg()), "cpus": os.cpu_count()}
    payload = {"benchmark": "shape_estimator", "machine": machine, **figures}
    path.write_text(json.dumps(payload, indent=2) + "\n", encoding="utf-8")
    print(f"figures written to {path}")


def _sequence_requests() -> list[TcpHold]:
    p2 = np.array(FOUR.clips[1].position_m)
    way = np.array([1.0, -0.15, 0.0]) / np.hypot(1.0, 0.15)
    out = []
    for s_bar in np.arange(0.04, 0.19, 0.01):
        pos = p2 + 0.96 * s_bar * way + np.array([0.0, 0.0, 0.01 * np.sin(20 * s_bar)])
        yaw = float(np.arctan2(way[1], way[0]) + 0.05 * np.sin(30 * s_bar))
        pitch = -0.05  # yaw about z, then pitch about the new y: the x axis tilts 3° up
        quat = np.array(
            [
                np.cos(yaw / 2) * np.cos(pitch / 2),
                -np.sin(yaw / 2) * np.sin(pitch / 2),
                np.cos(yaw / 2) * np.sin(pitch / 2),
                np.sin(yaw / 2) * np.cos(pitch / 2),
            ]
        )
        out.append(TcpHold(pos, quat, float(s_bar)))
    return out


def sequence(n_links: int, repeats: int) -> dict[str, float]:
    """The in-loop case: consecutive requests along the route, cold and warm-started."""
    params = ShapeParams(n_links=n_links)
    requests = _sequence_requests()
    cold_t: list[float] = []
    warm_t: list[float] = []
    cold_it: list[int] = []
    warm_it: list[int] = []
    for _ in range(repeats):
        previous: ShapeEstimate | None = None
        for tcp in requests:
            t0 = time.perf_counter()
            cold = estimate_shape(FOUR, [0, 1, 3], tcp, params)
            cold_t.append(time.perf_counter() - t0)
            cold_it.append(cold.iterations)
            if previous is None:
                previous = cold
                continue
            t0 = time.perf_counter()
            warm = estimate_shape(
                FOUR,
                [0, 1, 3],
                tcp,
                params,
                warm_start_m=previous.nodes_m,
                warm_start_arcs_m=previous.node_arcs_m,
            )
            warm_t.append(time.perf_counter() - t0)
            warm_it.append(warm.iterations)
            previous = warm
    return {
        "cold_ms": 1e3 * statistics.median(cold_t),
        "cold_it": statistics.mean(cold_it),
        "warm_ms": 1e3 * statistics.median(warm_t),
        "warm_it": statistics.mean(warm_it),
    }


if __name__ == "__main__":
    main()
