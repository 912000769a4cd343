"""`python -m services.cli` as a user runs it: expected conditions end with one line on stderr
and a documented exit code, never a traceback. No network: nothing here opens Zenoh."""

from __future__ import annotations

import os
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pytest

from services.commands.exit_codes import (
    EXIT_BAD_INPUT,
    EXIT_DONE,
    EXIT_OUTPUT_CLOSED,
)

# Up to three CLI starts per test, each seconds of imports on a loaded host.
pytestmark = [pytest.mark.usefixtures("clean_env"), pytest.mark.timeout(360)]

REPO = Path(__file__).resolve().parents[3]
DEFAULT = REPO / "deploy" / "scenarios" / "default.yaml"
RUN_TIMEOUT_S = 100.0  # a CLI start imports numpy, pydantic and mcap: seconds on a loaded host


def cableroute(
    *argv: str, cwd: Path | None = None, stdout: int = subprocess.PIPE
) -> subprocess.CompletedProcess[str]:
    """Run the command line in its own process; stdout (if piped) and stderr as text."""
    return subprocess.run(
        [sys.executable, "-m", "services.cli", *argv],
        cwd=cwd,
        stdout=stdout,
        stderr=subprocess.PIPE,
        text=True,
        timeout=RUN_TIMEOUT_S,
        check=False,
    )


def one_line_error(done: subprocess.CompletedProcess[str], code: int) -> str:
    """The single stderr line of a run that must end with `code` and no traceback."""
    assert "Traceback" not in done.stderr + (done.stdout or "")
    assert done.returncode == code, done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1, lines
    return lines[0]


def test_version_comes_from_the_package_metadata() -> None:
    done = cableroute("--version")
    assert done.returncode == EXIT_DONE
    assert done.stdout == f"cableroute {version('cableroute')}\n"


@pytest.mark.parametrize(
    "argv",
    [
        ("shape", str(DEFAULT)),
        ("--help",),
        ("deploy", "units", "--prefix", "{tmp}"),
    ],
    ids=["shape", "help", "deploy-units"],
)
def test_output_closed_early_stops_quietly(argv: tuple[str, ...], tmp_path: Path) -> None:
    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader is gone before anything is written: every write fails
    try:
        done = cableroute(*(a.format(tmp=tmp_path) for a in argv), stdout=write_end)
    finally:
        os.close(write_end)
    assert "Traceback" not in done.stderr
    assert "BrokenPipeError" not in done.stderr
    assert done.stderr == ""
    # --help is printed by argparse, which ignores a failed write and exits 0 itself
    assert done.returncode == (EXIT_DONE if argv == ("--help",) else EXIT_OUTPUT_CLOSED)


def test_recording_info_on_a_file_that_is_not_mcap(tmp_path: Path) -> None:
    junk = tmp_path / "notes.txt"
    junk.write_text("not a recording\n")
    line = one_line_error(cableroute("recording", "info", str(junk)), EXIT_BAD_INPUT)
    assert (
        line
        == f"cableroute recording info: {junk}: not an MCAP recording (no MCAP magic at its start)"
    )
    line = one_line_error(cableroute("recording", "info", str(tmp_path / "no.mcap")), 2)
    assert line.endswith("no.mcap: No such file or directory")


def test_a_scene_with_a_key_twice_names_the_key_and_line(tmp_path: Path) -> None:
    text = DEFAULT.read_text() + "name: again\n"
    scene = tmp_path / "twice.yaml"
    scene.write_text(text)
    line = one_line_error(cableroute("shape", str(scene)), EXIT_BAD_INPUT)
    assert f"duplicate key 'name' on line {len(text.splitlines())}" in line


def test_a_scene_in_millimetres_says_so(tmp_path: Path) -> None:
    scene = tmp_path / "mm.yaml"
    scene.write_text(DEFAULT.read_text().replace("length_m: 0.73", "length_m: 730"))
    line = one_line_error(
        cableroute(
            "plan",
            str(scene),
            "--tcp",
            *["0.3", "0", "0.1", "1", "0", "0", "0"],
            "--lookahead-m",
            "0.1",
            "--no-shape",
        ),
        EXIT_BAD_INPUT,
    )
    assert "the lengths look like millimetres (SI metres expected)" in line


def test_route_refuses_bad_outputs_and_cell_files_before_it_starts(tmp_path: Path) -> None:
    line = one_line_error(
        cableroute("route", str(DEFAULT), "--plot", str(tmp_path / "r.xyz")), EXIT_BAD_INPUT
    )
    assert "cannot draw a .xyz picture" in line
    cell = tmp_path / "cell.yaml"
    cell.write_text("name: x\nrobot: {driver: sim}\n")
    line = one_line_error(
        cableroute("route", str(DEFAULT), "--hardware-drivers", str(cell)), EXIT_BAD_INPUT
    )
    assert line.startswith(f"cableroute route: {cell}: robot.gripper")  # a cell names its gripper
    line = one_line_error(cableroute("route", str(tmp_path / "none.yaml")), EXIT_BAD_INPUT)
    assert "cannot read scene file" in line


def test_experiments_find_the_shipped_scenes_from_another_directory(tmp_path: Path) -> None:
    blocker = tmp_path / "out"
    blocker.write_text("a file where the results folder should go")
    done = cableroute("experiments", "--out", "out", cwd=tmp_path)
    # the three scenes loaded (no "cannot read scene file"); the results folder is next
    assert one_line_error(done, EXIT_BAD_INPUT) == (
        "cableroute experiments: out: cannot create the folder: File exists"
    )
    line = one_line_error(cableroute("experiments", "--only", "IV", cwd=tmp_path), 2)
    assert line == "cableroute experiments: --only: ['IV'] not among I, II, III"


def test_a_service_run_by_the_cli_with_a_bad_setting_exits_2(tmp_path: Path) -> None:
    settings = tmp_path / "gateway.yaml"
    settings.write_text("robot_gateway:\n  no_such_setting: 1\n")
    done = cableroute("robot_gateway", "--config", str(settings))
    assert "Traceback" not in done.stderr
    assert done.returncode == EXIT_BAD_INPUT  # the service exits 78
    (line,) = done.stderr.splitlines()  # the service's own log line, JSON
    assert '"bad configuration"' in line
    assert "no_such_setting" in line


def test_deploy_and_up_refuse_bad_values_with_2(tmp_path: Path) -> None:
    line = one_line_error(
        cableroute("deploy", "units", "--prefix", str(tmp_path), "--cell", "B A D"), 2
    )
    assert line.startswith("cableroute deploy units: cell 'B A D'")
    line = one_line_error(cableroute("up", "--only", "sim_cell,nope"), EXIT_BAD_INPUT)
    assert line.startswith("cableroute up: --only: no service 'nope'")
