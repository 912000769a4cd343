"""A scene drawn in its board's frame, placed in the world by the board's pose."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from shared.cell_config import load_cell
from shared.errors import SceneError
from shared.scene import (
    BoardPose,
    Generated,
    SceneFile,
    board_to_world,
    load_scene,
    parse_scene,
    parse_scene_file,
)
from shared.testing import two_clip_scene_data

REPO = Path(__file__).resolve().parents[2]
QUARTER = 0.5 * math.pi


def _board() -> dict[str, Any]:
    """Two clips drawn on a board, clip 1 at its origin, and one obstacle."""
    data = two_clip_scene_data()
    data["clips"] = [
        {
            "position_m": [0.0, 0.0, 0.1],
            "heading_rad": 0.3,
            "arc_to_next_m": 0.6,
            "radius_m": 0.015,
        },
        {"position_m": [0.5, 0.0, 0.12], "heading_rad": -0.2, "radius_m": 0.015},
    ]
    data["obstacles"] = [{"top_m": [0.25, 0.15, 0.12], "radius_m": 0.02}]
    return data


def test_a_quarter_turn_maps_points_and_headings_exactly() -> None:
    world = board_to_world(
        parse_scene(_board()), BoardPose(position_m=(0.0, 0.0, 0.0), yaw_rad=QUARTER)
    )
    assert [c.position_m for c in world.clips] == [(0.0, 0.0, 0.1), (0.0, 0.5, 0.12)]
    assert [c.heading_rad for c in world.clips] == [0.3 + QUARTER, -0.2 + QUARTER]
    assert world.obstacles[0].top_m == (-0.15, 0.25, 0.12)
    assert world.clips[0].arc_to_next_m == 0.6
    assert world.cable == parse_scene(_board()).cable


def test_a_half_turn_and_a_shift_map_exactly() -> None:
    pose = BoardPose(position_m=(0.5, 0.25, 0.125), yaw_rad=-math.pi)
    world = board_to_world(parse_scene(_board()), pose)
    assert [c.position_m for c in world.clips] == [(0.5, 0.25, 0.225), (0.0, 0.25, 0.245)]
    assert world.obstacles[0].top_m == (0.25, 0.1, 0.245)
    # θ − π wrapped into [−π, π]: 0.3 − π, and −0.2 − π + 2π.
    assert [c.heading_rad for c in world.clips] == [
        0.3 - math.pi,
        math.remainder(-0.2 - math.pi, 2 * math.pi),
    ]


def test_any_yaw_is_a_rotation_about_z_then_a_shift() -> None:
    yaw = 0.7
    pose = BoardPose(position_m=(0.4, -0.1, 0.0), yaw_rad=yaw)
    board = parse_scene(_board())
    world = board_to_world(board, pose)
    rot = np.array(
        [[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]]
    )
    for b, w in zip(board.clips, world.clips, strict=True):
        expected = np.array(pose.position_m) + rot @ np.array(b.position_m)
        assert np.allclose(w.position_m, expected, rtol=0, atol=1e-15)
        assert w.heading_rad == b.heading_rad + yaw
        assert np.allclose(w.axis, rot @ np.array(b.axis), rtol=0, atol=1e-15)


def test_the_identity_pose_leaves_the_scene_as_it_is() -> None:
    board = parse_scene(_board())
    assert board_to_world(board, BoardPose(position_m=(0.0, 0.0, 0.0))) == board


def _write(path: Path, data: dict[str, Any]) -> Path:
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_scene_pose_overrides_the_cell_pose(tmp_path: Path) -> None:
    own = {"position_m": [0.3, 0.0, 0.0], "yaw_rad": 0.0}
    cell = BoardPose(position_m=(0.5, 0.1, 0.0), yaw_rad=QUARTER)
    placed = load_scene(_write(tmp_path / "own.yaml", {**_board(), "board": own}), cell)
    assert placed.clips[1].position_m == (0.8, 0.0, 0.12)
    from_cell = load_scene(_write(tmp_path / "cell.yaml", {**_board(), "board": "cell"}), cell)
    assert from_cell.clips[1].position_m == (0.5, 0.6, 0.12)


def test_a_scene_without_a_board_is_in_the_world_frame(tmp_path: Path) -> None:
    cell = BoardPose(position_m=(0.5, 0.1, 0.0), yaw_rad=QUARTER)
    path = _write(tmp_path / "world.yaml", _board())
    assert load_scene(path, cell) == parse_scene(_board())
    default = REPO / "deploy" / "scenarios" / "default.yaml"
    sim = load_cell(REPO / "deploy" / "cells" / "sim.yaml")
    assert sim.board is not None
    assert load_scene(default, sim.board) == load_scene(default)


def test_board_cell_without_a_cell_pose_is_refused_naming_board(tmp_path: Path) -> None:
    path = _write(tmp_path / "cell.yaml", {**_board(), "board": "cell"})
    with pytest.raises(SceneError, match="board: the scene is drawn in its board's frame"):
        load_scene(path)


def test_a_bad_board_section_names_its_field(tmp_path: Path) -> None:
    path = _write(tmp_path / "bad.yaml", {**_board(), "board": {"position_m": [0.3, 0.0]}})
    with pytest.raises(SceneError, match=r"board\.position_m"):
        load_scene(path)
    path = _write(
        tmp_path / "bad2.yaml", {**_board(), "board": {"position_m": [0, 0, 0], "yaw": 1}}
    )
    with pytest.raises(SceneError, match=r"board\.yaw"):
        load_scene(path)


def test_a_scene_file_round_trips_with_its_sections() -> None:
    generated = Generated(generator="g/1", seed=3, scene=4, attempt=5, hose="pa12")
    written = SceneFile(
        scene=parse_scene(_board()),
        board=BoardPose(position_m=(0.3, 0.0, 0.0), yaw_rad=0.5),
        generated=generated,
    )
    data = written.data()
    assert "planner" not in data  # the defaults: a frozen file measures the current method
    assert parse_scene_file(data) == written
