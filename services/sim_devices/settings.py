"""Settings of the simulated cell's devices (env prefix SIM_DEVICES_)."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

from pydantic import Field
from pydantic_settings import SettingsConfigDict

from shared.settings import ServiceSettings


class Settings(ServiceSettings):
    """The cell file that places the devices, and how they behave."""

    model_config = SettingsConfigDict(env_prefix="SIM_DEVICES_", extra="forbid", frozen=True)
    service: ClassVar[str] = "sim_devices"

    cell_file: Path = Field(
        description="the gateways' cell file (CABLEROUTE_CELL_FILE): the controller's RWS "
        "address and credentials, the driver's EGM address, the pads' UDP address and "
        "calibration file"
    )
    egm_rate_hz: float = Field(250.0, gt=0, description="the fake controller's EGM rate")
    max_speed_m_s: float = Field(
        0.5, gt=0, le=0.5, description="fastest move forwarded (the simulated robot's limit)"
    )
    pads_noise_counts: float = Field(
        2.0, ge=0, description="noise on the raw counts (as the simulated pads driver adds)"
    )
    pads_seed: int = Field(1, description="seed of the pads' noise")
    connect_timeout_s: float = Field(15.0, gt=0, description="wait this long for sim_cell")
    stale_s: float = Field(0.5, gt=0, description="no sim/robot or sim/pads this long → stale")
