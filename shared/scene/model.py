"""The scene model: cable, clips (in routing order), obstacles and planner parameters, SI
units. The clip tuple is the paper's c_i = [p_i, θ_i, s_i, r_i]; clip numbers shown to
users are 1-based. `parse_scene(data)` validates parsed data into a frozen `Scene` or raises
`SceneError` whose message names every bad field (`clips[2].radius_m: ...`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from shared.errors import SceneError
from shared.params import PlannerParams
from shared.scene.checks import scene_problems

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Solid:
    """A clip or an obstacle as the potential field sees it: the top of its enclosing
    cylinder's axis (a clip's point), its radius, and its own repulsive radius d_h (None:
    planner.field.falloff_m)."""

    top_m: Vec3
    radius_m: float
    falloff_m: float | None = None


class FrozenModel(BaseModel):
    """A frozen pydantic model that refuses unknown fields and non-finite numbers."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class Cable(FrozenModel):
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


class Clip(FrozenModel):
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


class Obstacle(FrozenModel):
    """ω_k = (p_k, r_k): p_k is the top of the enclosing vertical cylinder's axis."""

    top_m: Vec3
    radius_m: float = Field(gt=0)
    falloff_m: float | None = Field(
        None,
        gt=0,
        description="d_h of this obstacle's repulsive region (default planner.field.falloff_m)",
    )


class Scene(FrozenModel):
    """A routing task: the cable, its clips in routing order, obstacles, parameters."""

    name: str = "scene"
    cable: Cable
    clips: tuple[Clip, ...] = Field(min_length=2)
    obstacles: tuple[Obstacle, ...] = ()
    planner: PlannerParams = PlannerParams()

    @model_validator(mode="after")
    def _consistent(self) -> Scene:
        problems = scene_problems(self)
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


def format_validation_error(exc: ValidationError, section: str = "") -> str:
    """One line per bad field, `loc: message`, its path prefixed by `section`."""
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
        raise SceneError(f"{source}: invalid scene\n{format_validation_error(exc)}") from None
