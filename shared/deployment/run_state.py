"""The run-state of a cell brought up by `cableroute up`: one folder per cell.

In it: `state.json` (the cell's name, router endpoint, launcher pid and every service's
pid, state, starts and start time), `lock` (held with flock by the launcher for as long as
the cell runs: a cell is up exactly while its lock is held, whatever pids are written),
`logs/<service>.log` (each service's output), `scene.yaml` (the scene the services got) and
`launcher.log` when the launcher runs detached. The folder is `--state-dir`, else
`$XDG_RUNTIME_DIR/cableroute/<cell>`, else `<temp dir>/cableroute-<uid>/<cell>`.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import tempfile
from pathlib import Path
from typing import IO

from pydantic import BaseModel, ConfigDict, ValidationError

from shared.deployment.launcher import Launcher
from shared.errors import CableRouteError
from shared.keys import check_name

STATE_FILE = "state.json"
LOCK_FILE = "lock"
LOG_DIR = "logs"
LAUNCHER_LOG = "launcher.log"
SCENE_FILE = "scene.yaml"


class CellNotUpError(CableRouteError):
    """No cell is up where a command looked (or several, and it cannot tell which)."""


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class ServiceState(_Frozen):
    """One service of a running cell, as the launcher last saw it."""

    name: str
    state: str  # waiting, starting, up, restarting, exited, stopping, stopped
    pid: int | None
    starts: int
    started_unix_s: float | None
    exit_code: int | None
    stop_timeout_s: float
    log: Path


class RunState(_Frozen):
    """The cell: where its router is, who runs it, what it runs."""

    cell: str
    folder: Path
    state: str  # starting, up, stopping, down
    endpoint: str
    launcher_pid: int
    started_unix_s: float
    graph: Path | None
    cell_file: Path
    scene_file: Path | None
    simulated: bool
    operator_env: Path | None = None  # credentials of a --secure cell's operator
    failure: str | None = None
    services: tuple[ServiceState, ...] = ()


def runtime_root() -> Path:
    """Where every cell's folder is: $XDG_RUNTIME_DIR/cableroute, else a per-user temp dir."""
    runtime = os.environ.get("XDG_RUNTIME_DIR")
    if runtime:
        return Path(runtime) / "cableroute"
    return Path(tempfile.gettempdir()) / f"cableroute-{os.getuid()}"


def cell_folder(cell: str) -> Path:
    """The run-state folder of cell `cell` under `runtime_root()`."""
    return runtime_root() / check_name("cell", cell)


def is_up(folder: Path) -> bool:
    """Whether a launcher holds the folder's lock (its cell runs)."""
    try:
        fd = os.open(folder / LOCK_FILE, os.O_RDONLY | os.O_CLOEXEC)
    except FileNotFoundError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)  # closing releases a lock this took
    return False


class CellLock:
    """The lock a launcher holds on its cell's folder while the cell runs."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self._file: IO[bytes] | None = None

    def acquire(self) -> bool:
        """Take the lock (creating the folder, private to this user); False if it is held."""
        self.folder.mkdir(parents=True, exist_ok=True, mode=0o700)
        file = (self.folder / LOCK_FILE).open("ab")
        try:
            fcntl.flock(file.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            file.close()
            return False
        self._file = file
        return True

    def release(self) -> None:
        """Let go of the lock (idempotent)."""
        if self._file is not None:
            self._file.close()
            self._file = None


def write_state(folder: Path, state: RunState) -> None:
    """Replace `state.json` in one step (readers never see half a file)."""
    tmp = folder / f".{STATE_FILE}.{os.getpid()}"
    tmp.write_text(state.model_dump_json(indent=1), encoding="utf-8")
    os.replace(tmp, folder / STATE_FILE)


def read_state(folder: Path) -> RunState:
    """The folder's `state.json`; CellNotUpError when there is none or it cannot be read."""
    path = folder / STATE_FILE
    try:
        return RunState.model_validate(json.loads(path.read_text(encoding="utf-8")))
    except FileNotFoundError:
        raise CellNotUpError(f"no cell has run here ({folder})") from None
    except (OSError, ValueError, ValidationError) as exc:
        why = " ".join(str(exc).split())[:200]
        raise CellNotUpError(f"unreadable run-state {path}: {why}") from None


def snapshot(base: RunState, launcher: Launcher) -> RunState:
    """`base` with the launcher's state and every child's."""
    rows = tuple(
        ServiceState(
            name=child.spec.name,
            state=child.state,
            pid=child.pid,
            starts=child.starts,
            started_unix_s=child.started_unix_s,
            exit_code=child.exit_code,
            stop_timeout_s=child.spec.stop_timeout_s,
            log=base.folder / LOG_DIR / f"{child.spec.name}.log",
        )
        for child in launcher.children.values()
    )
    return base.model_copy(
        update={"state": launcher.state, "failure": launcher.failure, "services": rows}
    )


def folders() -> list[Path]:
    """Every cell folder under `runtime_root()` that has a run-state."""
    root = runtime_root()
    with contextlib.suppress(FileNotFoundError):
        return sorted(p.parent for p in root.glob(f"*/{STATE_FILE}"))
    return []


def find_cell(state_dir: Path | None, cell: str | None, *, running: bool = True) -> Path:
    """The folder of the cell a command acts on: `state_dir`, else `cell`'s, else the one
    cell up (or, with `running=False`, the one that has a run-state); CellNotUpError otherwise."""
    if state_dir is not None or cell is not None:
        folder = state_dir if state_dir is not None else cell_folder(str(cell))
        if running and not is_up(folder):
            raise CellNotUpError(f"no cell is up ({folder})")
        return folder
    candidates = [f for f in folders() if is_up(f)]
    if not candidates and not running:
        candidates = folders()
    if len(candidates) == 1:
        return candidates[0]
    root = runtime_root()
    if not candidates:
        raise CellNotUpError(f"no cell is up (none under {root})")
    names = ", ".join(f.name for f in candidates)
    raise CellNotUpError(f"cells {names} are up: say which with --cell")
