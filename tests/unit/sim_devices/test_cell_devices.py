"""The devices sim_devices runs come from the gateways' cell file; unsuitable cells are named."""

from __future__ import annotations

from pathlib import Path

import pytest

from services.sim_devices.drivers.cell_devices import devices_from_cell
from shared.cell_config import load_cell
from shared.errors import ConfigError

CELLS = Path(__file__).resolve().parents[3] / "deploy" / "cells"


def test_the_sim_devices_cell(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("CABLEROUTE_RWS_PASSWORD", "from-env")
    devices = devices_from_cell(load_cell(CELLS / "sim-devices.yaml"))
    assert (devices.rws_host, devices.rws_port) == ("127.0.0.1", 18080)
    assert (devices.username, devices.password) == ("cableroute", "from-env")
    assert devices.egm_target == ("127.0.0.1", 6510)
    assert devices.pads_target == ("127.0.0.1", 5600)
    assert (Path(__file__).resolve().parents[3] / devices.calibration_file).is_file()


def test_the_password_must_be_set(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("CABLEROUTE_RWS_PASSWORD", raising=False)
    with pytest.raises(ConfigError, match="CABLEROUTE_RWS_PASSWORD is not set"):
        devices_from_cell(load_cell(CELLS / "sim-devices.yaml"))


@pytest.mark.parametrize(
    ("cell_file", "message"),
    [("sim.yaml", "needs robot.driver abb"), ("gofa.yaml", "plain HTTP")],
)
def test_cells_of_other_devices_are_refused(
    cell_file: str, message: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("CABLEROUTE_RWS_PASSWORD", "from-env")
    with pytest.raises(ConfigError, match=message):
        devices_from_cell(load_cell(CELLS / cell_file))


def test_pads_over_a_serial_port_are_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("CABLEROUTE_RWS_PASSWORD", "from-env")
    text = (CELLS / "sim-devices.yaml").read_text()
    path = tmp_path / "cell.yaml"
    path.write_text(text.replace("udp: 127.0.0.1:5600", "serial_port: /dev/ttyUSB0"))
    with pytest.raises(ConfigError, match=r"tactile\.driver pads with udp"):
        devices_from_cell(load_cell(path))
