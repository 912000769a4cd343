"""The cell file picks each gateway's driver; without one, the simulated cell."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from services.robot_gateway.app import make_driver as robot_driver
from services.robot_gateway.drivers.abb import AbbDriver
from services.robot_gateway.drivers.sim import SimRobotDriver
from services.robot_gateway.settings import Settings as RobotSettings
from services.tactile_gateway.app import make_driver as tactile_driver
from services.tactile_gateway.drivers.sim import SimTactileDriver
from services.tactile_gateway.settings import Settings as TactileSettings
from shared.errors import ConfigError
from shared.runtime import ServiceContext
from shared.testing.fake_clock import FakeClock
from shared.testing.memory_bus import InMemoryBus

CELLS = Path(__file__).resolve().parents[3] / "deploy" / "cells"


def _ctx() -> ServiceContext:
    """A context whose bus the sim drivers are built on (nothing is sent)."""
    clock = FakeClock()
    return ServiceContext("robot_gateway", RobotSettings(), InMemoryBus(clock), clock, 0.0)


@pytest.mark.usefixtures("clean_env")
def test_without_a_cell_file_the_gateways_drive_the_simulated_cell() -> None:
    driver, settings = robot_driver(_ctx(), RobotSettings())
    assert isinstance(driver, SimRobotDriver)
    assert settings.workspace_min_m == RobotSettings().workspace_min_m
    pads, _ = tactile_driver(_ctx(), TactileSettings())
    assert isinstance(pads, SimTactileDriver)


@pytest.mark.usefixtures("clean_env")
def test_the_sim_cell_file_sets_the_workspace() -> None:
    driver, settings = robot_driver(_ctx(), RobotSettings(cell_file=CELLS / "sim.yaml"))
    assert isinstance(driver, SimRobotDriver)
    assert settings.workspace_min_m == (0.25, -0.35, 0.02)
    assert settings.workspace_max_m == (0.75, 0.35, 0.45)


@pytest.mark.usefixtures("clean_env")
def test_the_gofa_cell_file_picks_the_abb_driver(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    cell = yaml.safe_load((CELLS / "gofa.yaml").read_text())
    cell["robot"]["rws"]["verify"] = False  # no controller certificate on this machine
    del cell["tactile"]["calibration_file"]
    path = tmp_path / "cell.yaml"
    path.write_text(yaml.safe_dump(cell))
    monkeypatch.setenv("CABLEROUTE_RWS_PASSWORD", "not-a-real-password")
    driver, settings = robot_driver(_ctx(), RobotSettings(cell_file=path))
    assert isinstance(driver, AbbDriver)
    assert settings.workspace_max_m == tuple(cell["workspace"]["max_m"])
    # The pads cannot run uncalibrated: the gateway says what is missing.
    with pytest.raises(ConfigError, match="calibration_file"):
        tactile_driver(_ctx(), TactileSettings(cell_file=path))
