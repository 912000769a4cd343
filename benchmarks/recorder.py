"""How many messages per second the recorder keeps without loss, and its CPU share.

For each offered rate, a fresh recorder process (`python -m services.recorder`) records a
mix shaped like the graph's nominal traffic (robot state 250 : tactile raw 100 : tactile
frame 100 : heartbeats 10, ≈ 460 msg/s in all) for `--duration-s`, published through a
router in this process with blocking congestion control (so nothing is dropped before the
recorder). One second after the last put (the recorder's flush bound) it is stopped with
SIGTERM and the file is read back: a message is lost if it is not in the file. CPU share is
the recorder's user + system time (from /proc) over the wall time, from the first put to
the stop, in % of one core. Each rate runs `--trials` times; the table shows medians.

    .venv/bin/python benchmarks/recorder.py [--rates 460 4600 ...] [--trials 3]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import zenoh
from mcap.reader import make_reader

from services.recorder.drivers.mcap_recover import recover
from shared import keys
from shared.codec import encode, encoding_for
from shared.deployment.launcher import free_port
from shared.messages import Health, Message, RobotState, TactileFrame, TactileRaw
from shared.testing import example_messages
from shared.zenoh_config import client_config, router_config

CELL = "bench"
NOMINAL_HZ = {"robot.state": 250, "tactile.raw": 100, "tactile.frame": 100}
HEARTBEATS = ("tactile_gateway", "robot_gateway", "shape_estimator", "field_planner")
NOMINAL_TOTAL_HZ = sum(NOMINAL_HZ.values()) + 10  # heartbeats: 1 Hz of each service
DRAIN_S = 1.0
STOP_TIMEOUT_S = 30.0  # the recorder's stop_timeout_s in the service table
BATCH_S = 0.002


@dataclass(frozen=True)
class Trial:
    """One recorder run at one offered rate."""

    offered_hz: float
    published_hz: float
    sent: int
    recorded: int
    cpu_pct: float
    file_bytes: int
    stalled: bool  # did not stop within STOP_TIMEOUT_S of SIGTERM (and was killed)

    @property
    def lost(self) -> int:
        """Messages sent but not in the file."""
        return self.sent - self.recorded


def _mix(rng: np.random.Generator) -> list[tuple[str, bytes, str, float]]:
    """(key, payload, encoding, share of the traffic) of each stream."""
    examples: dict[type[Message], Message] = {type(m): m for m in example_messages(rng)}
    rows: list[tuple[str, bytes, str, float]] = []
    models: dict[str, type[Message]] = {
        "robot.state": RobotState,
        "tactile.raw": TactileRaw,
        "tactile.frame": TactileFrame,
    }
    for name, hz in NOMINAL_HZ.items():
        model = models[name]
        msg = examples[model].model_copy(update={"seq": 1, "stamp_ns": time.time_ns()})
        rows.append((keys.topic(name).key(CELL), encode(msg), encoding_for(model), hz))
    for service in HEARTBEATS:
        health = Health(service=service, pid=1, state="ready", healthy=True, uptime_s=1.0)
        payload = encode(health.model_copy(update={"seq": 1, "stamp_ns": time.time_ns()}))
        rows.append((keys.heartbeat(service).key(CELL), payload, encoding_for(Health), 2.5))
    total = sum(r[3] for r in rows)
    return [(k, p, e, hz / total) for k, p, e, hz in rows]


def _matching(pub: zenoh.Publisher) -> bool:
    # The stubs say bool; 1.10 returns a MatchingStatus (always truthy) with `.matching`.
    status: object = pub.matching_status
    return bool(getattr(status, "matching", status))


def _cpu_s(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    ticks = os.sysconf("SC_CLK_TCK")
    return (int(fields[11]) + int(fields[12])) / ticks  # utime + stime


def _wait_alive(session: zenoh.Session, timeout_s: float) -> None:
    token = keys.alive(CELL, keys.RECORDER)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if list(session.liveliness().get(token, timeout=1.0)):
            return
    raise RuntimeError("the recorder did not come up")


def _count(path: Path, wanted: set[str]) -> int:
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    if summary is None or summary.statistics is None:
        raise RuntimeError(f"{path}: not finished")
    counts = summary.statistics.channel_message_counts
    return sum(n for cid, n in counts.items() if summary.channels[cid].topic in wanted)


def _publish(
    pubs: list[tuple[zenoh.Publisher, bytes, float]], rate_hz: float, duration_s: float
) -> list[int]:
    """Put each stream's share of `rate_hz` for `duration_s`, in batches; counts sent."""
    sent = [0] * len(pubs)
    t0 = time.monotonic()
    while (now := time.monotonic()) < t0 + duration_s:
        elapsed = now - t0
        for i, (pub, payload, share) in enumerate(pubs):
            due = int(elapsed * rate_hz * share) + 1
            while sent[i] < due:
                pub.put(payload)
                sent[i] += 1
        time.sleep(BATCH_S)
    return sent


