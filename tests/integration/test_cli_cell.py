"""The cell commands as a user runs them, on loopback: no router, no robot gateway, a service
that refuses its settings or cannot start. One line, a documented code, never a traceback."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from services.commands.exit_codes import EXIT_BAD_INPUT, EXIT_CANNOT_RUN
from services.recorder.drivers.mcap_file import McapSink
from shared import keys
from shared.deployment.launcher import free_port

pytestmark = [
    pytest.mark.integration,
    pytest.mark.usefixtures("clean_env"),
    pytest.mark.timeout(300),  # one CLI run (a router and a service process) per test
]

REPO = Path(__file__).resolve().parents[2]
# A suite whose cell fails used 7 s of CPU and 72 s of wall time at load 24 on 2 cores.
RUN_TIMEOUT_S = 240.0


def nobody() -> str:
    """An endpoint on a free loopback port: no router listens there."""
    return f"tcp/127.0.0.1:{free_port()}"


def cableroute(
    *argv: str, env: dict[str, str] | None = None, cwd: Path | None = None
) -> subprocess.CompletedProcess[str]:
    """Run the command line in its own process; its output as text."""
    return subprocess.run(
        [sys.executable, "-m", "services.cli", *argv],
        capture_output=True,
        text=True,
        timeout=RUN_TIMEOUT_S,
        env={**os.environ, **(env or {})},
        cwd=cwd,
        check=False,
    )


def one_line_error(done: subprocess.CompletedProcess[str], code: int) -> str:
    """The single stderr line of a run that must end with `code` and no traceback."""
    assert "Traceback" not in done.stderr + done.stdout
    assert done.returncode == code, done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1, lines
    return lines[0]


def last_line(done: subprocess.CompletedProcess[str], code: int) -> str:
    """The last stderr line (the services log above it) of a run ending with `code`."""
    assert "Traceback" not in done.stderr + done.stdout
    assert done.returncode == code, done.stderr
    return done.stderr.splitlines()[-1]


def test_health_without_a_router_says_so_and_exits_3() -> None:
    port = free_port()
    line = one_line_error(cableroute("health", "--port", str(port)), EXIT_CANNOT_RUN)
    assert line.startswith(f"cableroute health: no router reachable at tcp/127.0.0.1:{port}: ")
    assert ".rs:" not in line  # no Rust source location from Zenoh


def test_stop_without_a_router_says_the_robot_was_not_reached() -> None:
    endpoint = nobody()
    line = one_line_error(cableroute("stop", "--connect", endpoint), EXIT_CANNOT_RUN)
    assert line.startswith("cableroute stop: stop NOT sent, the robot was NOT reached: ")
    assert f"no router reachable at {endpoint}" in line


def test_stop_without_a_robot_gateway_says_the_robot_was_not_reached(
    router_endpoint: str,
) -> None:
    done = cableroute("stop", "--connect", router_endpoint, "--cell", "c1", "--timeout-s", "0.3")
    line = one_line_error(done, EXIT_CANNOT_RUN)
    key = keys.topic("robot.cmd.stop").key("c1")
    assert line == (
        "cableroute stop: stop NOT sent, the robot was NOT reached: "
        f"no robot gateway subscribed to {key} within 0.3 s"
    )
    assert "stop sent" not in done.stdout


def test_replay_without_a_router_exits_3(tmp_path: Path) -> None:
    recording = tmp_path / "r.mcap"
    sink = McapSink.create(recording)
    sink.write("cableroute/c1/x/y", b"raw", "text/plain", 1)
    sink.close()
    line = one_line_error(cableroute("replay", str(recording), "--connect", nobody()), 3)
    assert line.startswith("cableroute replay: cannot open Zenoh session: ")


# The recorder is the lightest service to start (and the first of the table): its failure
# lands well within the launcher's 30 s wait for READY=1 even on a loaded host.


@pytest.mark.slow
def test_up_with_a_service_refusing_its_settings_exits_2_from_any_directory(
    tmp_path: Path,
) -> None:
    done = cableroute(
        "up",
        "--only",
        "recorder",
        "--port",
        str(free_port()),
        env={"RECORDER_LOG_LEVEL": "LOUD"},
        cwd=tmp_path,  # the default scene is found from here too
    )
    assert "cannot read scene file" not in done.stderr
    last_line(done, EXIT_BAD_INPUT)
    assert "recorder exited with code 78 (bad configuration: see its log)" in done.stderr


@pytest.mark.slow
def test_up_with_a_service_that_cannot_start_exits_3() -> None:
    done = cableroute(
        "up",
        "--only",
        "recorder",
        "--port",
        str(free_port()),
        env={"RECORDER_ZENOH_CONNECT": f'["{nobody()}"]'},
    )
    last_line(done, EXIT_CANNOT_RUN)
    assert "giving up reason=recorder " in done.stderr  # exited 1 (or, if slow, no READY=1)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("env", "code", "why"),
    [
        ({"RECORDER_LOG_LEVEL": "LOUD"}, EXIT_BAD_INPUT, "exited with code 78 (bad configuration"),
        ({"RECORDER_ZENOH_CONNECT": f'["{nobody()}"]'}, EXIT_CANNOT_RUN, ""),
    ],
    ids=["bad-setting", "cannot-start"],
)
def test_route_whose_cell_does_not_come_up(
    env: dict[str, str], code: int, why: str, tmp_path: Path
) -> None:
    scene = REPO / "deploy" / "scenarios" / "default.yaml"
    line = last_line(cableroute("route", str(scene), env=env, cwd=tmp_path), code)
    assert line.startswith("cableroute route: the route failed to run: the cell did not come up: ")
    assert f"recorder {why}" in line


@pytest.mark.slow
def test_suite_whose_cell_does_not_come_up_keeps_the_row_and_exits_3(tmp_path: Path) -> None:
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    shutil.copy(REPO / "deploy" / "scenarios" / "default.yaml", scenes / "a.yaml")
    out = tmp_path / "out"
    done = cableroute("suite", str(scenes), "--out", str(out), env={"RECORDER_LOG_LEVEL": "LOUD"})
    line = last_line(done, EXIT_CANNOT_RUN)
    assert line == "cableroute suite: 1 of 1 routes could not run (their rows say why)"
    assert "recorder exited with code 78" in (out / "suite.md").read_text()
