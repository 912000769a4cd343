"""Scene validation: every bad value gives an error naming the field."""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from shared.errors import SceneError
from shared.scene import MAX_CABLE_LENGTH_M, MAX_CLIP_DISTANCE_M, load_scene, parse_scene
from shared.testing import two_clip_scene_data

REPO = Path(__file__).resolve().parents[2]


def _mutated(change: Callable[[dict[str, Any]], None]) -> dict[str, Any]:
    data = copy.deepcopy(two_clip_scene_data())
    change(data)
    return data


def test_the_minimal_scene_is_valid() -> None:
    scene = parse_scene(two_clip_scene_data())
    assert scene.clip_arcs_m() == pytest.approx((0.005, 0.605))
    assert scene.cable.bending_stiffness_n_m2 == pytest.approx(0.13744, rel=1e-4)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda d: d["clips"][0].update(arc_to_next_m=0.4), "clips[0].arc_to_next_m"),
        (lambda d: d["clips"][1].update(position_m=[0.55, 0.15, 0.1]), "clips[1].position_m"),
        (lambda d: d["clips"][0].update(radius_m=-0.01), "clips[0].radius_m"),
        (lambda d: d["obstacles"][0].update(radius_m=0.0), "obstacles[0].radius_m"),
        (lambda d: d["cable"].pop("mass_kg"), "cable.mass_kg"),
        (lambda d: d["cable"].update(inner_diameter_m=0.009), "cable"),
        (lambda d: d["cable"].update(poisson_ratio=0.7), "cable.poisson_ratio"),
        (lambda d: d["cable"].update(length_m=0.5), "cable.length_m"),
        (lambda d: d["clips"][0].pop("arc_to_next_m"), "clips[0].arc_to_next_m"),
        (lambda d: d["clips"][1].update(arc_to_next_m=0.2), "clips[1].arc_to_next_m"),
        (lambda d: d["clips"].pop(), "clips"),
        (lambda d: d["clips"][0].update(heading_rad=float("nan")), "clips[0].heading_rad"),
        (lambda d: d.update(colour="red"), "colour"),
        (lambda d: d.update(planner={"field": {"falloff_m": 0.01}}), "planner.field.falloff_m"),
        (lambda d: d.update(planner={"shape": {"n_links": 1}}), "planner.shape.n_links"),
    ],
)
def test_bad_values_name_their_field(change: Callable[[dict[str, Any]], None], field: str) -> None:
    with pytest.raises(SceneError) as info:
        parse_scene(_mutated(change), "test.yaml")
    assert field in str(info.value)
    assert str(info.value).startswith("test.yaml")


def test_yaml_and_json_files_load_alike(tmp_path: Path) -> None:
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(two_clip_scene_data()))
    assert load_scene(path) == parse_scene(two_clip_scene_data())


def test_unreadable_and_invalid_files_say_so(tmp_path: Path) -> None:
    with pytest.raises(SceneError, match="cannot read"):
        load_scene(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("cable: [unclosed")
    with pytest.raises(SceneError, match="not valid YAML"):
        load_scene(bad)
    bad.write_text("- a list")
    with pytest.raises(SceneError, match="mapping"):
        load_scene(bad)


def test_every_shipped_scenario_is_valid() -> None:
    scenarios = sorted((REPO / "deploy" / "scenarios").glob("*.yaml"))
    assert scenarios
    for path in scenarios:
        load_scene(path)


def _in_millimetres(data: dict[str, Any]) -> dict[str, Any]:
    """The scene as someone who wrote it in mm would: every length times 1000."""
    data["cable"]["length_m"] *= 1000
    data["cable"]["first_clip_arc_m"] = 5.0
    for clip in data["clips"]:
        clip["position_m"] = [v * 1000 for v in clip["position_m"]]
        clip["radius_m"] *= 1000
        if "arc_to_next_m" in clip:
            clip["arc_to_next_m"] *= 1000
    data["obstacles"] = []
    return data


def test_a_scene_in_millimetres_says_so() -> None:
    with pytest.raises(SceneError) as info:
        parse_scene(_in_millimetres(copy.deepcopy(two_clip_scene_data())), "mm.yaml")
    message = str(info.value)
    assert "look like millimetres (SI metres expected)" in message
    assert f"cable.length_m 730 m > {MAX_CABLE_LENGTH_M:g} m" in message
    assert "clips[0].position_m" in message
    assert "falloff_m" not in message  # the unit is the problem, not each value it breaks


def test_a_clip_far_out_or_a_long_cable_alone_is_caught() -> None:
    far = _mutated(lambda d: d["clips"][1].update(position_m=[0.8, 0.0, MAX_CLIP_DISTANCE_M]))
    with pytest.raises(SceneError, match=r"millimetres.*clips\[1\]\.position_m"):
        parse_scene(far)
    longest = _mutated(lambda d: d["cable"].update(length_m=MAX_CABLE_LENGTH_M + 0.01))
    with pytest.raises(SceneError, match=r"millimetres.*cable\.length_m"):
        parse_scene(longest)
    at_the_limit = _mutated(lambda d: d["cable"].update(length_m=MAX_CABLE_LENGTH_M))
    assert parse_scene(at_the_limit).cable.length_m == MAX_CABLE_LENGTH_M
