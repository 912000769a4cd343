"""The soak's growth checks: does a per-route series (time s, value) keep rising?

Long runs: fit value = a + b·t by least squares over the second half of the routes (from
index n // 2 on) and express the slope b as a rate of the value after the third route v₃:
growth = 100 · b · 3600 / v₃  in % per hour. It fails at `limit_pct_per_h` or more (5 %/h).
The first routes are left out because caches, pools and lazily opened files settle then.

Short runs (three routes): a slope over one or two points says nothing, so the check is
on the step from route 2 to route 3: it fails when v₃ > v₂ · (1 + step_limit), a leak that
would double the service within about 1 / step_limit routes. It catches a gross leak only,
of RSS, descriptors and sessions (threads move by more than that between routes).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

LIMIT_PCT_PER_H = 5.0
BASELINE_ROUTE = 3  # growth is a rate of the value after this route (1-based)
MIN_ROUTES = BASELINE_ROUTE + 1  # the second half (index n // 2 on) has two points from 4
CHECKED = ("rss_kb", "fds", "threads", "sessions")  # lag and file size: reported only
# The soak's own process: its thread pool and each route's session come and go (18-33
# threads in one 600 s run), so its threads are reported, not checked.
UNCHECKED = ("router.threads",)
# Short runs leave threads out: a pool thread or two (10-14 threads a service; sim cell
# 14-19, robot gateway 14-18 in one 600 s run) is a 10 % step.
SHORT_CHECKED = ("rss_kb", "fds", "sessions")
STEP_LIMIT = 0.10  # short runs: route 3 above route 2 by 10 %: doubling in about ten routes


@dataclass(frozen=True)
class Growth:
    """One series' growth: slope over the second half in % per hour of the value after the
    third route, and whether that reaches the limit."""

    slope_pct_per_h: float
    baseline: float
    points: int
    failed: bool


def _checked(times_s: Sequence[float], values: Sequence[float], need: int) -> None:
    if len(times_s) != len(values):
        raise ValueError(f"{len(times_s)} times but {len(values)} values")
    if len(values) < need:
        raise ValueError(f"{len(values)} routes: the growth check needs at least {need}")
    if not all(math.isfinite(v) for v in (*times_s, *values)):
        raise ValueError("a time or value is not finite")


def growth(
    times_s: Sequence[float], values: Sequence[float], limit_pct_per_h: float = LIMIT_PCT_PER_H
) -> Growth:
    """Least-squares slope of the second half of the series, in % per hour of the value
    after the third route; fails at `limit_pct_per_h` or more."""
    _checked(times_s, values, MIN_ROUTES)
    baseline = float(values[BASELINE_ROUTE - 1])
    if baseline <= 0:
        raise ValueError(f"the value after route {BASELINE_ROUTE} is {baseline}: % undefined")
    half = len(values) // 2
    t = np.asarray(times_s[half:], dtype=np.float64)
    v = np.asarray(values[half:], dtype=np.float64)
    if np.ptp(t) <= 0:
        raise ValueError("the second half of the series spans no time")
    tc = t - t.mean()
    slope = float(np.dot(tc, v - v.mean()) / np.dot(tc, tc))  # value per s
    pct = 100.0 * slope * 3600.0 / baseline
    return Growth(pct, baseline, int(t.size), pct >= limit_pct_per_h)


def is_checked(series: str, short: bool = False) -> bool:
    """Whether a series `service.quantity` is checked (in a short run, or a long one)."""
    quantities = SHORT_CHECKED if short else CHECKED
    return series not in UNCHECKED and series.rpartition(".")[2] in quantities


def step_failed(values: Sequence[float], step_limit: float = STEP_LIMIT) -> bool:
    """Short runs: whether the value after route 3 exceeds route 2's by more than
    `step_limit` (a fraction)."""
    if len(values) < BASELINE_ROUTE:
        raise ValueError(f"{len(values)} routes: the step check needs {BASELINE_ROUTE}")
    if not all(math.isfinite(v) and v > 0 for v in values):
        raise ValueError(f"every value must be finite and positive, got {list(values)}")
    v2, v3 = float(values[1]), float(values[2])
    return v3 > v2 * (1.0 + step_limit)
