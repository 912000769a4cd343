"""Settings of the simulated cell (env prefix SIM_CELL_)."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

from pydantic import Field, model_validator
from pydantic_settings import SettingsConfigDict

from services.sim_cell.clip_offsets import offset_clips
from shared.messages import SimFaults
from shared.scene import load_scene
from shared.settings import ServiceSettings


class Settings(ServiceSettings):
    """The scene to simulate and the simulation's rates."""

    model_config = SettingsConfigDict(env_prefix="SIM_CELL_", extra="forbid", frozen=True)
    service: ClassVar[str] = "sim_cell"

    scene_file: Path = Field(description="scene YAML/JSON (CABLEROUTE_SCENE_FILE)")
    cell_file: Path | None = Field(
        None,
        description="cell file (CABLEROUTE_CELL_FILE) whose gripper is built; none: the "
        "simulated cell's (deploy/cells/sim.yaml)",
    )
    seed: int = 1
    n_edges: int = Field(
        60,
        ge=10,
        le=400,
        description="hose edges: 60 (12 mm) keeps the sliding real-time factor above 2 on one "
        "core (80 edges: 1.6) at 0.48 mm rest-shape error against 0.40 mm at 80",
    )
    robot_rate_hz: float = Field(250.0, gt=0, description="simulated EGM feedback rate")
    tactile_rate_hz: float = Field(100.0, gt=0)
    truth_rate_hz: float = Field(10.0, gt=0)
    settle_s: float = Field(3.0, ge=0)
    capture_reach_m: float = Field(
        0.06, gt=0, description="a clip captures only while the TCP is this close to it"
    )
    tcp_start_height_m: float = Field(0.08, gt=0, description="start height above clip 1")
    link_timeout_s: float = Field(
        0.25,
        gt=0,
        description="no command from the robot driver this long while moving → halt with a "
        "fault (EGM's communication timeout; 150 ms halted live drivers on a loaded 2-core "
        "machine)",
    )
    faults: SimFaults = Field(
        default_factory=SimFaults,
        description="faults injected from the start (JSON in SIM_CELL_FAULTS); `sim/fault` "
        "changes them while running",
    )
    clip_offsets_m: dict[int, tuple[float, float, float]] = Field(
        default_factory=dict,
        description="clips built away from the scene (JSON in SIM_CELL_CLIP_OFFSETS_M, e.g. "
        '{"1": [0.01, 0, 0]}): 0-based intermediate clip index → offset in m in the world '
        "frame, at most the clip's radius; every other service keeps the scene's position",
    )

    @model_validator(mode="after")
    def _offsets_fit_the_scene(self) -> Settings:
        """Offsets are checked against the scene at once (ConfigError naming the clip)."""
        if self.clip_offsets_m:
            offset_clips(load_scene(self.scene_file), self.clip_offsets_m)
        return self
