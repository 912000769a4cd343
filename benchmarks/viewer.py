"""The live view's cost per second of cell time: what the viewer process spends on the loop.

Run: .venv/bin/python benchmarks/viewer.py [--repeats 200] [--view-rate-hz 20]

Per message, measured in this run: decoding (msgpack + validation, `shared.codec.decode`)
and drawing (`FoxgloveViews.add` into a foxglove.Context with an MCAP file on it, so every
message is encoded as a client would get it). Then the CPU share of a second of a route for:
- mailbox (the viewer): each stream decoded and drawn at most at the view rate, the newest
  sample only;
- decode-every: each sample decoded at its publisher's rate (as `bus.subscribe` does),
  drawn at the view rate;
- draw-every: each sample decoded and drawn at its rate.
Also the executed path at its longest (a 2 m route at a point per mm, drawn at 5 Hz).
Ratio = CPU share ÷ the mailbox's, same run, same machine load.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import foxglove
import numpy as np

from services.viewer.drivers.foxglove_sink import EXECUTED_PERIOD_NS, FoxgloveViews
from shared.codec import decode, encode
from shared.messages import (
    CableShape,
    Message,
    RobotState,
    SceneAnnouncement,
    SimTruth,
    TactileFrame,
)
from shared.scene import load_scene
from shared.testing import example_messages

REPO = Path(__file__).resolve().parents[1]
RATES_HZ = {RobotState: 250.0, TactileFrame: 100.0, SimTruth: 10.0, CableShape: 2.0}


def median_ms(fn: Callable[[], object], repeats: int) -> float:
    """Median wall time of one call, ms."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times) * 1e3


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--view-rate-hz", type=float, default=20.0)
    args = parser.parse_args()
    rng = np.random.default_rng(7)
    examples = {type(m): m for m in example_messages(rng)}
    scene = load_scene(REPO / "deploy" / "scenarios" / "default.yaml")
    truth = examples[SimTruth].model_copy(update={"centreline_m": rng.normal(size=(81, 3))})
    shape = examples[CableShape].model_copy(update={"nodes_m": rng.normal(size=(61, 3))})
    streams: list[Message] = [examples[RobotState], examples[TactileFrame], truth, shape]
    with tempfile.TemporaryDirectory() as tmp:
        context = foxglove.Context()
        writer = foxglove.open_mcap(str(Path(tmp) / "bench.mcap"), context=context)
        views = FoxgloveViews(context)
        views.add(SceneAnnouncement(scene=scene, route_id="bench"), 0)
        clock = [0]

        def draw(msg: Message) -> None:
            clock[0] += EXECUTED_PERIOD_NS  # every draw of a state also draws the path
            views.add(msg, clock[0])

        rows = []
        for msg in streams:
            payload = encode(msg)
            kind = type(msg)
            decode_ms = median_ms(partial(decode, "key", payload, kind), args.repeats)
            draw_ms = median_ms(partial(draw, msg), args.repeats)
            rows.append((kind.__name__, RATES_HZ[kind], decode_ms, draw_ms))
        views.executed.points[:] = [(0.001 * i, 0.0, 0.1) for i in range(2000)]
        path_ms = median_ms(partial(draw, examples[RobotState]), args.repeats)
        writer.close()
    print(f"{'stream':14s} {'rate Hz':>8s} {'decode ms':>10s} {'draw ms':>9s}")
    for name, rate, dec, drw in rows:
        print(f"{name:14s} {rate:8.0f} {dec:10.4f} {drw:9.4f}")
    print(f"RobotState + a 2000-point executed path (its last chunk redrawn) {path_ms:.4f} ms")
    view = args.view_rate_hz
    mailbox = sum(min(r, view) * (d + w) for _, r, d, w in rows)
    decode_every = sum(r * d + min(r, view) * w for _, r, d, w in rows)
    draw_every = sum(r * (d + w) for _, r, d, w in rows)
    print(f"\nCPU share of one core (ms of work per s of route), view rate {view:g} Hz")
    for name, ms in (
        ("mailbox", mailbox),
        ("decode-every", decode_every),
        ("draw-every", draw_every),
    ):
        print(f"{name:14s} {ms:8.2f} ms/s  {ms / 10:6.2f} %  ratio {ms / mailbox:5.2f}")


if __name__ == "__main__":
    main()
