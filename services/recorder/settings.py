"""Settings of the recorder service (env prefix RECORDER_)."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar, Literal

from pydantic import Field
from pydantic_settings import SettingsConfigDict

from shared.settings import ServiceSettings


class Settings(ServiceSettings):
    """Settings of the recorder service."""

    model_config = SettingsConfigDict(env_prefix="RECORDER_", extra="forbid", frozen=True)
    service: ClassVar[str] = "recorder"

    output_dir: Path = Field(Path("recordings"), description="one MCAP file per run goes here")
    flush_period_s: float = Field(
        0.5, gt=0, le=1.0, description="close the open chunk this often (a crash loses less)"
    )
    chunk_size_bytes: int = Field(
        1024 * 1024, ge=1024, description="a chunk is closed when it grows past this size"
    )
    compression: Literal["zstd", "lz4", "none"] = "zstd"
    fsync: bool = Field(True, description="fsync after every flush (survives power loss)")
    scene_file: Path | None = Field(None, description="a scene file to attach to the recording")
    graph_file: Path | None = Field(
        None, description="the graph file the cell runs (CABLEROUTE_GRAPH_FILE), attached"
    )
    lag_warning_ms: int = Field(
        1000, gt=0, description="warn when a sample arrives this much after its sender's stamp"
    )
