"""The scene file: cable, clips (in routing order), obstacles and planner parameters.

YAML or JSON, SI units. `load_scene(path)` returns a validated, frozen `Scene` or raises
`SceneError` whose message names every bad field (`clips[2].radius_m: ...`). The clip
tuple is the paper's c_i = [p_i, θ_i, s_i, r_i]; clip numbers shown to users are 1-based.

A file may be drawn in its board's frame: a `board` section (`{position_m, yaw_rad}`: the
board's pose in the world; or `cell`: the cell file's `board` pose) says so, and
`load_scene` returns the scene moved into the world frame (`board_to_world`). A file
without it is in the world frame already. A generated file also carries a `generated`
section (its seed); neither section reaches the `Scene` the services see.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from shared.errors import SceneError
from shared.params import PlannerParams
from shared.strict_yaml import describe, load_yaml

Vec3 = tuple[float, float, float]

# Limits of a scene in metres, a robot cell's size: a cable longer than MAX_CABLE_LENGTH_M
# or a clip farther than MAX_CLIP_DISTANCE_M from the world origin means the file was
# written in millimetres (the paper's 0.73 m hose is 730 in mm).
MAX_CABLE_LENGTH_M = 10.0
MAX_CLIP_DISTANCE_M = 5.0
MILLIMETRES_HINT = "the lengths look like millimetres (SI metres expected)"


@dataclass(frozen=True)
class Solid:
    """A clip or an obstacle as the potential field sees it: the top of its enclosing
    cylinder's axis (a clip's point), its radius, and its own repulsive radius d_h (None:
    planner.field.falloff_m)."""

    top_m: Vec3
    radius_m: float
    falloff_m: float | None = None


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class Cable(_Frozen):
    """The hose: a tube of PA12 in the paper (0.73 m, 18 g, E = 1e9 Pa, 8/6 mm)."""

    length_m: float = Field(gt=0, description="l_T")
    mass_kg: float = Field(gt=0, description="m_T")
    outer_diameter_m: float = Field(gt=0)
    inner_diameter_m: float = Field(0.0, ge=0, description="0 for a solid cable")
    youngs_modulus_pa: float = Field(gt=0, description="E")
    poisson_ratio: float = Field(0.4, gt=0, lt=0.5, description="ν")
    first_clip_arc_m: float = Field(
        0.005, ge=0, description="arc length from the cable's start to clip 1's point"
    )

    @model_validator(mode="after")
    def _tube(self) -> Cable:
        if self.inner_diameter_m >= self.outer_diameter_m:
            raise ValueError(
                f"inner_diameter_m ({self.inner_diameter_m}) must be smaller than "
                f"outer_diameter_m ({self.outer_diameter_m})"
            )
        return self

    @property
    def area_m2(self) -> float:
        """Cross-section area A of the tube wall."""
        return math.pi / 4.0 * (self.outer_diameter_m**2 - self.inner_diameter_m**2)

    @property
    def second_moment_m4(self) -> float:
        """Second moment of area I of the tube section."""
        return math.pi / 64.0 * (self.outer_diameter_m**4 - self.inner_diameter_m**4)

    @property
    def bending_stiffness_n_m2(self) -> float:
        """E·I."""
        return self.youngs_modulus_pa * self.second_moment_m4

    @property
    def weight_per_length_n_per_m(self) -> float:
        """q = m_T·g / l_T."""
        return self.mass_kg * 9.81 / self.length_m


class Clip(_Frozen):
    """c_i = [p_i, θ_i, s_i, r_i] plus the stretch of cable it holds."""

    position_m: Vec3 = Field(description="p_i, where the cable is clipped")
    heading_rad: float = Field(description="θ_i, the clip's x axis in the xy plane")
    arc_to_next_m: float | None = Field(
        None, gt=0, description="s_i, cable arc length to the next clip (absent on the last)"
    )
    radius_m: float = Field(gt=0, description="r_i, enclosing cylinder radius")
    held_length_m: float = Field(0.01, gt=0, description="straight stretch the clip holds")
    retention_force_n: float = Field(
        5.0, gt=0, description="pull that takes the cable out of the clip (simulated cell)"
    )

    @property
    def axis(self) -> Vec3:
        """Unit x axis u_i of the clip frame."""
        return (math.cos(self.heading_rad), math.sin(self.heading_rad), 0.0)


class Obstacle(_Frozen):
    """ω_k = (p_k, r_k): p_k is the top of the enclosing vertical cylinder's axis."""

    top_m: Vec3
    radius_m: float = Field(gt=0)
    falloff_m: float | None = Field(
        None,
        gt=0,
        description="d_h of this obstacle's repulsive region (default planner.field.falloff_m)",
    )


