"""`cableroute replay FILE`: put a recording back onto Zenoh, or re-run a service on it.

Publishing: every recorded sample (or those of `--topics`) is put on its key with the exact
bytes and Zenoh encoding it was recorded with, at its recorded log time divided by
`--rate` (0: as fast as possible). The messages keep their recorded `stamp_ns`. `--cell`
moves the keys into another cell.

`--service shape_estimator`: no bus. Every recorded ShapeRequest (whatever channel carries
it) is solved again with `estimate_shape` and compared with the CableShape the estimator
published for the same request id; the differences are printed, and the command fails if
any node moved by more than the tolerance.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import dataclasses
import math
import sys
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import zenoh

from services.commands.exit_codes import (
    EXIT_BAD_INPUT,
    EXIT_CANNOT_RUN,
    EXIT_DONE,
    EXIT_FAILED,
    fail,
)
from services.recorder.drivers.mcap_read import RecordingError, iter_recorded, read_summary
from shared import keys
from shared.bus import ZenohBus
from shared.errors import BusError, CableRouteError, DecodeError
from shared.messages import CableShape, ShapeRequest
from shared.zenoh_config import client_config


def retarget(key: str, cell: str | None) -> str:
    """`key` moved into `cell` (unchanged when `cell` is None or the key is not ours)."""
    if cell is None:
        return key
    parts = key.split("/")
    if len(parts) < 3 or parts[0] != keys.ROOT:
        return key
    return "/".join([parts[0], keys.check_name("cell", cell), *parts[2:]])


def select_keys(recorded_keys: Iterable[str], topics: Iterable[str] | None) -> list[str]:
    """The recorded keys that `topics` (topic-table names or keys) pick; all when None."""
    available = sorted(set(recorded_keys))
    if topics is None:
        return available
    chosen: set[str] = set()
    for name in topics:
        if "/" in name:
            matches = [k for k in available if k == name]
        else:
            spec = keys.topic(name)
            tail = f"/{spec.owner}/{spec.topic}"
            matches = [k for k in available if k.startswith(f"{keys.ROOT}/") and k.endswith(tail)]
            matches = [k for k in matches if k.count("/") == 1 + tail.count("/")]
        if not matches:
            raise KeyError(f"{name!r}: not in the recording")
        chosen.update(matches)
    return sorted(chosen)


def recorded_keys(path: Path) -> list[str]:
    """Every key of a recording."""
    return sorted({c.topic for c in read_summary(path).channels.values()})


def _matching(pub: zenoh.Publisher) -> bool:
    # The stubs say bool; eclipse-zenoh 1.10 returns a MatchingStatus (always truthy).
    status: object = pub.matching_status
    return bool(getattr(status, "matching", status))


async def wait_for_subscribers(bus: ZenohBus, key_list: Iterable[str], timeout_s: float) -> int:
    """Wait (up to `timeout_s` in all) for a subscriber on each key; how many have none."""
    loop = asyncio.get_running_loop()
    deadline = time.monotonic() + timeout_s
    missing = 0
    for key in key_list:
        pub = bus.session.declare_publisher(key)
        matched = asyncio.Event()

        def on_status(status: zenoh.MatchingStatus, matched: asyncio.Event = matched) -> None:
            if status.matching:
                with contextlib.suppress(RuntimeError):  # the loop closed meanwhile
                    loop.call_soon_threadsafe(matched.set)

        listener = pub.declare_matching_listener(on_status)
        try:
            if not _matching(pub):
                await asyncio.wait_for(matched.wait(), max(deadline - time.monotonic(), 0.0))
        except TimeoutError:
            missing += 1
        finally:
            listener.undeclare()  # type: ignore[no-untyped-call]
            pub.undeclare()  # type: ignore[no-untyped-call]
    return missing


async def replay(
    path: Path,
    bus: ZenohBus,
    *,
    rate: float = 1.0,
    key_list: Iterable[str] | None = None,
    cell: str | None = None,
) -> int:
    """Put the recorded samples back on the bus with their timing / `rate`; how many."""
    if rate < 0 or not math.isfinite(rate):
        raise ValueError(f"rate must be >= 0 and finite, got {rate}")
    start = time.monotonic()
    first_ns: int | None = None
    sent = 0
    for rec in iter_recorded(path, key_list):
        if first_ns is None:
            first_ns = rec.log_time_ns
        if rate > 0:
            due = start + (rec.log_time_ns - first_ns) / 1e9 / rate
            delay = due - time.monotonic()
            if delay > 0:
                await asyncio.sleep(delay)
        bus.put_raw(retarget(rec.key, cell), rec.data, rec.encoding)
        sent += 1
    return sent


@dataclass(frozen=True)
class ShapeDifference:
    """A recorded estimate against the re-computed one."""

    request_id: int
    max_node_error_m: float
    strain_error: float
    recorded_solver: str
    error: str = ""  # the re-run failed (and why)


def _requests_and_outputs(path: Path) -> tuple[list[ShapeRequest], list[CableShape], int]:
    requests: list[ShapeRequest] = []
    outputs: list[CableShape] = []
    bad = 0
    for rec in iter_recorded(path):
        if rec.schema_name not in ("ShapeRequest", "CableShape"):
            continue
        try:
            msg = rec.decode()
        except DecodeError:
            bad += 1
            continue
        if isinstance(msg, ShapeRequest):
            requests.append(msg)
        elif isinstance(msg, CableShape):
            outputs.append(msg)
    return requests, outputs, bad


def rerun_shape_estimator(path: Path) -> tuple[list[ShapeDifference], int, int]:
    """(differences, recorded estimates without their request, undecodable samples)."""
    from services.shape_estimator.estimate import TcpHold, estimate_shape

    requests, outputs, bad = _requests_and_outputs(path)
    by_id = {r.request_id: r for r in requests}
    diffs: list[ShapeDifference] = []
    unmatched = 0
    for out in outputs:
        req = by_id.get(out.request_id)
        if req is None:
            unmatched += 1
            continue
        tcp = None
        if req.tcp is not None and req.tcp_arc_m is not None:
            tcp = TcpHold(req.tcp.position_m, req.tcp.orientation_wxyz, req.tcp_arc_m)
            if req.tcp_held_length_m is not None:
                tcp = dataclasses.replace(tcp, held_length_m=req.tcp_held_length_m)
        try:
            est = estimate_shape(
                req.scene, req.clipped, tcp, req.scene.planner.shape, req.solver, req.warm_start_m
            )
        except (CableRouteError, ValueError) as exc:
            diffs.append(ShapeDifference(out.request_id, math.inf, math.inf, out.solver, str(exc)))
            continue
        if est.nodes_m.shape != out.nodes_m.shape:
            err = f"{est.nodes_m.shape[0]} nodes, recorded {out.nodes_m.shape[0]}"
            diffs.append(ShapeDifference(out.request_id, math.inf, math.inf, out.solver, err))
            continue
        node_err = float(np.max(np.linalg.norm(est.nodes_m - out.nodes_m, axis=1)))
        strain_err = abs(est.max_bending_strain - out.max_bending_strain)
        diffs.append(ShapeDifference(out.request_id, node_err, strain_err, out.solver))
    return diffs, unmatched, bad


def _print_differences(
    diffs: list[ShapeDifference], unmatched: int, bad: int, tolerance_m: float
) -> int:
    print(f"{'request':>8s} {'solver':>7s} {'max_node_err_m':>15s} {'strain_err':>11s}  result")
    failed = 0
    for d in diffs:
        ok = d.max_node_error_m <= tolerance_m and not d.error
        failed += not ok
        verdict = "same" if ok else f"DIFFERENT {d.error}".rstrip()
        print(
            f"{d.request_id:8d} {d.recorded_solver:>7s} {d.max_node_error_m:15.3e} "
            f"{d.strain_error:11.3e}  {verdict}"
        )
    print(
        f"{len(diffs)} estimates re-computed, {failed} differ by more than {tolerance_m:g} m; "
        f"{unmatched} recorded estimates had no recorded request, {bad} samples undecodable"
    )
    if not diffs:
        print(
            "nothing to compare: the recording needs the requests (ShapeRequest) and the"
            " estimates (CableShape on shape_estimator/estimate/out)",
            file=sys.stderr,
        )
        return EXIT_FAILED
    return EXIT_FAILED if failed else EXIT_DONE


async def _publish(args: argparse.Namespace, path: Path) -> int:
    chosen = select_keys(recorded_keys(path), args.topics)
    endpoint = args.connect or f"tcp/127.0.0.1:{args.port}"
    bus = await ZenohBus.open(client_config([endpoint]))
    try:
        targets = [retarget(k, args.cell) for k in chosen]
        missing = await wait_for_subscribers(bus, targets, timeout_s=args.wait_s)
        if missing:
            print(f"{missing} of {len(targets)} keys have no subscriber (yet)", file=sys.stderr)
        started = time.monotonic()
        sent = await replay(path, bus, rate=args.rate, key_list=chosen, cell=args.cell)
    finally:
        bus.close()
    print(f"replayed {sent} messages on {len(chosen)} keys in {time.monotonic() - started:.3f} s")
    return EXIT_DONE


def replay_command(args: argparse.Namespace) -> int:
    """The `replay` subcommand: 0 done, 1 a re-computed result differs, 2 bad input, 3 no
    router reachable."""
    path = Path(args.file)
    try:
        if args.service == "shape_estimator":
            diffs, unmatched, bad = rerun_shape_estimator(path)
            return _print_differences(diffs, unmatched, bad, args.tolerance_m)
        return asyncio.run(_publish(args, path))
    except KeyError as exc:  # a --topics name not in the recording
        return fail("replay", exc.args[0], EXIT_BAD_INPUT)
    except (RecordingError, ValueError) as exc:
        return fail("replay", exc, EXIT_BAD_INPUT)
    except BusError as exc:
        return fail("replay", exc, EXIT_CANNOT_RUN)


__all__ = [
    "ShapeDifference",
    "replay",
    "replay_command",
    "rerun_shape_estimator",
    "retarget",
    "select_keys",
]
