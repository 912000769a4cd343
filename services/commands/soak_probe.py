"""What the soak reads of a running cell after each route: a process's RSS, open file
descriptors and threads (from /proc), the recorder's lag and file size, and the number of
Zenoh sessions on the cell's router (its admin space)."""

from __future__ import annotations

import asyncio
import os
from pathlib import Path

import zenoh

from shared import keys
from shared.bus import ZenohBus
from shared.errors import BusError
from shared.messages import Empty, Health


def process_sample(pid: int) -> dict[str, float]:
    """RSS (kB, VmRSS), open file descriptors and threads of process `pid`."""
    fields: dict[str, float] = {}
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        name, _, value = line.partition(":")
        if name == "VmRSS":
            fields["rss_kb"] = float(value.split()[0])
        elif name == "Threads":
            fields["threads"] = float(value.strip())
    fields["fds"] = float(len(os.listdir(f"/proc/{pid}/fd")))
    return fields


async def recorder_lag_ms(bus: ZenohBus, cell: str) -> float | None:
    """The recorder's largest lag (receive time − sender's stamp, ms) over its last flush
    period, from its health counters; None when it does not answer."""
    try:
        health = await bus.request(
            keys.health(keys.RECORDER).key(cell), Empty(), Health, timeout_s=5.0
        )
    except (BusError, TimeoutError):
        return None
    lag = health.counters.get("lag_ms_max")
    return None if lag is None else float(lag)


def recording_bytes(folder: Path) -> float:
    """Bytes of every MCAP file in `folder` (the recorder writes one per run)."""
    return float(sum(p.stat().st_size for p in folder.glob("*.mcap")))


def _count_sessions(router: zenoh.Session) -> int:
    """Transport sessions the router holds (one per connected client), from its own admin
    space: @/<zid>/session/transport/unicast/<peer zid> (links are one level deeper)."""
    zid = str(router.info.zid())
    prefix = f"@/{zid}/session/transport/unicast/"
    names = set()
    for reply in router.get(f"{prefix}*", timeout=5.0):
        if reply.ok is not None:
            names.add(str(reply.ok.key_expr))
    return len(names)


async def router_sessions(router: zenoh.Session) -> float:
    """Sessions on the in-process router (a blocking admin query, off the loop)."""
    return float(await asyncio.to_thread(_count_sessions, router))