class Scene(_Frozen):
    """A routing task: the cable, its clips in routing order, obstacles, parameters."""

    name: str = "scene"
    cable: Cable
    clips: tuple[Clip, ...] = Field(min_length=2)
    obstacles: tuple[Obstacle, ...] = ()
    planner: PlannerParams = PlannerParams()

    @model_validator(mode="after")
    def _consistent(self) -> Scene:
        problems = _scene_problems(self)
        if problems:
            raise ValueError("; ".join(problems))
        return self

    def solids(self, passive_clips: Sequence[int] = ()) -> tuple[Solid, ...]:
        """Every clip, then every obstacle, but the clips listed in `passive_clips`
        (0-based); ValueError for a passive clip that is not a clip of the scene."""
        for i in passive_clips:
            if not 0 <= i < len(self.clips):
                raise ValueError(
                    f"passive clip {i} is not a clip of the scene (0..{len(self.clips) - 1})"
                )
        clips = tuple(
            Solid(c.position_m, c.radius_m)
            for i, c in enumerate(self.clips)
            if i not in passive_clips
        )
        return clips + tuple(Solid(o.top_m, o.radius_m, o.falloff_m) for o in self.obstacles)

    def obstacle_falloff_m(self, k: int) -> float:
        """d_h of obstacles[k]: its own falloff_m, or planner.field.falloff_m."""
        own = self.obstacles[k].falloff_m
        return self.planner.field.falloff_m if own is None else own

    def clip_arcs_m(self) -> tuple[float, ...]:
        """Arc length from the cable's start to every clip point."""
        arcs = [self.cable.first_clip_arc_m]
        for clip in self.clips[:-1]:
            if clip.arc_to_next_m is None:
                raise SceneError("clip without arc_to_next_m before the last clip")
            arcs.append(arcs[-1] + clip.arc_to_next_m)
        return tuple(arcs)


def _millimetre_problems(scene: Scene) -> list[str]:
    """The cable or clips too far out for a robot cell, as one problem saying why (mm)."""
    found: list[str] = []
    if scene.cable.length_m > MAX_CABLE_LENGTH_M:
        found.append(f"cable.length_m {scene.cable.length_m:g} m > {MAX_CABLE_LENGTH_M:g} m")
    for i, clip in enumerate(scene.clips):
        distance = math.hypot(*clip.position_m)
        if distance > MAX_CLIP_DISTANCE_M:
            found.append(
                f"clips[{i}].position_m {distance:.4g} m from the origin"
                f" > {MAX_CLIP_DISTANCE_M:g} m"
            )
    return [f"{MILLIMETRES_HINT}: {', '.join(found)}"] if found else []


def _scene_problems(scene: Scene) -> list[str]:
    millimetres = _millimetre_problems(scene)
    if millimetres:  # every other check would only repeat the wrong unit
        return millimetres
    problems: list[str] = []
    last = len(scene.clips) - 1
    for i, clip in enumerate(scene.clips):
        if i < last and clip.arc_to_next_m is None:
            problems.append(f"clips[{i}].arc_to_next_m: required on every clip but the last")
        if i == last and clip.arc_to_next_m is not None:
            problems.append(f"clips[{i}].arc_to_next_m: must be absent on the last clip")
        if i < last and clip.arc_to_next_m is not None:
            nxt = scene.clips[i + 1]
            gap = math.dist(clip.position_m, nxt.position_m)
            if clip.arc_to_next_m < gap:
                problems.append(
                    f"clips[{i}].arc_to_next_m: {clip.arc_to_next_m:.4f} m is shorter than the "
                    f"{gap:.4f} m between clips {i + 1} and {i + 2}"
                )
        for k, obstacle in enumerate(scene.obstacles):
            dxy = math.dist(clip.position_m[:2], obstacle.top_m[:2])
            top = obstacle.top_m[2] + obstacle.radius_m
            if dxy < obstacle.radius_m and clip.position_m[2] <= top:
                problems.append(
                    f"clips[{i}].position_m: inside obstacles[{k}] "
                    f"({dxy:.4f} m from its axis, radius {obstacle.radius_m:.4f} m)"
                )
    if not problems:
        used = scene.clip_arcs_m()[-1]
        if used > scene.cable.length_m:
            problems.append(
                f"cable.length_m: {scene.cable.length_m:.4f} m is shorter than the "
                f"{used:.4f} m that first_clip_arc_m and the clips' arc_to_next_m need"
            )
    return problems + _falloff_problems(scene)


