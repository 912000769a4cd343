"""The generator's feasibility checks: clips apart, solids apart, no solid on the cable."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from services.commands.cell_room import generator_cell
from services.commands.scene_checks import (
    Reason,
    clips_overlap,
    obstacle_gaps_m,
    obstacles_overlap,
    solid_on_cable,
)
from services.commands.scene_draw import Ranges
from services.commands.scene_generator import Candidate, check
from services.commands.scene_shapes import stage_shapes, surface_gaps_m
from shared.cell_config import load_cell
from shared.scene import BoardPose, Obstacle, Scene, Solid, load_scene

REPO = Path(__file__).resolve().parents[3]
SCENARIOS = REPO / "deploy" / "scenarios"


def _default() -> Scene:
    return load_scene(SCENARIOS / "default.yaml")


def _names(n: int) -> list[str]:
    return [f"stage {j}" for j in range(n)]


def test_surface_gaps_beside_above_and_inside_a_solid() -> None:
    solid = Solid(top_m=(0.0, 0.0, 0.1), radius_m=0.02)
    points = np.array(
        [
            [0.05, 0.0, 0.05],  # beside the cylinder: 5 cm from the axis
            [0.0, 0.0, 0.15],  # above the apex: 5 cm above the cap's centre
            [0.03, 0.0, 0.14],  # beside the cap: (3, 4) cm from its centre
            [0.01, 0.0, 0.0],  # inside
        ]
    )
    gaps = surface_gaps_m(points, (solid,))[:, 0]
    assert gaps == pytest.approx([0.03, 0.03, 0.03, -0.01], abs=1e-15)


def test_overlapping_clips_are_rejected_naming_them() -> None:
    scene = _default()
    clips = list(scene.clips)
    x, y, z = clips[0].position_m
    clips[2] = clips[2].model_copy(update={"position_m": (x + 0.029, y, z)})
    problem = clips_overlap(scene.model_copy(update={"clips": tuple(clips)}))
    assert problem is not None
    assert problem.reason is Reason.CLIPS_OVERLAP
    assert problem.detail.startswith("clips 1 and 3 overlap: 0.0290 m apart")
    assert clips_overlap(scene) is None


def test_an_obstacle_overlapping_a_clip_or_an_obstacle_is_rejected() -> None:
    clips = _default().clips
    x, y, _ = clips[1].position_m
    on_clip = Obstacle(top_m=(x, y + 0.03, 0.05), radius_m=0.02)
    problem = obstacles_overlap(clips, (on_clip,))
    assert problem is not None
    assert problem.reason is Reason.OBSTACLES_OVERLAP
    assert problem.detail.startswith("obstacle 1 overlaps clip 2")
    apart = Obstacle(top_m=(x, y + 0.2, 0.05), radius_m=0.02)
    beside = Obstacle(top_m=(x + 0.03, y + 0.2, 0.05), radius_m=0.02)
    assert obstacles_overlap(clips, (apart,)) is None
    problem = obstacles_overlap(clips, (apart, beside))
    assert problem is not None
    assert problem.detail.startswith("obstacle 2 overlaps obstacle 1")


def test_the_clips_holding_the_cable_are_not_a_crossing() -> None:
    scene = _default()
    stages = stage_shapes(scene)
    assert solid_on_cable(scene, stages, _names(len(stages)), 0.0) is None


def test_an_intermediate_clip_on_the_rest_shape_is_a_crossing() -> None:
    """Configuration II's clip 3 stands on the tube's rest shape (it lies on the bow once
    clip 2 holds the tube): as a board, the tube could not lie there."""
    scene = load_scene(SCENARIOS / "config-2.yaml")
    stages = stage_shapes(scene)
    problem = solid_on_cable(scene, stages, _names(len(stages)), 0.0)
    assert problem is not None
    assert problem.reason is Reason.CLIP_ON_CABLE
    assert problem.detail.startswith("the stage 0 runs into clip 3 at arc")


def _with_obstacle_on_rest_shape(scene: Scene, offset_m: float, rise_m: float) -> Scene:
    """`scene` with an obstacle `offset_m` from its rest shape's middle, across the bow."""
    rest = stage_shapes(scene)[0]
    arc = 0.5 * (rest.clip_arcs_m[0] + rest.clip_arcs_m[-1])
    point, tangent = rest.curve.point(arc), rest.curve.tangent(arc)
    across = np.array([-tangent[1], tangent[0]]) / math.hypot(tangent[0], tangent[1])
    xy = point[:2] + offset_m * across
    top = (float(xy[0]), float(xy[1]), float(point[2] + rise_m))
    return scene.model_copy(update={"obstacles": (Obstacle(top_m=top, radius_m=0.01),)})


def test_an_obstacle_on_the_cable_is_a_crossing() -> None:
    scene = _with_obstacle_on_rest_shape(_default(), 0.012, 0.02)
    stages = stage_shapes(scene)
    problem = solid_on_cable(scene, stages, ["rest shape", "routed shape"], 0.0)
    assert problem is not None
    assert problem.reason is Reason.OBSTACLE_ON_CABLE
    assert problem.detail.startswith("the rest shape runs into obstacle 1")
    assert obstacle_gaps_m(scene, stages)[0] == pytest.approx(0.002, abs=2e-4)


def _cell_candidate(scene: Scene) -> Candidate:
    """`scene` as a generated candidate drawn in the world frame (identity board pose)."""
    return Candidate(
        seed=0, index=0, attempt=0, board=scene, pose=BoardPose(position_m=(0.0, 0.0, 0.0))
    )


@pytest.mark.parametrize(
    ("offset_m", "reason"),
    [
        (0.012, Reason.OBSTACLE_ON_CABLE),  # its surface 2 mm from the centreline
        (0.02, Reason.OBSTACLE_TOO_CLOSE),  # 1 cm
        (0.1, Reason.OBSTACLE_TOO_FAR),  # 9 cm, and farther still from the routed shape
    ],
)
def test_the_generator_rejects_an_obstacle_on_or_off_the_cable(
    offset_m: float, reason: Reason
) -> None:
    """Outside the bow (y > 0): the routed shape, pulled in by clip 2, is farther."""
    scene = _with_obstacle_on_rest_shape(_default(), offset_m, 0.02)
    cell = generator_cell(load_cell(REPO / "deploy" / "cells" / "sim.yaml"))
    problem = check(_cell_candidate(scene), Ranges(), cell)
    assert problem is not None
    assert problem.reason is reason
    assert problem.detail.startswith("soft: ")


def test_the_generator_accepts_the_default_scene_with_an_obstacle_4_cm_off() -> None:
    scene = _with_obstacle_on_rest_shape(_default(), 0.05, 0.02)
    cell = generator_cell(load_cell(REPO / "deploy" / "cells" / "sim.yaml"))
    assert check(_cell_candidate(scene), Ranges(), cell) is None


def test_a_hose_sagging_onto_the_board_is_rejected() -> None:
    """The default scene's rest shape sags to 9.7 cm: a board 9.5 cm up is under the hose."""
    scene = _default()
    stages = stage_shapes(scene)
    names = _names(len(stages))
    assert solid_on_cable(scene, stages, names, 0.09) is None
    problem = solid_on_cable(scene, stages, names, 0.095)
    assert problem is not None
    assert problem.reason is Reason.CABLE_ON_BOARD
    assert problem.detail.startswith("the stage 0 sags onto the board at arc")
