"""Loop latency: a tactile frame published → the first motion request it caused, at the gateway.

Run: .venv/bin/python benchmarks/loop_latency.py [--routes N] [--scenario FILE] [--json OUT]

The whole graph runs on the simulated cell, each service its own process, all clients of one
Zenoh router (`route_once`, as `cableroute route` does), and routes the scenario `--routes`
times. This process listens beside it.

What caused a motion: the routing supervisor names, in every MotionRequest, the TactileFrame
(`tactile_seq`, the frame's `seq`) whose reading the motion is the first to act on: a step
(that reading → local shape → S_F from the shape estimator → a plan from the field planner),
an alignment, a final slide or the first clipping move. The latency of that pair is the robot
gateway's MotionOutcome for the motion (ACCEPTED or REJECTED, stamped with its
`time.time_ns()` once it has received and checked the request: an upper bound of the receipt)
minus the frame's `stamp_ns` (the tactile gateway's `time.time_ns()` at publishing). Every
process is on this host, so both stamps read the same clock. The kind of a motion is the
supervisor's last state transition before it (`RoutingEvent`); a pair with a GripperCommand
sent between frame and motion is counted apart as well ("fingers first"): the loop waited for
the fingers to move, not for data or computing.

Beside it, in the same run and under the same load: the bare Zenoh round trip, raw bytes put
from this process, echoed by a child process from its subscriber callback, received in this
process's callback (no asyncio, no codec on either side), one every `--ping-period-s` while
the routes run. A step is six messages through the router (the frame, the shape and plan
requests and their replies, the motion request; the outcome is stamped before it is sent), so
three round trips are its transport floor.

The stages of a step (medians) come from the stamps of what the services publish meanwhile:
the estimator republishes each request on receipt (`shape_estimator/estimate/in`) and each
estimate, the planner each plan. Targets (issue 22): p99 ≤ 20 ms. There is no older loop to
measure beside it: the threshold's reference is the round trip in this run.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import signal
import statistics
import struct
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import zenoh

from services.commands.route import route_once
from shared import keys
from shared.bus import ZenohBus
from shared.bus_endpoints import Subscription
from shared.deployment.launcher import Launcher
from shared.messages import (
    CableShape,
    CommandStatus,
    GripperCommand,
    MotionOutcome,
    MotionRequest,
    PlanResult,
    RoutingEvent,
    ShapeRequest,
    TactileFrame,
)
from shared.scene import load_scene
from shared.zenoh_config import client_config

SCRIPT = Path(__file__).resolve()
REPO = SCRIPT.parents[1]
CELL = "latency"
LIMIT_P99_MS = 20.0
DEPTH = 1 << 16  # every sample of a route is kept until the route ends
_STAMP = struct.Struct("<q")
_RECEIPT = {CommandStatus.ACCEPTED, CommandStatus.REJECTED}


@dataclass
class Pair:
    """A tactile frame and the first motion request it caused, with what lay between."""

    kind: str  # the supervisor's state when it sent the motion: moving, aligning, ...
    frame_ns: int
    request_ns: int
    ack_ns: int
    fingers_first: bool
    stages_ms: dict[str, float] = field(default_factory=dict)

    @property
    def latency_ms(self) -> float:
        """Frame published → the gateway's outcome for the motion, ms."""
        return (self.ack_ns - self.frame_ns) / 1e6