def _falloff_problems(scene: Scene) -> list[str]:
    """Every repulsive region must reach past its solid."""
    problems: list[str] = []
    falloff = scene.planner.field.falloff_m
    for i, c in enumerate(scene.clips):
        if falloff <= c.radius_m:
            problems.append(
                f"planner.field.falloff_m: {falloff} m must exceed clips[{i}].radius_m "
                f"({c.radius_m} m)"
            )
    for i, o in enumerate(scene.obstacles):
        d_h = scene.obstacle_falloff_m(i)
        if d_h <= o.radius_m:
            own = o.falloff_m is not None
            where = f"obstacles[{i}].falloff_m" if own else "planner.field.falloff_m"
            problems.append(
                f"{where}: {d_h} m must exceed obstacles[{i}].radius_m ({o.radius_m} m)"
            )
    return problems


def _format_validation_error(exc: ValidationError, section: str = "") -> str:
    lines = []
    for err in exc.errors():
        loc = section
        for part in err["loc"]:
            loc += f"[{part}]" if isinstance(part, int) else (f".{part}" if loc else str(part))
        msg = err["msg"].removeprefix("Value error, ")
        lines.append(f"{loc or 'scene'}: {msg}")
    return "\n".join(lines)


def parse_scene(data: Any, source: str = "scene") -> Scene:
    """Validate already-parsed scene data; raise SceneError naming every bad field."""
    if not isinstance(data, dict):
        raise SceneError(f"{source}: a scene must be a mapping, got {type(data).__name__}")
    try:
        return Scene.model_validate(data)
    except ValidationError as exc:
        raise SceneError(f"{source}: invalid scene\n{_format_validation_error(exc)}") from None


class BoardPose(_Frozen):
    """Where a board lies in the cell: its origin in the world frame (m) and its yaw about
    the world z axis (rad, counter-clockwise seen from above). A point b drawn on the board
    is at p = position_m + Rz(yaw_rad)·b in the world; a heading θ becomes θ + yaw_rad."""

    position_m: Vec3
    yaw_rad: float = 0.0


class Generated(_Frozen):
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


_QUARTER_TURNS = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))


def _cos_sin(yaw_rad: float) -> tuple[float, float]:
    """cos and sin of the yaw; exact for a whole number of quarter turns (k·π/2 as floats)."""
    quarters = yaw_rad / (0.5 * math.pi)
    if quarters == round(quarters):
        return _QUARTER_TURNS[round(quarters) % 4]
    return math.cos(yaw_rad), math.sin(yaw_rad)


def board_to_world(scene: Scene, pose: BoardPose) -> Scene:
    """`scene`, drawn in its board's frame, moved into the world frame by the board's pose:
    p_W = t + Rz(ψ)·p_B for clip points and obstacle tops, θ_W = remainder(θ_B + ψ, 2π)
    for clip headings (in [−π, π]). Arcs, radii, cable and parameters are unchanged."""
    c, s = _cos_sin(pose.yaw_rad)
    tx, ty, tz = pose.position_m

    def moved(p: Vec3) -> Vec3:
        x, y, z = p
        return (tx + (c * x - s * y), ty + (s * x + c * y), tz + z)

    data = scene.model_dump()
    for clip in data["clips"]:
        clip["position_m"] = moved(clip["position_m"])
        clip["heading_rad"] = math.remainder(clip["heading_rad"] + pose.yaw_rad, 2.0 * math.pi)
    for obstacle in data["obstacles"]:
        obstacle["top_m"] = moved(obstacle["top_m"])
    try:
        return Scene.model_validate(data)
    except ValidationError as exc:  # a span drawn taut to the last digit, turned
        detail = _format_validation_error(exc)
        raise SceneError(f"{scene.name}: invalid once placed by its board\n{detail}") from None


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
        detail = _format_validation_error(exc, "board")
        raise SceneError(f"{source}: invalid scene (board: cell or a pose)\n{detail}") from None
    try:
        if "generated" in sections:
            generated = Generated.model_validate(sections["generated"])
    except ValidationError as exc:
        detail = _format_validation_error(exc, "generated")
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