def trial(endpoint: str, rate_hz: float, duration_s: float, out_dir: Path) -> Trial:
    """Run one recorder at `rate_hz` for `duration_s`; what it kept."""
    rows = _mix(np.random.default_rng(1))
    env = {k: v for k, v in os.environ.items() if not k.startswith(("CABLEROUTE_", "RECORDER_"))}
    env.update(
        CABLEROUTE_CELL=CELL,
        CABLEROUTE_ZENOH_CONNECT=json.dumps([endpoint]),
        CABLEROUTE_LOG_LEVEL="WARNING",
        RECORDER_OUTPUT_DIR=str(out_dir),
    )
    proc = subprocess.Popen(
        [sys.executable, "-m", "services.recorder"], env=env, stderr=subprocess.DEVNULL
    )
    session = zenoh.open(client_config([endpoint]))
    try:
        _wait_alive(session, 30.0)
        pubs = [
            (
                session.declare_publisher(
                    k,
                    encoding=zenoh.Encoding(e),
                    congestion_control=zenoh.CongestionControl.BLOCK,
                ),
                p,
                share,
            )
            for k, p, e, share in rows
        ]
        for pub, _, _ in pubs:
            deadline = time.monotonic() + 5.0
            while not _matching(pub) and time.monotonic() < deadline:
                time.sleep(0.001)
        cpu0, t0 = _cpu_s(proc.pid), time.monotonic()
        sent = _publish(pubs, rate_hz, duration_s)
        published_s = time.monotonic() - t0
        time.sleep(DRAIN_S)
        cpu1, t1 = _cpu_s(proc.pid), time.monotonic()
        proc.send_signal(signal.SIGTERM)
        try:
            code = proc.wait(STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:  # overloaded: still draining its backlog
            proc.kill()
            proc.wait()
            stalled = True
        else:
            if code != 0:
                raise RuntimeError(f"recorder exited with {code}")
            stalled = False
        for pub, _, _ in pubs:
            pub.undeclare()  # type: ignore[no-untyped-call]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        session.close()  # type: ignore[no-untyped-call]
    (path,) = out_dir.glob("*.mcap")
    if stalled:  # killed: count what its flushes saved
        fixed = path.with_suffix(".recovered")
        recover(path, fixed)
        path.unlink()
        path = fixed
    recorded = _count(path, {k for k, _, _, _ in rows})
    size = path.stat().st_size
    path.unlink()
    return Trial(
        offered_hz=rate_hz,
        published_hz=sum(sent) / published_s,
        sent=sum(sent),
        recorded=recorded,
        cpu_pct=100.0 * (cpu1 - cpu0) / (t1 - t0),
        file_bytes=size,
        stalled=stalled,
    )


def main() -> None:
    """Run every rate, print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--rates", type=float, nargs="*", default=[460, 2300, 4600, 9200, 18400, 27600, 36800]
    )
    parser.add_argument("--trials", type=int, default=3)
    parser.add_argument("--duration-s", type=float, default=3.0)
    args = parser.parse_args()
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = zenoh.open(router_config([endpoint]))
    results: dict[float, list[Trial]] = {}
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for rate in args.rates:
                results[rate] = [
                    trial(endpoint, rate, args.duration_s, Path(tmp)) for _ in range(args.trials)
                ]
    finally:
        router.close()  # type: ignore[no-untyped-call]
    print(
        f"recorder: {args.trials} trials of {args.duration_s:g} s per rate, medians; "
        f"nominal graph rate {NOMINAL_TOTAL_HZ} msg/s; lost = not in the file {DRAIN_S:g} s "
        "after the last put"
    )
    header = (
        f"{'offered/s':>10s} {'x nominal':>9s} {'published/s':>11s} {'sent':>8s} "
        f"{'recorded':>9s} {'lost':>6s} {'lost max':>8s} {'cpu %':>6s} {'kB/s':>7s} {'stalled':>7s}"
    )
    print(header)
    best = 0.0
    for rate, trials in results.items():
        lost = [t.lost for t in trials]
        print(
            f"{rate:10.0f} {rate / NOMINAL_TOTAL_HZ:9.1f} "
            f"{statistics.median(t.published_hz for t in trials):11.0f} "
            f"{statistics.median(t.sent for t in trials):8.0f} "
            f"{statistics.median(t.recorded for t in trials):9.0f} "
            f"{statistics.median(lost):6.0f} {max(lost):8d} "
            f"{statistics.median(t.cpu_pct for t in trials):6.1f} "
            f"{statistics.median(t.file_bytes for t in trials) / 1e3 / args.duration_s:7.1f} "
            f"{sum(t.stalled for t in trials):7d}"
        )
        if max(lost) == 0 and not any(t.stalled for t in trials):
            best = max(best, statistics.median(t.published_hz for t in trials))
    print(
        f"highest rate kept without loss in every trial: {best:.0f} msg/s "
        f"= {best / NOMINAL_TOTAL_HZ:.1f} x nominal (target >= 10 x)"
    )


if __name__ == "__main__":
    main()
