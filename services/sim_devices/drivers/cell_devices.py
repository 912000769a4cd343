"""Where the fake devices are, from the gateways' cell file (so both sides read one file)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlsplit

from shared.cell_config import CellConfig
from shared.errors import ConfigError


@dataclass(frozen=True)
class Devices:
    """The controller's RWS endpoint and user, the EGM and pad frames' destinations."""

    rws_host: str
    rws_port: int
    username: str
    password: str
    egm_target: tuple[str, int]
    pads_target: tuple[str, int]
    calibration_file: Path


def devices_from_cell(cell: CellConfig) -> Devices:
    """The devices of an ABB + UDP pads cell with plain-HTTP RWS (reads the password now)."""
    robot, tactile = cell.robot, cell.tactile
    if robot.driver != "abb" or robot.rws is None or robot.egm is None:
        raise ConfigError(f"cell {cell.name}: sim_devices needs robot.driver abb")
    url = urlsplit(robot.rws.base_url)
    if url.scheme != "http" or url.hostname is None or url.port is None:
        raise ConfigError(
            f"cell {cell.name}: sim_devices serves RWS over plain HTTP: robot.rws.base_url "
            f"must be http://HOST:PORT, got {robot.rws.base_url!r}"
        )
    if robot.rws.auth != "basic":
        raise ConfigError(f"cell {cell.name}: the fake controller speaks basic authentication")
    if tactile.driver != "pads" or tactile.udp is None or tactile.calibration_file is None:
        raise ConfigError(
            f"cell {cell.name}: sim_devices needs tactile.driver pads with udp and calibration_file"
        )
    pads_host, pads_port = tactile.udp.rsplit(":", 1)
    return Devices(
        rws_host=url.hostname,
        rws_port=url.port,
        username=robot.rws.credentials.username,
        password=robot.rws.credentials.password(),
        egm_target=(robot.egm.bind_host, robot.egm.bind_port),
        pads_target=(pads_host, int(pads_port)),
        calibration_file=tactile.calibration_file,
    )
