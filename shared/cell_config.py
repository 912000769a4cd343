"""The cell file (deploy/cells/*.yaml): drivers, where the devices are, tool, gripper,
workspace, board.

Credentials never appear in the file: it names an environment variable (`password_env`) or
a file (`password_file`, e.g. a systemd credential under $CREDENTIALS_DIRECTORY) that holds
the RWS password. The tactile section is read by the tactile gateway; the model lives here
until that gateway loads cell files too (then it moves to shared/). It sits with the drivers
because it is file I/O and chooses them (pure modules may not read files).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from shared.errors import ConfigError
from shared.gripper import GripperGeometry
from shared.scene import BoardPose
from shared.strict_yaml import describe, load_yaml


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Credentials(_Model):
    """A user name, and where its password is (an environment variable or a file)."""

    username: str
    password_env: str | None = None
    password_file: Path | None = None

    @model_validator(mode="after")
    def _one_source(self) -> Credentials:
        if (self.password_env is None) == (self.password_file is None):
            raise ValueError("give exactly one of password_env or password_file")
        return self

    def password(self) -> str:
        """Read the password now; ConfigError naming the variable or file if it is missing."""
        if self.password_env is not None:
            value = os.environ.get(self.password_env)
            if not value:
                raise ConfigError(f"environment variable {self.password_env} is not set")
            return value
        path = Path(os.path.expandvars(str(self.password_file)))
        try:
            return path.read_text(encoding="utf-8").strip()
        except OSError as exc:
            raise ConfigError(f"cannot read password file {path}: {exc.strerror}") from None


class RwsConfig(_Model):
    """RWS 2.0 endpoint of the controller."""

    base_url: str = Field(pattern=r"^https?://")
    auth: Literal["basic", "digest"] = "basic"
    verify: bool | Path = True  # the controller's certificate file, or False on a closed network
    timeout_s: float = Field(2.0, gt=0)
    credentials: Credentials


class EgmConfig(_Model):
    """Where this PC listens for the controller's EGM packets (UDPUC device on the controller)."""

    bind_host: str
    bind_port: int = Field(6510, ge=1, le=65535)
    stream_timeout_s: float = Field(0.04, gt=0, le=0.1)
    connect_timeout_s: float = Field(5.0, gt=0)


class ToolFrame(_Model):
    """The TCP relative to the flange (RAPID tooldata of the same name), m and wxyz."""

    name: str
    tcp_m: tuple[float, float, float]
    orientation_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    mass_kg: float = Field(gt=0)


class GripperConfig(_Model):
    """The gripper's controller signals, what its fingers may be commanded to, and its
    geometry (`shared.gripper`: pads, fingers, palm and the parts up to the wrist)."""

    opening_command: str = "AO_GripOpening_mm"
    force_command: str = "AO_GripForce_N"
    execute: str = "DO_GripGo"
    opening_feedback: str = "AI_GripOpening_mm"
    min_opening_m: float = Field(0.0, ge=0)
    max_opening_m: float = Field(0.05, gt=0)
    max_force_n: float = Field(20.0, gt=0)
    geometry: GripperGeometry

    @model_validator(mode="after")
    def _within_stroke(self) -> GripperConfig:
        if self.max_opening_m > self.geometry.max_opening_m:
            raise ValueError(
                f"max_opening_m ({self.max_opening_m}) exceeds the fingers' stroke "
                f"geometry.max_opening_m ({self.geometry.max_opening_m})"
            )
        return self


class RobotCell(_Model):
    """The robot: sim, or an ABB controller (then rws, egm and tool are required)."""

    driver: Literal["sim", "abb"]
    rws: RwsConfig | None = None
    egm: EgmConfig | None = None
    tool: ToolFrame | None = None
    gripper: GripperConfig
    max_rotation_rad_s: float = Field(0.5, gt=0)

    @model_validator(mode="after")
    def _abb_needs_devices(self) -> RobotCell:
        if self.driver == "abb":
            missing = [n for n in ("rws", "egm", "tool") if getattr(self, n) is None]
            if missing:
                raise ValueError(f"driver abb needs {', '.join(missing)}")
        if self.tool is not None:
            flange_m = math.dist(self.tool.tcp_m, (0.0, 0.0, 0.0))
            top = self.gripper.geometry.top_m
            if top < flange_m:
                raise ValueError(
                    f"gripper.geometry.blocks end {top} m above the TCP, below the tool "
                    f"flange ({flange_m} m, tool.tcp_m): describe the parts up to it"
                )
        return self


class TactileCell(_Model):
    """The pads: sim, or the pad wire format over UDP (`udp: HOST:PORT`) or a serial port."""

    driver: Literal["sim", "pads"]
    udp: str | None = Field(None, pattern=r"^[^:]+:\d+$")
    serial_port: str | None = None
    baudrate: int = 460800
    calibration_file: Path | None = None

    @model_validator(mode="after")
    def _pads_need_a_transport(self) -> TactileCell:
        if self.driver == "pads" and (self.udp is None) == (self.serial_port is None):
            raise ValueError("driver pads needs exactly one of udp or serial_port")
        return self


class Workspace(_Model):
    """The box the TCP must stay in, world frame, m."""

    min_m: tuple[float, float, float]
    max_m: tuple[float, float, float]

    @model_validator(mode="after")
    def _ordered(self) -> Workspace:
        if not all(lo < hi for lo, hi in zip(self.min_m, self.max_m, strict=True)):
            raise ValueError("workspace min_m must be below max_m on every axis")
        return self


class CellConfig(_Model):
    """One cell file. `board`: where a scene drawn in its board's frame lies when the scene
    says `board: cell` (a scene's own board pose overrides it)."""

    name: str
    robot: RobotCell
    tactile: TactileCell
    workspace: Workspace
    board: BoardPose | None = None


def gripper_of(path: Path | None) -> GripperGeometry:
    """The gripper of the cell file at `path`; without one, the simulated cell's
    (`GripperGeometry()`, which deploy/cells/sim.yaml spells out)."""
    return GripperGeometry() if path is None else load_cell(path).robot.gripper.geometry


def load_cell(path: Path) -> CellConfig:
    """Read and check a cell file; ConfigError naming the file and the field."""
    try:
        data = load_yaml(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read cell file: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {describe(exc)}") from None
    try:
        return CellConfig.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "(top level)"
        raise ConfigError(f"{path}: {where}: {first['msg']}") from None
