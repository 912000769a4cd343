"""What `cableroute echo` and `hz` print: decoded messages as YAML or JSON, and rates.

`plain` turns a message into plain data: models into mappings (fields in their order),
numpy arrays into lists, enums into their values. An array of more than `ELIDE_OVER`
numbers is shortened unless `full`: along each axis longer than 2 * `KEEP` the first
`KEEP` items stay and a string says how many more there are and the whole shape, e.g.
`[0.1, 0.2, 0.3, '... 97 more (float64 [100])']`. `rate_stats` is the rate of a window of
receive times: (n - 1) / (t_n - t_1), with the min, max and standard deviation of the gaps.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum
from pathlib import PurePath
from typing import Any

import numpy as np
import yaml
from pydantic import BaseModel

ELIDE_OVER = 16  # numbers an array may have before it is shortened
KEEP = 3  # items kept along a shortened axis


def _elided(array: np.ndarray[Any, Any], whole: np.ndarray[Any, Any]) -> Any:
    if array.ndim == 0:
        return array.item()
    if array.size <= ELIDE_OVER:
        return array.tolist()
    if len(array) <= 2 * KEEP:
        return [_elided(item, whole) for item in array]
    kept: list[Any] = [_elided(item, whole) for item in array[:KEEP]]
    shape = list(whole.shape)
    kept.append(f"... {len(array) - KEEP} more ({whole.dtype} {shape})")
    return kept


def array_plain(array: np.ndarray[Any, Any], full: bool) -> Any:
    """An array as (nested) lists, shortened unless `full` or small."""
    if full or array.size <= ELIDE_OVER:
        return array.tolist()
    return _elided(array, array)


def plain(value: Any, full: bool = False) -> Any:
    """`value` (a message, or anything in one) as YAML/JSON-ready data."""
    out: Any = value
    if isinstance(value, BaseModel):
        out = {name: plain(getattr(value, name), full) for name in type(value).model_fields}
    elif isinstance(value, np.ndarray):
        out = array_plain(value, full)
    elif isinstance(value, np.generic):
        out = value.item()
    elif isinstance(value, Enum):
        out = plain(value.value, full)
    elif isinstance(value, dict):
        out = {str(k): plain(v, full) for k, v in value.items()}
    elif isinstance(value, list | tuple):
        out = [plain(v, full) for v in value]
    elif isinstance(value, PurePath):
        out = str(value)
    elif isinstance(value, bytes):
        out = f"<{len(value)} bytes>"
    return out


def echo_text(key: str, message: BaseModel, *, as_json: bool, full: bool) -> str:
    """One received message: a YAML document headed by its key and ended by `---`, or one
    JSON line `{"key": ..., "message": {...}}`."""
    data = plain(message, full)
    if as_json:
        return json.dumps({"key": key, "message": data}, ensure_ascii=False)
    body = yaml.safe_dump(data, sort_keys=False, default_flow_style=None, allow_unicode=True)
    return f"# {key}\n{body}---"


@dataclass(frozen=True)
class RateStats:
    """The rate of one key over a window of receive times (s)."""

    rate_hz: float
    min_gap_s: float
    max_gap_s: float
    std_gap_s: float
    window: int


def rate_stats(times_s: Sequence[float]) -> RateStats | None:
    """The rate of the receive times `times_s` (increasing, s); None for fewer than two."""
    if len(times_s) < 2:
        return None
    t = np.asarray(times_s, dtype=np.float64)
    gaps = np.diff(t)
    span = float(t[-1] - t[0])
    if span <= 0:
        return None
    return RateStats(
        rate_hz=(len(t) - 1) / span,
        min_gap_s=float(gaps.min()),
        max_gap_s=float(gaps.max()),
        std_gap_s=float(gaps.std()),
        window=len(t),
    )


def rate_text(name: str, stats: RateStats, *, as_json: bool) -> str:
    """One report line: `robot.state  250.0 Hz  min 3.9 ms  max 4.1 ms  std 0.1 ms  n 250`."""
    if as_json:
        return json.dumps({"key": name, **stats.__dict__})
    return (
        f"{name}  {stats.rate_hz:.1f} Hz  min {stats.min_gap_s * 1e3:.1f} ms  "
        f"max {stats.max_gap_s * 1e3:.1f} ms  std {stats.std_gap_s * 1e3:.1f} ms  "
        f"n {stats.window}"
    )