class Listener:
    """Every sample of the topics the pairing needs, drained as they come."""

    def __init__(self, bus: ZenohBus) -> None:
        self.subs: dict[str, Subscription[Any]] = {}
        self.got: dict[str, list[Any]] = {}
        self.tasks: list[asyncio.Task[None]] = []
        for name, model in (
            ("tactile.frame", TactileFrame),
            ("robot.cmd.motion", MotionRequest),
            ("robot.outcome", MotionOutcome),
            ("robot.cmd.gripper", GripperCommand),
            ("routing.event", RoutingEvent),
            ("shape.request.in", ShapeRequest),
            ("shape.estimate", CableShape),
            ("plan.result", PlanResult),
        ):
            sub = bus.subscribe(keys.topic(name).key(CELL), model, latest_only=False, depth=DEPTH)
            self.subs[name] = sub
            self.got[name] = []
            self.tasks.append(asyncio.create_task(self._drain(sub, self.got[name])))

    @staticmethod
    async def _drain(sub: Subscription[Any], into: list[Any]) -> None:
        async for msg in sub:
            into.append(msg)

    def stop(self) -> None:
        """Stop draining (the subscriptions close with the bus)."""
        for task in self.tasks:
            task.cancel()

    def pairs(self) -> list[Pair]:
        """Every motion request that names a frame, paired with it and its outcome."""
        frames = {f.seq: f.stamp_ns for f in self.got["tactile.frame"]}
        acks: dict[int, int] = {}
        for outcome in self.got["robot.outcome"]:
            if outcome.kind == "motion" and outcome.status in _RECEIPT:
                acks.setdefault(outcome.command_id, outcome.stamp_ns)
        events = sorted((e.stamp_ns, e.to_state) for e in self.got["routing.event"])
        grips = sorted(g.stamp_ns for g in self.got["robot.cmd.gripper"])
        shape_in = sorted(m.stamp_ns for m in self.got["shape.request.in"])
        shape_out = sorted(m.stamp_ns for m in self.got["shape.estimate"])
        plans = sorted(m.stamp_ns for m in self.got["plan.result"])
        out: list[Pair] = []
        for req in self.got["robot.cmd.motion"]:
            frame_ns = frames.get(req.tactile_seq) if req.tactile_seq is not None else None
            ack_ns = acks.get(req.motion_id)
            if frame_ns is None or ack_ns is None:
                continue
            before = [state for stamp, state in events if stamp <= req.stamp_ns]
            pair = Pair(
                kind=before[-1] if before else "?",
                frame_ns=frame_ns,
                request_ns=req.stamp_ns,
                ack_ns=ack_ns,
                fingers_first=any(frame_ns < g < req.stamp_ns for g in grips),
            )
            marks = [
                _last_between(shape_in, frame_ns, req.stamp_ns),
                _last_between(shape_out, frame_ns, req.stamp_ns),
                _last_between(plans, frame_ns, req.stamp_ns),
            ]
            if all(m is not None for m in marks):
                chain = [frame_ns, *(m for m in marks if m is not None), req.stamp_ns, ack_ns]
                for name, a, b in zip(STAGES, chain[:-1], chain[1:], strict=True):
                    pair.stages_ms[name] = (b - a) / 1e6
            out.append(pair)
        return out


STAGES = (
    "frame → estimator has the request",
    "estimate",
    "estimate → plan published",
    "plan → motion request sent",
    "motion request → gateway's outcome",
)


def _last_between(stamps: list[int], lo: int, hi: int) -> int | None:
    inside = [s for s in stamps if lo < s < hi]
    return inside[-1] if inside else None


class Pinger:
    """Bare Zenoh round trips to an echo process: raw puts, callbacks on both sides."""

    def __init__(self, endpoint: str, period_s: float) -> None:
        self.period_s = period_s
        self.rtt_ms: list[float] = []
        self._lock = threading.Lock()
        self._ping = keys.bench(CELL, "ping")
        self._pong = keys.bench(CELL, "pong")
        self._endpoint = endpoint
        self._session: zenoh.Session | None = None
        self._sub: zenoh.Subscriber[None] | None = None
        self._task: asyncio.Task[None] | None = None
        self._process: asyncio.subprocess.Process | None = None
        self._first = asyncio.Event()
        self._loop = asyncio.get_running_loop()

    def _on_pong(self, sample: zenoh.Sample) -> None:
        (sent,) = _STAMP.unpack(sample.payload.to_bytes())
        rtt = (time.perf_counter_ns() - sent) / 1e6
        with self._lock:
            self.rtt_ms.append(rtt)
        with contextlib.suppress(RuntimeError):
            self._loop.call_soon_threadsafe(self._first.set)

    async def start(self) -> None:
        """Open a session of its own, start the echo process, wait for its first answer."""
        session = await asyncio.to_thread(zenoh.open, client_config([self._endpoint]))
        self._session = session
        self._sub = session.declare_subscriber(self._pong, self._on_pong)
        self._process = await asyncio.create_subprocess_exec(
            sys.executable, str(SCRIPT), "--echo", self._endpoint
        )
        deadline = self._loop.time() + 60.0
        while not self._first.is_set():  # the echo's subscriber may not be declared yet
            if self._loop.time() > deadline:
                raise TimeoutError("the echo process did not answer within 60 s")
            self._put()
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._first.wait(), 0.2)
        with self._lock:
            self.rtt_ms.clear()  # the first answers include the echo's start-up
        self._task = asyncio.create_task(self._run())

    def _put(self) -> None:
        if self._session is not None:
            self._session.put(self._ping, _STAMP.pack(time.perf_counter_ns()))

    async def _run(self) -> None:
        deadline = self._loop.time()
        while True:
            self._put()
            deadline += self.period_s
            await asyncio.sleep(max(deadline - self._loop.time(), 0.0))

    async def stop(self) -> list[float]:
        """Stop pinging and the echo; the round trips measured, ms."""
        if self._task is not None:
            self._task.cancel()
        if self._sub is not None:
            self._sub.undeclare()  # type: ignore[no-untyped-call]
        if self._session is not None:
            self._session.close()  # type: ignore[no-untyped-call]
        if self._process is not None and self._process.returncode is None:
            self._process.terminate()
            await self._process.wait()
        with self._lock:
            return list(self.rtt_ms)


