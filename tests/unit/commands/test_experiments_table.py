"""The experiments table: a run succeeds only when the simulated truth agrees."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from services.commands.experiments import Run, _markdown, _row
from services.commands.route_report import held_clips
from shared.abort_reasons import AbortReason
from shared.messages import RouteSummary, SimTruth
from shared.scene import load_scene

SCENARIOS = Path(__file__).resolve().parents[3] / "deploy" / "scenarios"


def summary(outcome: str, clips: tuple[int, ...], collisions: int = 0) -> RouteSummary:
    return RouteSummary(
        route_id="r",
        outcome=outcome,
        cause=None if outcome == "routed" else AbortReason.PLANNER_STUCK,
        reason="" if outcome == "routed" else "planner stuck: no_progress",
        clips_inserted=clips,
        collisions=collisions,
        max_bending_strain=0.02,
        steps=5,
        compute_s=0.1,
        motion_s=9.0,
        executed_path_m=np.zeros((2, 3)),
    )


def truth(captured: tuple[bool, ...]) -> SimTruth:
    n = len(captured)
    return SimTruth(
        sim_time_s=1.0,
        centreline_m=np.zeros((3, 3)),
        captured=captured,
        clip_forces_n=np.zeros((n - 2, 3)),
    )


def test_held_clips_counts_the_intermediate_clips_holding_the_hose_from_1() -> None:
    scene = load_scene(SCENARIOS / "config-2.yaml")  # four clips, two intermediate
    assert held_clips(scene, truth((True, True, False, True))) == (2,)
    assert held_clips(scene, truth((True, True, True, True))) == (2, 3)
    assert held_clips(scene, None) is None


def test_a_route_the_supervisor_calls_routed_fails_when_a_clip_does_not_hold() -> None:
    run = Run("I", "d_h 0.05 m", "field", {"falloff_m": 0.05})
    good = _row(run, summary("routed", (2,)), (2,))
    missed = _row(run, summary("routed", (2,)), ())
    unknown = _row(run, summary("routed", (2,)), None)
    stuck = _row(run, summary("aborted", ()), ())
    failed = _row(run, None, None)
    assert [r["success"] for r in (good, missed, unknown, stuck, failed)] == [1, 0, 0, 0, 0]
    assert (missed["held"], unknown["held"], stuck["stuck"]) == ("", "?", 1)
    table = _markdown([good, missed, stuck])
    assert "| I | d_h 0.05 m | field | routed | 2 |  | 0 | 0 | 0.02 |" in table
    assert "| I | field | 1 | 0 | 1 | 3 |" in table
