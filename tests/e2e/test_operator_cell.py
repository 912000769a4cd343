"""The operator's cell from the command line: `up -d -f GRAPH`, `ps`, `start` the default
scenario, `echo`, `hz`, `logs`, `down` — and no process of the cell left after it."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader

from services.commands.exit_codes import EXIT_CANNOT_RUN, EXIT_DONE
from services.commands.packaged import graph_file
from shared import keys
from shared.deployment.launcher import free_port
from shared.deployment.run_state import is_up, read_state
from shared.strict_yaml import load_yaml

pytestmark = [
    pytest.mark.e2e,
    pytest.mark.slow,
    pytest.mark.usefixtures("clean_env"),
]

CELL = "opcell"
# One CLI run imports the whole command line (4 s of CPU) and, for `up` and `start`, waits
# for the cell; on 2 cores at load 20 one took 60 s of wall time for the imports alone.
RUN_TIMEOUT_S = 600.0


def cableroute(*argv: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """The command line in its own process, its output as text."""
    done = subprocess.run(
        [sys.executable, "-m", "services.cli", *argv],
        capture_output=True,
        text=True,
        timeout=RUN_TIMEOUT_S,
        cwd=cwd,
        check=False,
    )
    assert "Traceback" not in done.stderr + done.stdout, done.stderr
    return done


def gone(pid: int) -> bool:
    """Whether no process `pid` runs (a zombie waiting for its reaper counts as gone)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return True
    return state in ("Z", "X")


def write_graph(tmp_path: Path) -> Path:
    """The shipped simulated cell as an operator's own graph file: its own cell name, the
    shipped cell file and scene, the recordings in tmp, a setting for the recorder."""
    shipped = graph_file()
    data = load_yaml(shipped.read_text(encoding="utf-8"))
    data["name"] = "operator"
    data["cell"] = CELL
    data["cell_file"] = str((shipped.parent / data["cell_file"]).resolve())
    data["scene"] = str((shipped.parent / data["scene"]).resolve())
    recorder = data["services"]["recorder"]
    recorder["environment"] = {"RECORDER_OUTPUT_DIR": str(tmp_path / "recordings")}
    recorder["settings"] = {"fsync": False}
    path = tmp_path / "operator.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


@pytest.mark.timeout(3600)
def test_up_start_echo_hz_logs_down(tmp_path: Path) -> None:
    graph = write_graph(tmp_path)
    state_dir = tmp_path / "state"
    cell = ["--state-dir", str(state_dir)]
    pids: list[int] = []
    try:
        up = cableroute(
            "up", "-d", "-f", str(graph), "--port", str(free_port()), *cell, cwd=tmp_path
        )
        assert up.returncode == EXIT_DONE, up.stderr
        assert f"cell {CELL} up on tcp/127.0.0.1:" in up.stdout
        state = read_state(state_dir)
        pids = [state.launcher_pid, *(s.pid for s in state.services if s.pid is not None)]
        assert state.graph == graph.resolve()
        assert [s.state for s in state.services] == ["up"] * 7

        ps = cableroute("ps", *cell, cwd=tmp_path)
        assert ps.returncode == EXIT_DONE
        rows = {line.split()[0]: line.split() for line in ps.stdout.splitlines()[2:]}
        assert set(rows) == {s.name for s in state.services}
        assert all(r[1] == "up" and r[2] == "0" for r in rows.values()), ps.stdout

        start = cableroute("start", *cell, "--plot", str(tmp_path / "route.png"), cwd=tmp_path)
        assert start.returncode == EXIT_DONE, start.stdout + start.stderr
        assert start.stdout.startswith("outcome            routed")
        assert "clips inserted     1/1 [2]" in start.stdout
        assert "holding (truth)    [2]" in start.stdout
        status_lines = [line for line in start.stderr.splitlines() if " of 3  step " in line]
        assert status_lines, f"no live status line: {start.stderr}"
        assert any(line.startswith("moving ") for line in status_lines), status_lines
        assert (tmp_path / "route.png").stat().st_size > 0

        echo = cableroute("echo", "robot.state", "-n", "2", "--json", *cell, cwd=tmp_path)
        assert echo.returncode == EXIT_DONE, echo.stderr
        states = [json.loads(line) for line in echo.stdout.splitlines()]
        assert len(states) == 2
        assert {s["key"] for s in states} == {keys.topic("robot.state").key(CELL)}
        assert states[0]["message"]["seq"] < states[1]["message"]["seq"]
        assert len(states[0]["message"]["tcp"]["position_m"]) == 3

        truth = cableroute("echo", "sim/truth", "-n", "1", *cell, cwd=tmp_path)
        assert truth.returncode == EXIT_DONE, truth.stderr
        header, _, body = truth.stdout.partition("\n")
        assert header == f"# {keys.topic('sim.truth').key(CELL)}"
        shown = yaml.safe_load(body.removesuffix("---\n"))
        assert shown["captured"] == [True, True, True]  # clip 2 holds the hose
        assert shown["centreline_m"][-1].startswith("... ")  # the long array is shortened

        hz = cableroute("hz", "robot.state", "-n", "2", *cell, cwd=tmp_path)
        assert hz.returncode == EXIT_DONE, hz.stderr
        reports = hz.stdout.splitlines()
        assert len(reports) == 2
        for report in reports:
            name, rate, unit, *_ = report.split()
            assert (name, unit) == ("robot.state", "Hz")
            assert 0 < float(rate) <= 2 * 250  # the gateway streams at 250 Hz at most

        logs = cableroute("logs", "recorder", *cell, cwd=tmp_path)
        assert logs.returncode == EXIT_DONE
        lines = logs.stdout.splitlines()
        assert lines
        assert all(line.startswith("recorder | ") for line in lines)
        assert any(" INFO    recording path=" in line for line in lines), lines[:5]

        down = cableroute("down", *cell, cwd=tmp_path)
        assert down.returncode == EXIT_DONE, down.stderr
        assert down.stdout.strip() == f"cell {CELL} down"
        assert not is_up(state_dir)
        left = [pid for pid in pids if not gone(pid)]
        assert not left, f"still running: {left}"
        assert read_state(state_dir).state == "down"

        again = cableroute("down", *cell, cwd=tmp_path)
        assert again.returncode == EXIT_CANNOT_RUN
        assert again.stderr.strip() == f"cableroute down: no cell is up ({state_dir})"
    finally:
        if is_up(state_dir):
            os.kill(read_state(state_dir).launcher_pid, signal.SIGKILL)

    (recording,) = (tmp_path / "recordings").glob(f"{CELL}_*.mcap")
    with recording.open("rb") as f:
        reader = make_reader(f)
        attachments = {a.name for a in reader.iter_attachments()}
        metadata = {m.name for m in reader.iter_metadata()}
    assert "graph/operator.yaml" in attachments
    assert {f"graph.{s.name}" for s in state.services} <= metadata
