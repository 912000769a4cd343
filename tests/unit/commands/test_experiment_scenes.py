"""The experiment scenes show what the paper's configurations show, checked offline.

(a) In every configuration the clip lies close to the cable: the baseline, following the
cable by touch to where it grasps it for the clip (30 mm of arc before it), leaves a finger
less than 5 mm from the clip's enclosing cylinder (3.8, −0.7 and 3.8 mm offline, on the
rest shape), less than ΔS's error and the cable's sag, which put a finger on the clip's
jaw in the simulated cell in some runs (see the README's experiments).
(b) In Configuration III the obstacles' repulsive regions close the way unreshaped (and
with Γ_min = 2·d_h): the planner is stuck in front of them; reshaped with the paper's
Γ_min of 5 to 8.75 cm it passes between them with the fingers clear.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from services.field_planner.plan import PlanOutcome, obstructions_of, plan_step
from services.shape_estimator.estimate import TcpHold, estimate_shape
from shared.curve import CableCurve
from shared.scene import Scene, load_scene

from .scene_checks import baseline_gap_m, rest_curve

SCENARIOS = Path(__file__).resolve().parents[3] / "deploy" / "scenarios"


def _scene(n: int) -> Scene:
    return load_scene(SCENARIOS / f"config-{n}.yaml")


@pytest.mark.parametrize("n", [1, 2, 3])
def test_the_baseline_leaves_a_finger_within_5_mm_of_a_solid(n: int) -> None:
    assert baseline_gap_m(_scene(n)) < 0.005


def _first_step(scene: Scene, **field: object) -> tuple[PlanOutcome, float, float]:
    """One planning step of Δχ = 8 cm from the grasp (6 cm past clip 1), aligned."""
    curve = rest_curve(scene, [0, len(scene.clips) - 1])
    arc = curve.closest_arc(np.asarray(scene.clips[0].position_m)) + 0.06
    p = np.asarray(curve.point(arc), dtype=np.float64)
    t = curve.tangent(arc)
    yaw = float(np.arctan2(t[1], t[0]))
    q = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    shape = estimate_shape(
        scene, [0, len(scene.clips) - 1], TcpHold(p, q, 0.06), scene.planner.shape
    )
    params = scene.planner.field.model_copy(update=field)
    r = plan_step(
        p, q, 0.08, CableCurve(shape.nodes_m), obstructions_of(scene), params, scene.planner.gripper
    )
    reached_x = float(r.goal_positions_m[-1][0]) if len(r.goal_positions_m) else float(p[0])
    return r.outcome, r.clearance_m, reached_x


@pytest.mark.parametrize("field", [{"reshape": False}, {"gamma_min_m": 0.10}])
def test_configuration_iii_is_stuck_in_front_of_the_obstacles_unreshaped(
    field: dict[str, object],
) -> None:
    scene = _scene(3)
    outcome, clearance, x = _first_step(scene, **field)
    assert outcome is PlanOutcome.NO_PROGRESS
    assert clearance >= 0.0
    assert x < float(np.mean([o.top_m[0] for o in scene.obstacles]))  # before the gap


@pytest.mark.parametrize("gamma_min", [0.05, 0.0625, 0.075, 0.0875])
def test_configuration_iii_passes_between_the_obstacles_reshaped(gamma_min: float) -> None:
    scene = _scene(3)
    outcome, clearance, x = _first_step(scene, reshape=True, gamma_min_m=gamma_min)
    assert outcome is PlanOutcome.REACHED
    assert clearance >= 0.0
    assert x > max(o.top_m[0] for o in scene.obstacles)
