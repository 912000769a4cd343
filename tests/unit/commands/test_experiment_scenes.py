"""The experiment scenes show what the paper's configurations show, checked offline.

(a) In every configuration a solid stands within a finger's reach of the cable's rest
shape before the grasp point (a post in I and II, the third obstacle in III): the
baseline, following the cable by touch, runs a finger into it (−5.2, −5.2 and −7.2 mm
offline, on the rest shape; it did in the simulated cell, see the README's experiments).
(b) The field strategy's steps (`scene_checks.field_walk`) get past it to the final slide
before clip 2 for every value each configuration's sweep takes, the planned paths
within a millimetre of the planner's footprint (the fixed 4 mm steps graze the grown
solid by up to 0.6 mm there; the footprint is a disc round the fingers' corners, a few
millimetres wider than the fingers themselves).
(c) In Configuration III the first two obstacles' repulsive regions close the way
unreshaped (and with Γ_min = 2·d_h): the planner is stuck in front of them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shared.scene import Scene, load_scene

from .scene_checks import baseline_gap_m, field_walk

SCENARIOS = Path(__file__).resolve().parents[3] / "deploy" / "scenarios"
FOOTPRINT_GRAZE_M = 0.001


def _run(n: int, **field: object) -> tuple[int, dict[str, object]]:
    return n, field


SWEEPS = [
    *[_run(1, falloff_m=d_h) for d_h in (0.05, 0.06, 0.07, 0.08, 0.09)],
    *[_run(2, w_local=w, w_global=round(1.0 - w, 1)) for w in (1.0, 0.7, 0.5, 0.3, 0.0)],
    *[_run(3, reshape=True, gamma_min_m=g) for g in (0.05, 0.0625, 0.075, 0.0875)],
]


def _scene(n: int) -> Scene:
    return load_scene(SCENARIOS / f"config-{n}.yaml")


@pytest.mark.parametrize("n", [1, 2, 3])
def test_the_baseline_runs_a_finger_into_a_solid(n: int) -> None:
    assert baseline_gap_m(_scene(n)) < -0.005


@pytest.mark.parametrize(("n", "field"), SWEEPS)
def test_the_field_gets_past_it_to_the_clip(n: int, field: dict[str, object]) -> None:
    scene = _scene(n)
    walk = field_walk(scene, scene.planner.field.model_copy(update=field))
    assert walk.end == "clip"
    assert walk.clearance_m > -FOOTPRINT_GRAZE_M


@pytest.mark.parametrize("field", [{"reshape": False}, {"gamma_min_m": 0.10}])
def test_configuration_iii_is_stuck_in_front_of_the_obstacles_unreshaped(
    field: dict[str, object],
) -> None:
    scene = _scene(3)
    walk = field_walk(scene, scene.planner.field.model_copy(update=field))
    assert walk.end == "stuck"
    assert walk.clearance_m >= 0.0
    pair_x = float(np.mean([o.top_m[0] for o in scene.obstacles[:2]]))
    assert float(walk.tcp_m[-1][0]) < pair_x  # before the gap
