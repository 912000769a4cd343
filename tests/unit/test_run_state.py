"""A cell's run-state folder: up exactly while its lock is held, found by name or alone."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

from services.commands.route_report import StatusLine
from services.commands.up import ps_lines, span
from shared.deployment.run_state import (
    STATE_FILE,
    CellLock,
    CellNotUpError,
    RunState,
    ServiceState,
    find_cell,
    is_up,
    read_state,
    runtime_root,
    write_state,
)
from shared.messages import RoutingStatus


def state_of(folder: Path, cell: str = "c1") -> RunState:
    return RunState(
        cell=cell,
        folder=folder,
        state="up",
        endpoint="tcp/127.0.0.1:7447",
        launcher_pid=1234,
        started_unix_s=1000.0,
        graph=None,
        cell_file=folder / "cell.yaml",
        scene_file=None,
        simulated=True,
        services=(
            ServiceState(
                name="recorder",
                state="up",
                pid=2000,
                starts=1,
                started_unix_s=1010.0,
                exit_code=None,
                stop_timeout_s=30.0,
                log=folder / "logs" / "recorder.log",
            ),
            ServiceState(
                name="sim_cell",
                state="restarting",
                pid=2001,
                starts=3,
                started_unix_s=1100.0,
                exit_code=1,
                stop_timeout_s=10.0,
                log=folder / "logs" / "sim_cell.log",
            ),
        ),
    )


def test_a_cell_is_up_exactly_while_its_lock_is_held(tmp_path: Path) -> None:
    folder = tmp_path / "c1"
    assert not is_up(folder)
    lock = CellLock(folder)
    assert lock.acquire()
    assert is_up(folder)
    assert not CellLock(folder).acquire()  # a second launcher is refused
    lock.release()
    assert not is_up(folder)
    again = CellLock(folder)
    assert again.acquire()
    again.release()


def test_the_state_reads_back_as_written(tmp_path: Path) -> None:
    state = state_of(tmp_path)
    write_state(tmp_path, state)
    assert read_state(tmp_path) == state
    assert [p.name for p in tmp_path.iterdir()] == [STATE_FILE]  # no temporary file left


def test_a_missing_or_broken_state_is_a_one_line_error(tmp_path: Path) -> None:
    with pytest.raises(CellNotUpError, match="no cell has run here"):
        read_state(tmp_path)
    (tmp_path / STATE_FILE).write_text("{not json", encoding="utf-8")
    with pytest.raises(CellNotUpError, match="unreadable run-state") as err:
        read_state(tmp_path)
    assert "\n" not in str(err.value)


def test_the_one_cell_up_is_found_and_two_need_a_name() -> None:
    root = runtime_root()  # the test's own $XDG_RUNTIME_DIR (tests/conftest.py)
    with pytest.raises(CellNotUpError, match="no cell is up"):
        find_cell(None, None)
    locks = []
    for cell in ("a", "b"):
        folder = root / cell
        locks.append(CellLock(folder))
        assert locks[-1].acquire()
        write_state(folder, state_of(folder, cell))
    with pytest.raises(CellNotUpError, match="cells a, b are up: say which with --cell"):
        find_cell(None, None)
    assert find_cell(None, "b") == root / "b"
    locks[0].release()
    assert find_cell(None, None) == root / "b"
    with pytest.raises(CellNotUpError, match="no cell is up"):
        find_cell(None, "a")
    assert find_cell(None, "a", running=False) == root / "a"  # its last run's logs
    locks[1].release()


def test_spans_read_as_people_count_time() -> None:
    assert [span(s) for s in (-1, 0, 59.9, 60, 187, 3599, 3600, 7500)] == [
        "0s",
        "0s",
        "59s",
        "1m00s",
        "3m07s",
        "59m59s",
        "1h00m",
        "2h05m",
    ]


def test_ps_shows_restarts_and_uptime_of_running_services_only(tmp_path: Path) -> None:
    head, titles, recorder, sim = ps_lines(state_of(tmp_path), now_unix_s=1130.0)
    assert head == "cell c1 up on tcp/127.0.0.1:7447, launcher pid 1234, up 2m10s"
    assert titles.split() == ["SERVICE", "STATE", "RESTARTS", "UPTIME", "PID"]
    assert recorder.split() == ["recorder", "up", "0", "2m00s", "2000"]
    assert sim.split() == ["sim_cell", "restarting", "2", "-", "-"]


def status(state: str, next_clip: int | None, step: int) -> RoutingStatus:
    return RoutingStatus(
        state=state, strategy="field", next_clip=next_clip, clipped=(), delta_s_m=0.0, step=step
    )


def test_off_a_terminal_the_status_line_is_written_on_a_change_of_state_or_clip() -> None:
    out = io.StringIO()
    now = [0.0]
    line = StatusLine(3, out, clock=lambda: now[0])
    for state, clip, step in [("moving", 1, 1), ("moving", 1, 2), ("clipping", 1, 3)]:
        now[0] += 1.0
        line.show(status(state, clip, step))
    now[0] += 1.0
    line.show(status("moving", 2, 4))
    line.close()
    assert out.getvalue().splitlines() == [
        "moving       clip 2 of 3  step 1  1.0 s",
        "clipping     clip 2 of 3  step 3  3.0 s",
        "moving       clip 3 of 3  step 4  4.0 s",
    ]
