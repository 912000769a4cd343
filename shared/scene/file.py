"""The scene file as written: the scene, its `board` placement and its `generated` provenance.

YAML or JSON. `load_scene(path)` returns the validated scene in the world frame: a file
with a `board` section (`{position_m, yaw_rad}`: the board's pose in the world; or `cell`:
the cell file's `board` pose) is drawn in its board's frame and moved by `board_to_world`;
a file without it is in the world frame already. Neither section reaches the `Scene` the
services see.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import Field, ValidationError

from shared.errors import SceneError
from shared.params import PlannerParams
from shared.scene.board import BoardPose, board_to_world
from shared.scene.model import FrozenModel, Scene, format_validation_error, parse_scene
from shared.strict_yaml import describe, load_yaml


class Generated(FrozenModel):
    """Where a generated scene came from: regenerate it exactly with the same generator,
    suite seed, scene number, attempt and hose."""

    generator: str = Field(min_length=1)
    seed: int = Field(ge=0)
    scene: int = Field(ge=0)
    attempt: int = Field(ge=0)
    hose: str = Field(min_length=1)


@dataclass(frozen=True)
class SceneFile:
    """A scene file as written: the scene in its own frame, its board placement (a pose,
    `"cell"` for the cell file's, or None: the scene is in the world frame already) and
    its provenance."""

    scene: Scene
    board: BoardPose | Literal["cell"] | None = None
    generated: Generated | None = None

    def placed(self, cell_board: BoardPose | None = None, source: str = "scene") -> Scene:
        """The scene in the world frame: moved by its own board pose, else (`board: cell`)
        by the cell file's; SceneError when it needs the cell's and there is none."""
        if self.board is None:
            return self.scene
        if self.board == "cell":
            if cell_board is None:
                raise SceneError(
                    f"{source}: board: the scene is drawn in its board's frame and takes the "
                    "board's pose from the cell file, which gives none (add board: to the "
                    "cell file or board: {position_m, yaw_rad} to the scene)"
                )
            return board_to_world(self.scene, cell_board)
        return board_to_world(self.scene, self.board)

    def data(self) -> dict[str, Any]:
        """The file's content (JSON types): the scene (without absent values, and without
        its planner section when that holds the defaults), then `board`, `generated`."""
        default_planner = self.scene.planner == PlannerParams()
        out: dict[str, Any] = self.scene.model_dump(
            mode="json", exclude_none=True, exclude={"planner"} if default_planner else None
        )
        if self.board is not None:
            out["board"] = self.board if self.board == "cell" else self.board.model_dump()
        if self.generated is not None:
            out["generated"] = self.generated.model_dump()
        return out


_FILE_SECTIONS = ("board", "generated")


def parse_scene_file(data: Any, source: str = "scene") -> SceneFile:
    """Validate a scene file's parsed content (the scene and its `board` and `generated`
    sections); SceneError naming every bad field."""
    if not isinstance(data, dict):
        raise SceneError(f"{source}: a scene must be a mapping, got {type(data).__name__}")
    sections = {k: data[k] for k in _FILE_SECTIONS if k in data}
    scene = parse_scene({k: v for k, v in data.items() if k not in _FILE_SECTIONS}, source)
    board: BoardPose | Literal["cell"] | None = None
    generated: Generated | None = None
    try:
        if "board" in sections and sections["board"] == "cell":
            board = "cell"
        elif "board" in sections:
            board = BoardPose.model_validate(sections["board"])
    except ValidationError as exc:
        detail = format_validation_error(exc, "board")
        raise SceneError(f"{source}: invalid scene (board: cell or a pose)\n{detail}") from None
    try:
        if "generated" in sections:
            generated = Generated.model_validate(sections["generated"])
    except ValidationError as exc:
        detail = format_validation_error(exc, "generated")
        raise SceneError(f"{source}: invalid scene\n{detail}") from None
    return SceneFile(scene=scene, board=board, generated=generated)


def read_scene_file(path: str | Path) -> SceneFile:
    """Read a YAML or JSON scene file as written (not moved into the world frame)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise SceneError(f"{path}: cannot read scene file: {exc.strerror}") from None
    kind = "JSON" if path.suffix == ".json" else "YAML"
    try:
        data = _json(text) if kind == "JSON" else load_yaml(text)
    except yaml.YAMLError as exc:
        raise SceneError(f"{path}: not valid YAML: {describe(exc)}") from None
    except ValueError as exc:  # json.JSONDecodeError, a key given twice, a bad YAML date
        raise SceneError(f"{path}: not valid {kind}: {exc}") from None
    return parse_scene_file(data, str(path))


def _json(text: str) -> Any:
    """JSON whose objects may not repeat a key (json.loads keeps the last one silently)."""

    def unique(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
        data: dict[str, Any] = {}
        for key, value in pairs:
            if key in data:
                raise ValueError(f"duplicate key {key!r} in one object")
            data[key] = value
        return data

    return json.loads(text, object_pairs_hook=unique)


def load_scene(path: str | Path, cell_board: BoardPose | None = None) -> Scene:
    """Read a YAML or JSON scene file, validate it and return it in the world frame
    (a board-frame scene moved by its own board pose, else by `cell_board`)."""
    return read_scene_file(path).placed(cell_board, str(path))
