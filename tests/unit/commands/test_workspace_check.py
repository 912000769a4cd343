"""The workspace check: every point the route takes the TCP to must lie in the cell's box."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from services.cli import main
from services.commands.cell_room import tcp_moves
from services.commands.scene_shapes import stage_shapes
from services.commands.workspace_check import Box, workspace_problems
from shared.scene import BoardPose, Scene, board_to_world, load_scene

REPO = Path(__file__).resolve().parents[3]
SCENARIOS = REPO / "deploy" / "scenarios"
SIM_BOX = Box(min_m=(0.25, -0.35, 0.02), max_m=(0.75, 0.35, 0.45))


def _shifted(scene: Scene, dx_m: float) -> Scene:
    return board_to_world(scene, BoardPose(position_m=(dx_m, 0.0, 0.0)))


def _problems(scene: Scene, box: Box = SIM_BOX) -> list[str]:
    return workspace_problems(scene, stage_shapes(scene), box, tcp_moves())


def test_box_outside_names_the_first_point_and_the_axis() -> None:
    box = Box(min_m=(0.0, 0.0, 0.0), max_m=(1.0, 1.0, 1.0))
    assert box.outside(np.array([[0.5, 0.5, 0.5], [1.0, 0.0, 1.0]])) is None
    why = box.outside(np.array([[0.5, 0.5, 0.5], [0.5, -0.25, 0.5], [2.0, 0.5, 0.5]]))
    assert why == "(0.5000, -0.2500, 0.5000) m is outside the workspace box (y below 0.0000 m)"
    with pytest.raises(ValueError, match="below max_m"):
        Box(min_m=(0.0, 0.0, 1.0), max_m=(1.0, 1.0, 1.0))


@pytest.mark.parametrize("name", ["default", "config-1", "config-2", "config-3"])
def test_the_four_scenarios_fit_the_simulated_cell(name: str) -> None:
    assert _problems(load_scene(SCENARIOS / f"{name}.yaml")) == []


def test_the_last_clip_may_lie_outside_the_box() -> None:
    """The TCP never goes to clip N (config-3's clip 3 stands at x = 0.76 m)."""
    scene = load_scene(SCENARIOS / "config-3.yaml")
    assert scene.clips[-1].position_m[0] > SIM_BOX.max_m[0]
    assert _problems(scene) == []


def test_an_intermediate_clip_outside_the_box_is_named_first() -> None:
    scene = _shifted(load_scene(SCENARIOS / "default.yaml"), 0.3)  # clips at x 0.6, 0.8, 1.0
    problems = _problems(scene)
    assert problems[0] == (
        "clip 2 at (0.8000, 0.0080, 0.1000) m is outside the workspace box (x above 0.7500 m)"
    )
    assert all("clip 1 " not in p for p in problems)


def test_clip_1_outside_the_box_is_named() -> None:
    scene = _shifted(load_scene(SCENARIOS / "default.yaml"), -0.1)
    assert _problems(scene)[0].startswith("clip 1 at (0.2000, 0.0000, 0.1000) m is outside")


def test_the_corridor_leaving_the_box_names_the_clip_it_leads_to() -> None:
    """The default scene's rest shape bows out to y = 6.5 cm between clips at y ≤ 8 mm."""
    box = Box(min_m=(0.25, -0.35, 0.02), max_m=(0.75, 0.05, 0.45))
    problems = _problems(load_scene(SCENARIOS / "default.yaml"), box)
    assert problems[0].startswith("the cable's shape on the way to clip 2 at (")
    assert problems[0].endswith("(y above 0.0500 m)")


def test_the_insertion_going_below_the_floor_is_named() -> None:
    """The presses go press_depth_m (2 cm) below the clip's point at 10 cm."""
    box = Box(min_m=(0.25, -0.35, 0.09), max_m=(0.75, 0.35, 0.45))
    problems = _problems(load_scene(SCENARIOS / "default.yaml"), box)
    assert len(problems) >= 1
    assert all(p.startswith("clip 2's clipping (") for p in problems)
    assert all(p.endswith("(z below 0.0900 m)") for p in problems)
    depth = tcp_moves().clipping.press_depth_m
    assert "(centre) at (" in problems[-1]
    assert f"{0.1 - depth:.4f}) m" in problems[-1]


def test_route_refuses_a_scene_outside_the_box_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = yaml.safe_load((SCENARIOS / "default.yaml").read_text())
    data["board"] = {"position_m": [0.3, 0.0, 0.0], "yaw_rad": 0.0}
    path = tmp_path / "far.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(SystemExit) as exit_info:
        main(["route", str(path), "--cell", str(REPO / "deploy" / "cells" / "sim.yaml")])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err
    assert err.startswith(
        "cableroute route: refused: scene default in cell sim: clip 2 at (0.8000, "
    )
