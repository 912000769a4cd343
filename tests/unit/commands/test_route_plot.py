"""The route pictures: every clip and solid in both views, the side view unrolled along the
cable, phases in their colours, the legend outside and in words, units on the axes."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.patches import Rectangle

from services.commands.route_plot import (
    PHASE_STYLE,
    PLANNED,
    plot_route,
    plot_routes,
    route_figure,
    routes_figure,
)
from shared.abort_reasons import AbortReason
from shared.messages import PhaseStart, RouteSummary, SimTruth
from shared.route_phases import RoutePhase
from shared.scene import Scene, parse_scene
from shared.testing import two_clip_scene_data

from .picture_checks import (
    assert_legends_in_words,
    assert_legends_outside,
    assert_units,
    gids,
)


def _along_y() -> Scene:
    """Three clips and two obstacles laid along +y (x nearly constant)."""
    data = two_clip_scene_data()
    clips = [
        {"position_m": [0.4, 0.2, 0.1], "heading_rad": math.pi / 2, "arc_to_next_m": 0.22},
        {"position_m": [0.42, 0.4, 0.1], "heading_rad": math.pi / 2, "arc_to_next_m": 0.22},
        {"position_m": [0.4, 0.6, 0.1], "heading_rad": math.pi / 2},
    ]
    data["clips"] = [{**c, "radius_m": 0.015} for c in clips]
    data["obstacles"] = [
        {"top_m": [0.46, 0.3, 0.12], "radius_m": 0.01},
        {"top_m": [0.35, 0.5, 0.14], "radius_m": 0.02},
    ]
    data["cable"] = {**data["cable"], "length_m": 0.74, "first_clip_arc_m": 0.15}  # type: ignore[dict-item]
    return parse_scene(data)


def _summary(scene: Scene, outcome: str = "routed") -> RouteSummary:
    a, b = (np.array(c.position_m) for c in (scene.clips[0], scene.clips[-1]))
    t = np.linspace(0.0, 1.0, 60)[:, None]
    path = a + t * (b - a) + [0.0, 0.0, 0.01]
    return RouteSummary(
        route_id="r",
        outcome=outcome,
        cause=None if outcome == "routed" else AbortReason.PLANNER_STUCK,
        reason="" if outcome == "routed" else "planner stuck: no_progress",
        clips_inserted=(2,),
        collisions=0,
        max_bending_strain=0.01,
        steps=3,
        compute_s=0.1,
        motion_s=1.0,
        executed_path_m=path,
        planned_paths_m=(path[10:30],),
        phases=(
            PhaseStart(phase=RoutePhase.APPROACH, start=0),
            PhaseStart(phase=RoutePhase.SLIDING, start=5),
            PhaseStart(phase=RoutePhase.CLIPPING, start=28),
            PhaseStart(phase=RoutePhase.SLIDING, start=35),
        ),
    )


def _truth(scene: Scene) -> SimTruth:
    a, b = (np.array(c.position_m) for c in (scene.clips[0], scene.clips[-1]))
    hose = a + np.linspace(-0.2, 1.2, 61)[:, None] * (b - a)
    n = len(scene.clips)
    return SimTruth(
        sim_time_s=1.0,
        centreline_m=hose,
        captured=(True,) * n,
        clip_forces_n=np.zeros((n - 2, 3)),
    )


def test_every_clip_and_solid_is_drawn_in_both_views() -> None:
    scene = _along_y()
    view = route_figure(scene, _summary(scene), _truth(scene))
    try:
        wanted = {"clip 1", "clip 2", "clip 3", "obstacle 1", "obstacle 2"}
        assert wanted <= gids(view.top)
        assert wanted <= gids(view.side)
    finally:
        view.close()


def test_the_side_view_unrolls_a_scene_laid_along_y() -> None:
    scene = _along_y()
    view = route_figure(scene, _summary(scene), _truth(scene))
    try:
        bars = {
            p.get_gid(): p for p in view.side.patches if isinstance(p, Rectangle) and p.get_gid()
        }
        centres = [bars[f"clip {i}"].get_x() + scene.clips[0].radius_m for i in (1, 2, 3)]
        np.testing.assert_allclose(centres, scene.clip_arcs_m())  # 0.15, 0.37, 0.59 m apart
        hose = next(line for line in view.side.lines if line.get_color() == "tab:green")
        np.testing.assert_allclose(np.asarray(hose.get_xdata())[[0, -1]], [0.0, 0.74])
    finally:
        view.close()


def test_phases_have_their_colours_and_the_ends_are_marked(tmp_path: Path) -> None:
    scene = _along_y()
    summary = _summary(scene)
    styles = [PHASE_STYLE[p.phase] for p in summary.phases]
    view = route_figure(scene, summary, _truth(scene))
    try:
        colours = {line.get_color() for line in view.top.lines}
        assert {c for c, _ in styles} <= colours
        view.finish(view.title, str(tmp_path / "p.png"))  # draws the legend
        labels = {t.get_text() for t in view.fig.legends[0].get_texts()}
        assert {label for _, label in styles} <= labels
        assert {"start of the TCP path", "end of the TCP path"} <= labels
        assert PLANNED in labels
    finally:
        view.close()


@pytest.mark.parametrize("many", [False, True], ids=["one run", "several runs"])
def test_legend_outside_in_words_and_units_on_the_axes(many: bool, tmp_path: Path) -> None:
    scene = _along_y()
    runs = [("a", _summary(scene)), ("b", _summary(scene, "aborted"))]
    view = routes_figure(scene, runs) if many else route_figure(scene, runs[0][1], None)
    try:
        view.finish(view.title, str(tmp_path / "p.png"))
        assert_legends_outside(view.fig, [view.top, view.side])
        assert_legends_in_words(view.fig)
        for ax in (view.top, view.side):
            assert_units(ax)
    finally:
        view.close()


def test_pictures_are_png_files(tmp_path: Path) -> None:
    scene = _along_y()
    one, many = tmp_path / "one.png", tmp_path / "many.png"
    plot_route(scene, _summary(scene), _truth(scene), str(one))
    plot_routes(scene, [("a", _summary(scene)), ("b", _summary(scene, "aborted"))], str(many))
    for f in (one, many):
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not plt.get_fignums()  # every figure closed


def test_a_summary_without_phases_draws_one_path() -> None:
    scene = _along_y()
    summary = _summary(scene).model_copy(update={"phases": ()})
    view = route_figure(scene, summary, None)
    try:
        executed = [line for line in view.top.lines if line.get_color() == "black"]
        assert len(executed) == 1
        assert len(executed[0].get_xdata()) == len(summary.executed_path_m)
    finally:
        view.close()
