"""The gripper's geometry in the cell file: one source, checked, with errors naming the field."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from shared.cell_config import gripper_of, load_cell
from shared.errors import ConfigError, SceneError
from shared.gripper import GripperGeometry
from shared.scene import load_scene, parse_scene
from shared.testing import two_clip_scene_data

CELLS = Path(__file__).resolve().parents[2] / "deploy" / "cells"
SCENARIOS = Path(__file__).resolve().parents[2] / "deploy" / "scenarios"


def test_the_simulated_cells_describe_the_default_gripper() -> None:
    """Without a cell file the services simulate sim.yaml's gripper: the two are one."""
    for name in ("sim.yaml", "sim-devices.yaml"):
        geometry = load_cell(CELLS / name).robot.gripper.geometry
        assert geometry == GripperGeometry()
        assert not geometry.estimated
    assert gripper_of(None) == GripperGeometry()
    assert gripper_of(CELLS / "sim.yaml") == GripperGeometry()


def test_the_gofa_gripper_is_marked_as_an_estimate_and_reaches_the_flange() -> None:
    cell = load_cell(CELLS / "gofa.yaml")
    geometry = cell.robot.gripper.geometry
    assert geometry.estimated
    assert geometry.max_opening_m == cell.robot.gripper.max_opening_m
    assert cell.robot.tool is not None
    assert geometry.top_m >= cell.robot.tool.tcp_m[2]
    assert [b.name for b in geometry.blocks] == ["palm", "wrist"]


def test_the_scenarios_do_not_carry_a_gripper() -> None:
    for path in sorted(SCENARIOS.glob("*.yaml")):
        assert "gripper" not in (yaml.safe_load(path.read_text()).get("planner") or {})
        load_scene(path)
    data = two_clip_scene_data()
    data["planner"] = {"gripper": {"finger_width_m": 0.02}}
    with pytest.raises(SceneError, match=r"planner: gripper: the gripper's geometry is the cell"):
        parse_scene(data)


def _cell_with(tmp_path: Path, edit: dict[str, object]) -> Path:
    cell = yaml.safe_load((CELLS / "sim.yaml").read_text())
    geometry = cell["robot"]["gripper"]["geometry"]
    for key, value in edit.items():
        if key.startswith("blocks."):
            index, field = key.split(".")[1:]
            geometry["blocks"][int(index)][field] = value
        elif key == "max_opening_command":
            cell["robot"]["gripper"]["max_opening_m"] = value
        else:
            geometry[key] = value
    path = tmp_path / "cell.yaml"
    path.write_text(yaml.safe_dump(cell))
    return path


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            {"blocks.0.half_x_m": -0.01},
            r"robot\.gripper\.geometry\.blocks\.0\.half_x_m: Input should be greater than 0",
        ),
        (
            {"blocks.1.bottom_m": 0.09},
            r"robot\.gripper\.geometry: .*blocks\[1\]\.bottom_m \(0\.09\) must be where "
            r"blocks\[0\] \(palm\) ends \(0\.08\)",
        ),
        ({"blocks.0.radius_m": 0.02}, r"palm: give half_x_m and half_y_m \(a box\) or radius_m"),
        ({"blocks.2.top_m": 0.15}, r"wrist: top_m \(0\.15\) must be above bottom_m"),
        ({"blocks.2.name": "pads"}, r"pads: name is taken by the pads and fingers"),
        ({"finger_bottom_m": -0.005}, r"finger_bottom_m \(-0\.005\) must reach down to the pads"),
        ({"slide_opening_m": 0.06}, r"slide_opening_m \(0\.06\) exceeds max_opening_m"),
        ({"max_opening_command": 0.06}, r"max_opening_m \(0\.06\) exceeds the fingers' stroke"),
        (
            {"blocks.1.top_m": 0.1, "blocks.2.bottom_m": 0.1, "blocks.2.top_m": 0.15},
            r"blocks end 0\.15 m above the TCP, below the tool flange \(0\.182 m",
        ),
        ({"pad_height_m": 0.0}, r"geometry\.pad_height_m: Input should be greater than 0"),
        ({"palm_height_m": 0.02}, r"geometry\.palm_height_m: Extra inputs are not permitted"),
    ],
)
def test_a_bad_geometry_is_a_config_error_naming_the_field(
    tmp_path: Path, edit: dict[str, object], message: str
) -> None:
    with pytest.raises(ConfigError, match=message):
        load_cell(_cell_with(tmp_path, edit))


def test_a_cell_file_must_describe_its_gripper(tmp_path: Path) -> None:
    cell = yaml.safe_load((CELLS / "sim.yaml").read_text())
    del cell["robot"]["gripper"]["geometry"]
    path = tmp_path / "cell.yaml"
    path.write_text(yaml.safe_dump(cell))
    with pytest.raises(ConfigError, match=r"robot\.gripper\.geometry: Field required"):
        gripper_of(path)
