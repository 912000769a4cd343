"""The services' log lines as people read them, one prefix per service, in time order.

A service writes one JSON object a line (shared/logs.py: ts, level, service, logger, msg,
the `extra=` fields, exc). `readable` turns one into `recorder | 21:53:01.123 INFO  started
pid=42`, a traceback (`exc`) into further lines under the same prefix; a line that is not
such JSON (a crash's output, a library's print) passes as it is, under the prefix. `merge`
orders lines of several services by their stamp; a line without one keeps the stamp of the
line before it in its own file.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from datetime import datetime, tzinfo
from typing import Any

FIELDS = ("ts", "level", "service", "logger", "msg", "exc")


@dataclass(frozen=True)
class Entry:
    """One raw line of one service's log and when it was written (unix s; None: unknown)."""

    service: str
    raw: str
    stamp_s: float | None


def parse(raw: str) -> dict[str, Any] | None:
    """The JSON object of a structured log line (None: not one)."""
    text = raw.strip()
    if not text.startswith("{"):
        return None
    try:
        data = json.loads(text)
    except ValueError:
        return None
    return data if isinstance(data, dict) and "msg" in data else None


def stamp_of(data: dict[str, Any] | None) -> float | None:
    """The line's `ts` (ISO 8601, UTC) as unix seconds (None: none, or not a time)."""
    if data is None or not isinstance(data.get("ts"), str):
        return None
    try:
        return datetime.fromisoformat(data["ts"]).timestamp()
    except ValueError:
        return None


def entries(service: str, lines: list[str], last_stamp_s: float | None = None) -> list[Entry]:
    """The lines of one service's log, each with its stamp (inherited when it has none)."""
    out = []
    for raw in lines:
        stamp = stamp_of(parse(raw))
        last_stamp_s = stamp if stamp is not None else last_stamp_s
        out.append(Entry(service, raw, last_stamp_s))
    return out


def merge(per_service: list[list[Entry]]) -> list[Entry]:
    """Every entry in time order; the order within one service's file is kept."""
    indexed = [
        (e.stamp_s or 0.0, n, i, e) for n, es in enumerate(per_service) for i, e in enumerate(es)
    ]
    return [e for *_, e in sorted(indexed, key=lambda t: (t[0], t[1], t[2]))]


def _value(value: Any) -> str:
    text = str(value)
    return json.dumps(text) if not text or any(c.isspace() for c in text) else text


def readable(entry: Entry, width: int, tz: tzinfo | None = None) -> list[str]:
    """The entry as text lines, each after `service | ` (the name padded to `width`);
    times in `tz` (None: this machine's zone)."""
    prefix = f"{entry.service:<{width}} | "
    data = parse(entry.raw)
    if data is None:
        return [prefix + entry.raw.rstrip("\n")]
    stamp = stamp_of(data)
    when = ""
    if stamp is not None:
        local = datetime.fromtimestamp(stamp, tz)
        when = local.strftime("%H:%M:%S.") + f"{local.microsecond // 1000:03d} "
    level = str(data.get("level", ""))
    extras = " ".join(f"{k}={_value(v)}" for k, v in data.items() if k not in FIELDS)
    text = f"{when}{level:<7s} {data['msg']} {extras}".rstrip()
    lines = [prefix + text]
    exc = data.get("exc")
    if isinstance(exc, str):
        lines += [prefix + line for line in exc.splitlines()]
    return lines
