"""The planner service's reply (`field_planner.app.answer`): the path's clearance in it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from services.field_planner.app import answer, plan
from shared.gripper import GripperGeometry
from shared.messages import LocalShapeEstimate, PlanRequest, Pose
from shared.scene import Scene, load_scene

SCENE = load_scene(Path(__file__).resolve().parents[3] / "deploy" / "scenarios" / "config-3.yaml")
STRAIGHT = LocalShapeEstimate(alpha_rad=0.0, q_m=0.0, gamma_rad=0.0)


def _request(scene: Scene, tcp_m: np.ndarray, lookahead_m: float = 0.03) -> PlanRequest:
    return PlanRequest(
        request_id=1,
        scene=scene,
        tcp=Pose.of(tcp_m, [1.0, 0.0, 0.0, 0.0]),
        lookahead_m=lookahead_m,
        local=STRAIGHT,
        field=scene.planner.field,
        gripper=GripperGeometry(),
        approach_clip=1,
    )


def test_a_step_towards_the_post_reports_the_fingers_gap_to_it() -> None:
    post = np.array(SCENE.obstacles[-1].top_m)
    tcp = post + np.array([-0.05, 0.035, -0.02])  # 5 cm before it, 3.5 cm to its side
    req = _request(SCENE, tcp)
    reply = answer(req)
    planned, _ = plan(req)
    assert reply.clearance_m is not None
    assert reply.clearance_m == pytest.approx(planned.clearance_m)
    # The fingers come within a centimetre of the post, no nearer than the planner allows.
    assert 0.0 <= reply.clearance_m < 0.01


def test_a_step_with_no_solid_within_reach_reports_none() -> None:
    data = SCENE.model_dump(mode="json")
    data["obstacles"] = []
    far = Scene.model_validate(data)
    start = np.array(far.clips[0].position_m) + np.array([0.0, 0.0, 0.08])  # above it all
    reply = answer(_request(far, start))
    assert reply.clearance_m is None
