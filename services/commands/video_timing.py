"""When a video's frames fall in recorded time, and which samples each frame shows.

Pure (numpy). Frame k of a video at `fps` frames per second of video, played `speed`
times faster than recorded, shows recorded time t_k = t_0 + k·speed/fps, for
k = 0 … ⌊(t_1 − t_0)·fps/speed⌋ (times in s). A stream sampled at ascending times s_i is
read at t either between its two samples around t, x(t) = (1 − w)·x_i + w·x_{i+1} with
w = (t − s_i)/(s_{i+1} − s_i) (held at the first and last sample outside them), or as
its latest sample at or before t.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from shared.arrays import F64Array

I64Array = npt.NDArray[np.int64]


def frame_times_s(start_s: float, end_s: float, fps: float, speed: float = 1.0) -> F64Array:
    """Recorded times (K + 1,) in s of every frame from `start_s` to at most `end_s`."""
    if fps <= 0.0 or speed <= 0.0:
        raise ValueError(f"fps and speed must be > 0, got fps {fps}, speed {speed}")
    if end_s < start_s:
        raise ValueError(f"the span ends ({end_s} s) before it starts ({start_s} s)")
    step_s = speed / fps
    count = int(np.floor((end_s - start_s) / step_s + 1e-9)) + 1
    return start_s + step_s * np.arange(count, dtype=np.float64)


def _ascending(sample_s: F64Array) -> F64Array:
    s = np.asarray(sample_s, dtype=np.float64)
    if s.ndim != 1 or len(s) == 0:
        raise ValueError(f"sample times must be a non-empty (n,) array, got shape {s.shape}")
    if np.any(np.diff(s) < 0.0):
        raise ValueError("sample times must be ascending")
    return s


def between(sample_s: F64Array, at_s: F64Array) -> tuple[I64Array, I64Array, F64Array]:
    """(i, j, w): the samples around each time in `at_s` (m,) and the weight of j, so a
    stream x (n, ...) reads (1 − w)·x[i] + w·x[j]; equal times give w = 0."""
    s = _ascending(sample_s)
    t = np.asarray(at_s, dtype=np.float64)
    lo = np.clip(np.searchsorted(s, t, side="right") - 1, 0, len(s) - 1)
    hi = np.minimum(lo + 1, len(s) - 1)
    gap = s[hi] - s[lo]
    safe = np.where(gap > 0.0, gap, 1.0)
    w = np.where(gap > 0.0, np.clip((t - s[lo]) / safe, 0.0, 1.0), 0.0)
    return lo.astype(np.int64), hi.astype(np.int64), w


def latest(sample_s: F64Array, at_s: F64Array) -> I64Array:
    """Index of the latest sample at or before each time in `at_s` (the first before it)."""
    s = _ascending(sample_s)
    t = np.asarray(at_s, dtype=np.float64)
    return np.clip(np.searchsorted(s, t, side="right") - 1, 0, len(s) - 1).astype(np.int64)


@dataclass(frozen=True)
class FramePlan:
    """Per frame (K + 1,): its recorded time, the hose samples around it and the weight of
    the later one, and the robot sample it shows."""

    times_s: F64Array
    hose_before: I64Array
    hose_after: I64Array
    hose_weight: F64Array
    robot: I64Array


def plan_frames(
    hose_s: F64Array,
    robot_s: F64Array,
    fps: float,
    *,
    speed: float = 1.0,
    within_s: tuple[float, float] | None = None,
) -> FramePlan:
    """Frames over the span both streams cover (cut to `within_s` if given): the hose
    interpolated between its samples, the robot's latest sample."""
    hose = _ascending(hose_s)
    robot = _ascending(robot_s)
    start, end = max(hose[0], robot[0]), min(hose[-1], robot[-1])
    if within_s is not None:
        start, end = max(start, within_s[0]), min(end, within_s[1])
    if end < start:
        raise ValueError(
            f"the hose ({hose[0]:.3f}–{hose[-1]:.3f} s) and the robot "
            f"({robot[0]:.3f}–{robot[-1]:.3f} s) share no time"
            + ("" if within_s is None else f" within {within_s[0]:.3f}–{within_s[1]:.3f} s")
        )
    times = frame_times_s(float(start), float(end), fps, speed)
    lo, hi, w = between(hose, times)
    return FramePlan(times, lo, hi, w, latest(robot, times))
