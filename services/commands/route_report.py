"""What `route` and `start` print: the live status line while a route runs, then the summary.

The status line is state, clip k of N (the clip being approached, numbered from 1 as
users count clips), step and elapsed time. On a terminal it is rewritten in place (at most
`REDRAW_S` apart) and cleared before the summary; otherwise a line is written each time the
state or the clip changes, so a log stays short.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TextIO

from services.commands.exit_codes import EXIT_DONE, EXIT_FAILED
from shared.messages import RouteSummary, RoutingStatus, SimTruth
from shared.scene import Scene

REDRAW_S = 0.1


def held_clips(scene: Scene, truth: SimTruth | None) -> tuple[int, ...] | None:
    """The intermediate clips (numbered from 1) holding the hose in the simulated truth."""
    if truth is None:
        return None
    return tuple(k + 1 for k in range(1, len(scene.clips) - 1) if truth.captured[k])


def status_text(status: RoutingStatus, n_clips: int, elapsed_s: float) -> str:
    """One status line: `moving  clip 2 of 3  step 4  12.3 s`."""
    clip = "-" if status.next_clip is None else str(status.next_clip + 1)
    return f"{status.state:<12s} clip {clip} of {n_clips}  step {status.step}  {elapsed_s:.1f} s"


class StatusLine:
    """The live status of one route on `stream` (stderr by default)."""

    def __init__(
        self,
        n_clips: int,
        stream: TextIO | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.n_clips = n_clips
        self.stream = stream if stream is not None else sys.stderr
        self.clock = clock
        self.started = clock()
        self.tty = self.stream.isatty()
        self._drawn_at: float | None = None
        self._last: tuple[str, int | None] | None = None

    def show(self, status: RoutingStatus) -> None:
        """Draw `status` (on a terminal at most every REDRAW_S; else on a change only)."""
        now = self.clock()
        text = status_text(status, self.n_clips, now - self.started)
        if self.tty:
            if self._drawn_at is not None and now - self._drawn_at < REDRAW_S:
                return
            self.stream.write("\r\x1b[K" + text)
            self._drawn_at = now
        else:
            seen = (status.state, status.next_clip)
            if seen == self._last:
                return
            self._last = seen
            self.stream.write(text + "\n")
        self.stream.flush()

    def close(self) -> None:
        """Clear a line drawn on a terminal (the summary comes next)."""
        if self.tty and self._drawn_at is not None:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
            self._drawn_at = None


def summary_dict(summary: RouteSummary) -> dict[str, Any]:
    """The JSON summary."""
    return {
        "outcome": summary.outcome,
        "cause": summary.cause,
        "reason": summary.reason,
        "clips_inserted": list(summary.clips_inserted),
        "collisions": summary.collisions,
        "max_bending_strain": summary.max_bending_strain,
        "steps": summary.steps,
        "compute_s": round(summary.compute_s, 3),
        "motion_s": round(summary.motion_s, 3),
        "recoveries": [t.model_dump(mode="json") for t in summary.recoveries],
        "executed_path_m": summary.executed_path_m.round(5).tolist(),
    }


def report(
    scene: Scene,
    summary: RouteSummary,
    truth: SimTruth | None,
    *,
    picture: Path,
    json_file: Path | None,
    truth_required: bool = True,
) -> int:
    """Print the summary, write the JSON and the picture; EXIT_DONE when routed and (in a
    simulated cell, `truth_required`) every inserted clip holds the hose in the truth."""
    total = len(scene.clips) - 2
    reason = f" ({summary.reason})" if summary.reason else ""
    print(f"outcome            {summary.outcome}{reason}")
    inserted = list(summary.clips_inserted)
    print(f"clips inserted     {len(inserted)}/{total} {inserted}")
    held = held_clips(scene, truth)
    print(f"holding (truth)    {'unknown' if held is None else list(held)}")
    print(f"collisions         {summary.collisions}")
    print(f"max bending strain {summary.max_bending_strain:.4f}")
    print(f"steps              {summary.steps}")
    if summary.recoveries:
        done = ", ".join(f"{t.kind} {t.recovered}/{t.entered}" for t in summary.recoveries)
        print(f"recovered/entered  {done}")
    print(f"compute / motion   {summary.compute_s:.2f} s / {summary.motion_s:.2f} s")
    if json_file is not None:
        json_file.write_text(json.dumps(summary_dict(summary), indent=1))
    from services.commands.route_plot import plot_route

    plot_route(scene, summary, truth, str(picture))
    print(f"picture            {picture}")
    holding = held == summary.clips_inserted if truth_required or held is not None else True
    routed = summary.outcome == "routed" and holding
    return EXIT_DONE if routed else EXIT_FAILED
