"""The clip being approached repels only while O_T lies outside its repulsive region."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from services.field_planner.app import plan
from services.field_planner.plan import PlanOutcome, obstructions_of
from services.shape_estimator.estimate import TcpHold, estimate_shape
from shared.curve import CableCurve
from shared.errors import RequestError
from shared.gripper import GripperGeometry
from shared.messages import LocalShapeEstimate, PlanRequest, Pose
from shared.scene import Scene, load_scene

SCENARIOS = Path(__file__).resolve().parents[3] / "deploy" / "scenarios"


def config_1(falloff_m: float) -> Scene:
    scene = load_scene(SCENARIOS / "config-1.yaml")
    field = scene.planner.field.model_copy(update={"falloff_m": falloff_m})
    return scene.model_copy(update={"planner": scene.planner.model_copy(update={"field": field})})


def request(scene: Scene, approach: int | None) -> PlanRequest:
    """A step from 13 cm of cable past clip 1 towards the grasp point before clip 2."""
    clipped = [0, len(scene.clips) - 1]
    rest = CableCurve(estimate_shape(scene, clipped, None, scene.planner.shape).nodes_m)
    arc = rest.closest_arc(np.asarray(scene.clips[0].position_m)) + 0.13
    p = np.asarray(rest.point(arc), dtype=np.float64)
    t = rest.tangent(arc)
    yaw = float(np.arctan2(t[1], t[0]))
    q = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    held = estimate_shape(scene, clipped, TcpHold(p, q, 0.13), scene.planner.shape)
    return PlanRequest(
        request_id=1,
        scene=scene,
        tcp=Pose.of(p, q),
        lookahead_m=0.04,
        local=LocalShapeEstimate(alpha_rad=0.0, q_m=0.0, gamma_rad=0.0),
        shape_nodes_m=held.nodes_m,
        field=scene.planner.field,
        gripper=GripperGeometry(),
        approach_clip=approach,
    )


def test_a_passive_clip_is_left_out_of_the_obstructions() -> None:
    scene = config_1(0.09)
    every = obstructions_of(scene)
    assert len(every) == 4  # three clips, then the post
    assert every[3].falloff_m == scene.obstacles[0].falloff_m
    kept = obstructions_of(scene, (1,))
    np.testing.assert_allclose(
        [o.top_m for o in kept], [every[0].top_m, every[2].top_m, every[3].top_m]
    )
    with pytest.raises(ValueError, match="passive clip 3"):
        obstructions_of(scene, (3,))


def test_the_clip_ahead_traps_the_planner_in_its_ring_unless_it_is_the_one_approached() -> None:
    scene = config_1(0.09)  # Configuration I's widest repulsive radius
    trapped, _ = plan(request(scene, None))
    free, _ = plan(request(scene, 1))
    far, _ = plan(request(scene, 2))  # clip 3 is too far for O_T to lie in its region
    assert trapped.outcome is PlanOutcome.NO_PROGRESS
    assert free.outcome is PlanOutcome.REACHED
    clip = np.asarray(scene.clips[1].position_m)
    gap = np.linalg.norm(free.goal_positions_m[-1][:2] - clip[:2])
    assert gap < np.linalg.norm(trapped.goal_positions_m[-1][:2] - clip[:2])
    assert far.outcome is PlanOutcome.NO_PROGRESS
    np.testing.assert_allclose(far.path_m, trapped.path_m)


def test_a_passive_clip_the_scene_does_not_have_is_an_invalid_request() -> None:
    with pytest.raises(RequestError, match="passive clip 7"):
        plan(request(config_1(0.05), 7))
