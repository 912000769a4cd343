"""A key given twice in one YAML mapping is an error naming the key and its lines, in every
file the project reads: scenes, cell files, settings files, tactile calibration files."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from pydantic_settings import SettingsConfigDict

from services.tactile_gateway.drivers.calibration_file import load_calibration
from shared.cell_config import load_cell
from shared.errors import ConfigError, SceneError
from shared.scene import load_scene
from shared.settings import SETTINGS_FILE_ENV, ServiceSettings
from shared.strict_yaml import describe, load_yaml

REPO = Path(__file__).resolve().parents[2]


def test_a_repeated_key_names_the_key_and_both_lines() -> None:
    text = "a: 1\nb:\n  c: 2\n  d: 3\n  c: 4\n"
    with pytest.raises(yaml.YAMLError) as info:
        load_yaml(text)
    assert describe(info.value) == "duplicate key 'c' on line 5, column 3 (first given on line 3)"


def test_equal_keys_in_different_mappings_are_fine() -> None:
    assert load_yaml("a: {x: 1}\nb: {x: 2}\nc: [{x: 3}, {x: 4}]\n") == {
        "a": {"x": 1},
        "b": {"x": 2},
        "c": [{"x": 3}, {"x": 4}],
    }


def test_a_mapping_may_override_what_it_merges() -> None:
    text = "base: &b {x: 1, y: 2}\nmine:\n  <<: *b\n  y: 3\n"
    assert load_yaml(text)["mine"] == {"x": 1, "y": 3}


def test_a_key_repeated_in_a_list_item_is_found_too() -> None:
    with pytest.raises(yaml.YAMLError, match="duplicate key 'radius_m'"):
        load_yaml("clips:\n  - radius_m: 1\n    radius_m: 2\n")


def test_other_yaml_errors_are_one_line_with_their_place() -> None:
    with pytest.raises(yaml.YAMLError) as info:
        load_yaml("a: [1,\n")
    text = describe(info.value)
    assert "\n" not in text
    assert "on line 2" in text


def _twice(source: Path, key: str, value: str) -> str:
    """The file's text with `key: value` appended once more at the top level."""
    return source.read_text(encoding="utf-8") + f"{key}: {value}\n"


def _last_line(text: str) -> int:
    return len(text.splitlines())


def test_a_scene_with_a_key_twice_is_refused(tmp_path: Path) -> None:
    text = _twice(REPO / "deploy" / "scenarios" / "default.yaml", "name", "again")
    path = tmp_path / "scene.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SceneError) as info:
        load_scene(path)
    message = str(info.value)
    assert f"duplicate key 'name' on line {_last_line(text)}" in message
    assert "\n" not in message


def test_a_json_scene_with_a_key_twice_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "scene.json"
    path.write_text('{"name": "a", "name": "b"}', encoding="utf-8")
    with pytest.raises(SceneError, match="duplicate key 'name'"):
        load_scene(path)


def test_a_cell_file_with_a_key_twice_is_refused(tmp_path: Path) -> None:
    text = _twice(REPO / "deploy" / "cells" / "sim.yaml", "name", "other")
    path = tmp_path / "cell.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError, match=f"duplicate key 'name' on line {_last_line(text)}"):
        load_cell(path)


class _Settings(ServiceSettings):
    model_config = SettingsConfigDict(env_prefix="PROBE_", extra="forbid", frozen=True)
    service = "probe"


@pytest.mark.usefixtures("clean_env")
def test_a_settings_file_with_a_key_twice_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "settings.yaml"
    path.write_text("cell: a\nprobe:\n  log_level: INFO\n  log_level: DEBUG\n", encoding="utf-8")
    monkeypatch.setenv(SETTINGS_FILE_ENV, str(path))
    with pytest.raises(ConfigError, match="duplicate key 'log_level' on line 4"):
        _Settings()


def test_a_calibration_file_with_a_key_twice_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "calibration.yaml"
    path.write_text("format: x\nformat: y\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="duplicate key 'format' on line 2"):
        load_calibration(path)


def test_the_shipped_files_still_load() -> None:
    assert load_scene(REPO / "deploy" / "scenarios" / "config-3.yaml").clips
    assert load_cell(REPO / "deploy" / "cells" / "gofa.yaml").name
    calibration = REPO / "deploy" / "cells" / "sim-devices-pads-calibration.yaml"
    assert load_calibration(calibration).offset_counts.shape == (2, 5, 4)