def echo(endpoint: str) -> None:
    """The echo process: every ping put back as a pong, from the subscriber callback."""
    session = zenoh.open(client_config([endpoint]))
    pong = keys.bench(CELL, "pong")

    def back(sample: zenoh.Sample) -> None:
        session.put(pong, sample.payload.to_bytes())

    sub = session.declare_subscriber(keys.bench(CELL, "ping"), back)
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    stop.wait()
    sub.undeclare()  # type: ignore[no-untyped-call]
    session.close()  # type: ignore[no-untyped-call]


@dataclass
class Run:
    """One route's pairs, round trips and outcome."""

    pairs: list[Pair]
    rtt_ms: list[float]
    outcome: str
    steps: int


async def one_route(args: argparse.Namespace, index: int) -> Run:
    """Route the scenario once with the listener and the pinger attached."""
    scene = load_scene(args.scenario)
    state: dict[str, Any] = {}

    async def attach(launcher: Launcher, bus: ZenohBus) -> None:
        state["listener"] = Listener(bus)
        pinger = Pinger(launcher.endpoint, args.ping_period_s)
        await pinger.start()
        state["pinger"] = pinger

    with tempfile.TemporaryDirectory(prefix="loop-latency-") as tmp:
        log_dir = None if args.log_dir is None else args.log_dir / f"route-{index}"
        try:
            summary, _ = await route_once(
                scene,
                "field",
                timeout_s=args.timeout_s,
                cell=CELL,
                env={"RECORDER_OUTPUT_DIR": tmp},
                on_up=attach,
                log_dir=log_dir,
                ready_timeout_s=args.ready_timeout_s,
            )
        finally:
            rtt = await state["pinger"].stop() if "pinger" in state else []
            listener: Listener | None = state.get("listener")
            if listener is not None:
                listener.stop()
    if listener is None:
        raise RuntimeError("the cell came up but the listener was never attached")
    return Run(listener.pairs(), rtt, summary.outcome, summary.steps)


def percentiles(values: list[float]) -> dict[str, float]:
    """n, p50, p99 and max of a sample (numpy's linear interpolation)."""
    if not values:
        return {"n": 0, "p50": float("nan"), "p99": float("nan"), "max": float("nan")}
    a = np.asarray(values)
    return {
        "n": len(values),
        "p50": float(np.percentile(a, 50)),
        "p99": float(np.percentile(a, 99)),
        "max": float(a.max()),
    }


