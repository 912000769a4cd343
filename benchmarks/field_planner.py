"""Field-planner speed: build the field, and plan one step, with 2, 10 and 50 obstructions.

Run: .venv/bin/python benchmarks/field_planner.py [--repeats N] [--json OUT]

The scene: the TCP at the origin heading +x, Δχ = 8 cm, a global shape S_F bending gently
to +y (W_L = W_G = 0.5), and the two obstacles of Configuration III on either side of the
way (reshaped, so the planner goes through between them). The other obstructions are
scattered, with a fixed seed, 15 to 50 cm from the TCP: a crowded cell, the same path for
every count. The TCP's arc on S_F is passed in (as the routing loop knows it), so the
closest-point search is not timed. Times are medians (and minima, less sensitive to a
busy machine) over the repeats, after a warm-up; "plan" is the whole `plan_step` (target,
field, planner, fit, goal poses, clearance). Targets: plan ≤ 2 ms with 10, and ≤ 1 ms
(issue 22). `--json OUT` writes the rows and the thresholds as well; the planner is the same
code as before issue 22's estimator work, so there is no older implementation to time beside
it and the thresholds' baseline is empty (docs/estimator-speed.md).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from services.field_planner import Obstruction, build_field, plan_step
from shared.curve import CableCurve
from shared.footprint import BodyStack
from shared.gripper import GripperGeometry
from shared.params import FieldParams

COUNTS = (2, 10, 50)
START = np.array([0.0, 0.0, 0.10])
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
LOOKAHEAD_M = 0.08


def scene(count: int, rng: np.random.Generator) -> list[Obstruction]:
    """Configuration III's pair plus count − 2 obstructions 15–50 cm away."""
    obs = [
        Obstruction(np.array([0.05, 0.035, 0.12]), 0.01),
        Obstruction(np.array([0.05, -0.035, 0.12]), 0.01),
    ]
    for _ in range(count - 2):
        angle = rng.uniform(-np.pi, np.pi)
        dist = rng.uniform(0.15, 0.5)
        top = [dist * np.cos(angle), dist * np.sin(angle), rng.uniform(0.08, 0.15)]
        obs.append(Obstruction(np.array(top), float(rng.uniform(0.005, 0.02))))
    return obs


def timings_ms(call: Callable[[], object], repeats: int) -> tuple[float, float]:
    """(median, min) wall time of call() in ms (time.perf_counter), after 10 warm-up calls."""
    for _ in range(10):
        call()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        call()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times), 1e3 * min(times)


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=300)
    parser.add_argument("--json", type=Path, metavar="OUT", help="also write the figures here")
    args = parser.parse_args()
    s = np.linspace(0.0, 0.3, 31)
    curve = CableCurve(np.column_stack([s, 0.3 * s**2, 0.10 - 0.05 * s]))
    params = FieldParams(gamma_min_m=0.005)
    gripper = GripperGeometry()
    rows = []
    for count in COUNTS:
        obs = scene(count, np.random.default_rng(7))
        target = np.array([LOOKAHEAD_M, 0.0, 0.09])

        def build(o: list[Obstruction] = obs, t: np.ndarray = target) -> object:
            return build_field(START, t, o, params, BodyStack.disc(0.01))

        def one(o: list[Obstruction] = obs) -> object:
            return plan_step(START, IDENTITY, LOOKAHEAD_M, curve, o, params, gripper, tcp_arc_m=0.0)

        result = plan_step(START, IDENTITY, LOOKAHEAD_M, curve, obs, params, gripper, tcp_arc_m=0.0)
        rows.append((count, timings_ms(build, args.repeats), timings_ms(one, args.repeats), result))
    base = rows[0][2][0]
    print(f"field planner, {args.repeats} runs each, ms; ratio = median plan / median plan with 2")
    print(
        f"{'obstructions':>12} {'build med':>10} {'build min':>10} {'plan med':>9} "
        f"{'plan min':>9} {'ratio':>6} {'steps':>6}  outcome"
    )
    for count, (b_med, b_min), (p_med, p_min), result in rows:
        print(
            f"{count:>12d} {b_med:>10.3f} {b_min:>10.3f} {p_med:>9.3f} {p_min:>9.3f} "
            f"{p_med / base:>6.2f} {result.n_steps:>6d}  {result.outcome} ({result.path_fit})"
        )
    plan_10 = next(p_med for count, _, (p_med, _), _ in rows if count == 10)
    limits = [_threshold("plan, 10 obstructions (ms)", plan_10, limit) for limit in (2.0, 1.0)]
    for t in limits:
        print(
            f"threshold: {t['name']} {t['value']:.3f} ≤ {t['limit']:.1f}: "
            f"{'met' if t['met'] else 'NOT met'}"
        )
    if args.json is not None:
        table = [
            {
                "obstructions": count,
                "build_ms": b_med,
                "build_min_ms": b_min,
                "plan_ms": p_med,
                "plan_min_ms": p_min,
                "ratio_to_2": p_med / base,
                "steps": result.n_steps,
                "outcome": str(result.outcome),
                "path_fit": result.path_fit,
            }
            for count, (b_med, b_min), (p_med, p_min), result in rows
        ]
        machine = {"load_average": list(os.getloadavg()), "cpus": os.cpu_count()}
        payload = {
            "benchmark": "field_planner",
            "machine": machine,
            "repeats": args.repeats,
            "rows": table,
            "thresholds": limits,
        }
        args.json.write_text(json.dumps(payload, indent=2) + "\n", encoding="utf-8")
        print(f"figures written to {args.json}")


def _threshold(name: str, value: float, limit: float) -> dict[str, Any]:
    """A threshold row; no baseline: the planner has no older implementation beside it."""
    return {
        "name": name,
        "value": value,
        "limit": limit,
        "met": value <= limit,
        "baseline": None,
        "ratio_to_baseline": None,
    }


if __name__ == "__main__":
    main()
