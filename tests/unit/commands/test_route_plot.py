"""The route pictures are written for one run and for a sweep."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from services.commands.route_plot import plot_route, plot_routes
from shared.abort_reasons import AbortReason
from shared.messages import RouteSummary, SimTruth
from shared.testing import two_clip_scene


def _summary(outcome: str) -> RouteSummary:
    path = np.column_stack([np.linspace(0.3, 0.8, 50), np.zeros(50), np.full(50, 0.1)])
    return RouteSummary(
        route_id="r",
        outcome=outcome,
        cause=None if outcome == "routed" else AbortReason.PLANNER_STUCK,
        reason="" if outcome == "routed" else "planner stuck: no_progress",
        clips_inserted=(),
        collisions=0,
        max_bending_strain=0.01,
        steps=3,
        compute_s=0.1,
        motion_s=1.0,
        executed_path_m=path,
        planned_paths_m=(path[:10],),
    )


def test_pictures_are_png_files(tmp_path: Path) -> None:
    scene = two_clip_scene()
    truth = SimTruth(
        sim_time_s=1.0,
        centreline_m=np.tile([0.5, 0.0, 0.1], (61, 1)),
        captured=(True, True),
        clip_forces_n=np.zeros((0, 3)),
    )
    one, many = tmp_path / "one.png", tmp_path / "many.png"
    plot_route(scene, _summary("routed"), truth, str(one))
    plot_routes(scene, [("a", _summary("routed")), ("b", _summary("aborted"))], str(many))
    for f in (one, many):
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