def main() -> None:
    """Route, pair, print the table; with --json, write it too."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--echo", metavar="ENDPOINT", help=argparse.SUPPRESS)
    parser.add_argument("--routes", type=int, default=3, help="routes of the scenario")
    parser.add_argument(
        "--scenario", type=Path, default=REPO / "deploy" / "scenarios" / "default.yaml"
    )
    parser.add_argument("--ping-period-s", type=float, default=0.05)
    parser.add_argument("--timeout-s", type=float, default=600.0, help="per route")
    parser.add_argument("--ready-timeout-s", type=float, default=120.0, help="per service")
    parser.add_argument("--log-dir", type=Path, help="the services' logs (default: discarded)")
    parser.add_argument("--json", type=Path, metavar="OUT", help="also write the figures here")
    args = parser.parse_args()
    if args.echo is not None:
        echo(args.echo)
        return
    load_before = os.getloadavg()
    runs = [asyncio.run(one_route(args, i)) for i in range(args.routes)]
    report(args, runs, load_before)


def report(args: argparse.Namespace, runs: list[Run], load_before: tuple[float, ...]) -> None:
    """The table, and the JSON."""
    pairs = [p for r in runs for p in r.pairs]
    rtt = [t for r in runs for t in r.rtt_ms]
    groups: dict[str, Callable[[Pair], bool]] = {
        "all": lambda p: True,
        "no fingers first": lambda p: not p.fingers_first,
        "fingers first": lambda p: p.fingers_first,
        **{f"kind: {k}": (lambda p, k=k: p.kind == k) for k in sorted({p.kind for p in pairs})},
    }
    rows = {
        name: percentiles([p.latency_ms for p in pairs if keep(p)]) for name, keep in groups.items()
    }
    trip = percentiles(rtt)
    print(
        f"loop latency over {len(runs)} route(s) of {args.scenario.name} "
        f"({', '.join(f'{r.outcome} in {r.steps} steps' for r in runs)}); "
        f"load average {load_before[0]:.1f} → {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs"
    )
    print("frame published → the robot gateway's outcome for the first motion it caused, ms")
    print(f"{'':<28} {'n':>5} {'p50':>8} {'p99':>8} {'max':>8}")
    for name, row in [*rows.items(), ("bare Zenoh round trip", trip)]:
        print(f"{name:<28} {row['n']:>5} {row['p50']:>8.2f} {row['p99']:>8.2f} {row['max']:>8.2f}")
    steps = [p for p in pairs if p.stages_ms and not p.fingers_first]
    stages = {s: statistics.median(p.stages_ms[s] for p in steps) for s in STAGES} if steps else {}
    if stages:
        print(f"stages of a step, median ms over {len(steps)} (no fingers first):")
        for name, ms in stages.items():
            print(f"  {name:<38} {ms:>8.2f}")
    p99 = rows["all"]["p99"]
    threshold = {
        "name": "frame → motion request p99 (ms)",
        "value": p99,
        "limit": LIMIT_P99_MS,
        "met": bool(p99 <= LIMIT_P99_MS),
        "baseline": None,  # no older loop to run beside it
        "ratio_to_baseline": None,
        "ratio_to_round_trip_p99": p99 / trip["p99"] if trip["n"] else None,
    }
    print(
        f"threshold: {threshold['name']} {p99:.2f} ≤ {LIMIT_P99_MS:.0f}: "
        f"{'met' if threshold['met'] else 'NOT met'} "
        f"({threshold['ratio_to_round_trip_p99'] or float('nan'):.1f} × the round trip's p99)"
    )
    if args.json is not None:
        payload = {
            "benchmark": "loop_latency",
            "machine": {
                "load_average_before": list(load_before),
                "load_average": list(os.getloadavg()),
                "cpus": os.cpu_count(),
            },
            "scenario": args.scenario.name,
            "routes": [
                {"outcome": r.outcome, "steps": r.steps, "pairs": len(r.pairs)} for r in runs
            ],
            "latency_ms": rows,
            "round_trip_ms": trip,
            "step_stages_median_ms": stages,
            "pairs": [
                {
                    "kind": p.kind,
                    "fingers_first": p.fingers_first,
                    "latency_ms": p.latency_ms,
                    "request_sent_ms": (p.request_ns - p.frame_ns) / 1e6,
                    "stages_ms": p.stages_ms,
                }
                for p in pairs
            ],
            "thresholds": [threshold],
        }
        args.json.write_text(json.dumps(payload, indent=2) + "\n", encoding="utf-8")
        print(f"figures written to {args.json}")


if __name__ == "__main__":
    main()
