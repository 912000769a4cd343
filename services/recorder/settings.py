"""Settings of the recorder service (env prefix RECORDER_)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import ClassVar, Literal

from pydantic import Field
from pydantic_settings import SettingsConfigDict

from shared import keys
from shared.settings import ServiceSettings

WRITER_BEHIND_S = 5.0  # how long the writer may fall behind the bus before samples drop


def queue_messages_for(behind_s: float) -> int:
    """Samples the cell sends in `behind_s`: behind_s × Σ rate_hz of the topic table, + 1."""
    return math.ceil(behind_s * sum(t.rate_hz for t in keys.TOPICS)) + 1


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
    queue_max_messages: int = Field(
        queue_messages_for(WRITER_BEHIND_S),
        ge=1,
        description="samples waiting for the writer at most (default: 5 s of the cell's "
        "periodic streams at their nominal rates); beyond it, state streams drop first",
    )
