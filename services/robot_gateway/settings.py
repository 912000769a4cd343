"""Settings of the robot gateway (env prefix ROBOT_GATEWAY_)."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

from pydantic import Field
from pydantic_settings import SettingsConfigDict

from shared.settings import ServiceSettings


class Settings(ServiceSettings):
    """Limits, deadman and driver choice of the robot gateway."""

    model_config = SettingsConfigDict(env_prefix="ROBOT_GATEWAY_", extra="forbid", frozen=True)
    service: ClassVar[str] = "robot_gateway"

    cell_file: Path | None = Field(
        None, description="cell file (deploy/cells/*.yaml): driver, devices, workspace"
    )
    workspace_min_m: tuple[float, float, float] = (-0.3, -0.6, 0.0)
    workspace_max_m: tuple[float, float, float] = (1.3, 0.6, 0.8)
    max_speed_m_s: float = Field(0.25, gt=0)
    max_deviation_m: float = Field(0.02, gt=0, description="TCP distance from the planned path")
    max_start_offset_m: float = Field(0.02, gt=0, description="path start vs TCP")
    max_data_age_s: float = Field(1.0, gt=0, description="refuse motions planned on older data")
    deadman_s: float = Field(
        0.1,
        gt=0,
        description="stop a motion when the supervisor's heartbeat or the motion's "
        "keep-alive is older",
    )
    sample_timeout_s: float = Field(
        0.15, gt=0, description="driver silent this long → stop and report stale state"
    )
    gripper_tolerance_m: float = Field(0.0005, gt=0)
    gripper_settle_s: float = Field(0.15, gt=0, description="opening steady this long → done")
    gripper_timeout_s: float = Field(3.0, gt=0)
    start_timeout_s: float = Field(0.5, gt=0, description="a motion must start within this")
