"""The paper's failure case: Configuration III without reshaping, where the plain planner is
stuck in front of the obstacle pair, planned through the service's `plan` with escape on."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from services.field_planner.app import answer, plan
from services.field_planner.plan import PlanOutcome
from services.shape_estimator.estimate import TcpHold, estimate_shape
from shared.curve import CableCurve
from shared.gripper import GripperGeometry
from shared.messages import LocalShapeEstimate, PlanRequest, Pose
from shared.scene import Scene, load_scene

SCENE = load_scene(Path(__file__).resolve().parents[3] / "deploy" / "scenarios" / "config-3.yaml")
ARCS_M = np.round(np.arange(0.03, 0.115, 0.01), 3)  # TCP past clip 1, up to the pair
LOOKAHEADS_M = (0.02, 0.04, 0.06, 0.08)  # Δχ up to its cap (LookaheadParams.max_m)


def _unshaped(**field: object) -> Scene:
    """Configuration III with its field changed (no reshaping, `cableroute experiments`)."""
    f = SCENE.planner.field.model_copy(update=field)
    return SCENE.model_copy(update={"planner": SCENE.planner.model_copy(update={"field": f})})


def _requests(scene: Scene) -> list[PlanRequest]:
    """Steps from the TCP on the cable, s past clip 1, towards the grasp point before clip 2:
    S_F held by the end clips and the gripper, as the supervisor asks (approach_clip = 1)."""
    clipped = [0, len(scene.clips) - 1]
    rest = CableCurve(estimate_shape(scene, clipped, None, scene.planner.shape).nodes_m)
    gripper = GripperGeometry()
    out = []
    for s in ARCS_M:
        arc = rest.closest_arc(np.asarray(scene.clips[0].position_m)) + float(s)
        p = np.asarray(rest.point(arc), dtype=np.float64)
        t = rest.tangent(arc)
        yaw = float(np.arctan2(t[1], t[0]))
        q = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
        hold = TcpHold(p, q, float(s), gripper.pad_length_m)
        held = estimate_shape(scene, clipped, hold, scene.planner.shape)
        out += [
            PlanRequest(
                request_id=1,
                scene=scene,
                tcp=Pose.of(p, q),
                lookahead_m=d,
                local=LocalShapeEstimate(alpha_rad=0.0, q_m=0.0, gamma_rad=0.0),
                shape_nodes_m=held.nodes_m,
                field=scene.planner.field,
                gripper=gripper,
                approach_clip=1,
            )
            for d in LOOKAHEADS_M
        ]
    return out


@pytest.mark.parametrize(
    "field", [{"reshape": False}, {"gamma_min_m": 0.10}], ids=["no-reshape", "gamma-2dh"]
)
def test_every_stuck_step_before_the_pair_escapes_with_clearance_held(
    field: dict[str, object],
) -> None:
    stuck = 0
    requests = _requests(_unshaped(**field))
    for req in requests:
        plain, _ = plan(req)
        if plain.outcome is PlanOutcome.REACHED:
            continue
        stuck += 1
        assert plain.outcome is PlanOutcome.NO_PROGRESS
        assert plain.stuck_at_m is not None
        assert 0.38 < plain.stuck_at_m[0] < 0.4  # in front of the pair (x 0.3975, 0.4279)
        out, _ = plan(req.model_copy(update={"escape": True}))
        assert out.outcome is PlanOutcome.REACHED, (req.tcp.position_m, req.lookahead_m)
        np.testing.assert_allclose(out.path_m[-1], out.target_m, atol=1e-9)
        assert out.escape_steps > 0
        assert out.n_steps <= req.field.max_steps
        # Every body keeps clear of every solid (right past clip 1 the TCP starts in its
        # grown core, the plain path too: then it only comes out of it).
        assert out.clearance_m >= min(0.0, plain.clearance_m)
    assert stuck >= len(requests) // 3  # the failure case is there to be escaped


def test_the_service_passes_escape_through_and_reports_its_steps() -> None:
    req = _requests(_unshaped(reshape=False))[-1]  # 11 cm past clip 1, Δχ 8 cm: stuck
    plain = answer(req)
    assert plain.outcome == "no_progress"
    assert plain.escape_steps == 0
    escaped = answer(req.model_copy(update={"escape": True}))
    assert escaped.outcome == "reached"
    assert escaped.escape_steps > 0
    assert escaped.clearance_m is not None
    assert escaped.clearance_m >= 0.0
