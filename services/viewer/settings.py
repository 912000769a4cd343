"""Settings of the viewer service (env prefix VIEWER_)."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

from pydantic import Field
from pydantic_settings import SettingsConfigDict

from services.viewer.drivers import foxglove_sink as sink
from shared.settings import ServiceSettings


class Settings(ServiceSettings):
    """Settings of the viewer service."""

    model_config = SettingsConfigDict(env_prefix="VIEWER_", extra="forbid", frozen=True)
    service: ClassVar[str] = "viewer"

    cell_file: Path | None = Field(
        None,
        description="cell file (CABLEROUTE_CELL_FILE) whose gripper is drawn; none: the "
        "simulated cell's",
    )
    host: str = Field(
        "127.0.0.1",
        description="address of the WebSocket server; it has no authentication, so keep it "
        "on loopback unless the network is the cell's own",
    )
    port: int = Field(8765, ge=0, le=65535, description="its port (0: any free one, logged)")
    view_rate_hz: float = Field(20.0, gt=0, le=100, description="how often the newest is drawn")
    event_depth: int = Field(
        64, ge=1, description="events kept between two draws per event topic; older ones drop"
    )
    tactile_full_scale_n: float = Field(
        sink.TACTILE_FULL_SCALE_N, gt=0, description="taxel load drawn white (N)"
    )
    taxel_px: int = Field(sink.TAXEL_PX, ge=1, le=64, description="pixels per taxel edge")
    executed_spacing_m: float = Field(
        sink.EXECUTED_SPACING_M, gt=0, description="the executed path keeps a point this far apart"
    )
    executed_period_s: float = Field(
        sink.EXECUTED_PERIOD_NS / 1e9, gt=0, description="and is drawn again at most this often"
    )
    client_backlog: int = Field(
        256, ge=1, description="messages queued per Foxglove client; past it the oldest drops"
    )
