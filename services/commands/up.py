"""`cableroute up [-f GRAPH] [-d]`, `cableroute down`, `cableroute ps`: a cell's lifecycle.

`up` runs a graph file (default the shipped simulated cell, deploy/graphs/sim.yaml) in the
foreground until Ctrl-C, or with `-d` detached: it then starts the launcher as a process of
its own session and returns once every service said READY=1 (or with the launcher's
one-line reason and exit code when the cell did not come up). Either way the launcher
keeps the cell's run-state folder (shared/deployment/run_state.py): state.json, the services' logs,
the scene they got. `down` sends the launcher SIGTERM and waits for it to exit (it stops
the services in reverse order); `ps` shows the services from the run-state.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import os
import select
import shutil
import signal
import sys
import time
from pathlib import Path

import yaml

from services.commands.cell_args import cell_name, graph_of, state_dir_arg
from services.commands.exit_codes import EXIT_CANNOT_RUN, EXIT_DONE, fail, from_service, one_line
from services.commands.live_view import add_view_option, view_url, with_view
from shared.cell_config import load_cell
from shared.deployment.graph_env import graph_environment
from shared.deployment.launcher import Launcher, LaunchError, launch
from shared.deployment.run_state import (
    LAUNCHER_LOG,
    LOG_DIR,
    SCENE_FILE,
    CellLock,
    RunState,
    cell_folder,
    find_cell,
    is_up,
    read_state,
    snapshot,
    write_state,
)
from shared.deployment.service_table import DEFAULT_PORT, Graph
from shared.deployment.zenoh_acl import local_secure_cell
from shared.errors import CableRouteError, ConfigError
from shared.logs import setup_logging
from shared.scene import Scene, load_scene

ROUTER_CLOSE_S = 10.0  # beyond the services' stop timeouts: the router's close, the state
KILLED_GONE_S = 5.0  # after SIGKILL, for the kernel to end the launcher
UP = "up"
FAILED = "failed"


class _Announce:
    """How a detached launcher tells `up -d` that the cell is up, or why it is not."""

    def __init__(self, fd: int | None) -> None:
        self._fd = fd

    def _say(self, line: str) -> None:
        if self._fd is not None:
            with contextlib.suppress(OSError):
                os.write(self._fd, (line + "\n").encode())
                os.close(self._fd)
            self._fd = None

    def up(self) -> None:
        """The cell is up."""
        self._say(UP)

    def failed(self, reason: str) -> None:
        """The cell did not come up, or went down: `reason` in one line."""
        self._say(f"{FAILED} {' '.join(reason.split())}")


def _folder(args: argparse.Namespace, cell: str) -> Path:
    return Path(args.state_dir).absolute() if args.state_dir else cell_folder(cell)


def _scene_of(args: argparse.Namespace, graph: Graph) -> Path | None:
    if args.scene:
        return Path(args.scene).absolute()
    if graph.scene is None and graph.simulated:
        raise ConfigError(f"graph {graph.name} simulates the cell: it needs a scene (--scene)")
    return graph.scene


def _already_up(folder: Path, cell: str) -> str:
    try:
        pid = f"launcher pid {read_state(folder).launcher_pid}, "
    except CableRouteError:
        pid = ""
    return f"cell {cell} is already up ({pid}state in {folder}): `cableroute down` first"


def _up(args: argparse.Namespace) -> int:
    announce = _Announce(args.ready_fd)
    try:
        return _bring_up(args, announce)
    except (CableRouteError, LaunchError, OSError) as exc:
        announce.failed(one_line(exc))
        raise
    except KeyError as exc:  # --only naming no service of the graph
        announce.failed(f"--only: {exc.args[0]}")
        return fail("up", f"--only: {exc.args[0]}", 2)


def _graph_and_view(args: argparse.Namespace) -> tuple[Graph, dict[str, str]]:
    """The graph of -f/--only, with the viewer when --view, and the viewer's environment."""
    try:
        graph, view_env = with_view(graph_of(args), {}, args.view)
    except KeyError as exc:
        if args.view is None:
            raise
        raise ConfigError(f"--view: {exc.args[0]}") from None
    if args.port is not None and graph.router.connect is not None:
        raise ConfigError(f"--port: the router of graph {graph.name} is {graph.router.connect}")
    return graph, view_env


def _fresh_run(folder: Path, scene: Scene | None) -> tuple[Path, Path | None]:
    """Empty the logs folder and write the scene the services get; (logs, scene file)."""
    logs = folder / LOG_DIR
    shutil.rmtree(logs, ignore_errors=True)
    logs.mkdir()
    if scene is None:
        return logs, None
    given = folder / SCENE_FILE
    given.write_text(yaml.safe_dump(scene.model_dump(mode="json")), encoding="utf-8")
    return logs, given


def _bring_up(args: argparse.Namespace, announce: _Announce) -> int:
    graph, view_env = _graph_and_view(args)
    cell = args.cell or graph.cell
    folder = _folder(args, cell)
    cell_file = load_cell(graph.cell_file)
    scene_path = _scene_of(args, graph)
    scene = None if scene_path is None else load_scene(scene_path, cell_file.board)
    if args.detach:
        return _detach(args, graph, cell, folder)
    setup_logging("launcher", "INFO", "text")
    lock = CellLock(folder)
    if not lock.acquire():
        why = _already_up(folder, cell)
        announce.failed(why)
        return fail("up", why, EXIT_CANNOT_RUN)
    secure = folder / "secure"
    try:
        logs, given = _fresh_run(folder, scene)
        env = {**graph_environment(graph, folder, given), **view_env}
        external = graph.router.connect
        port = None if external else (args.port or graph.router.port or DEFAULT_PORT)
        endpoint = external or f"tcp/127.0.0.1:{port}"
        router_conf, child_env, operator = None, None, None
        if args.secure:
            shutil.rmtree(secure, ignore_errors=True)
            secure.mkdir(mode=0o700)
            router_conf, child_env = local_secure_cell(cell, endpoint, secure, graph.names)
            operator = secure / "operator.env"
            print(f"credentials in {secure}; operator: set -a; . {operator}; set +a", flush=True)
        base = RunState(
            cell=cell,
            folder=folder,
            state="starting",
            endpoint=endpoint,
            launcher_pid=os.getpid(),
            started_unix_s=time.time(),
            graph=graph.source,
            cell_file=graph.cell_file,
            scene_file=given,
            simulated=graph.simulated,
            operator_env=operator,
        )
        launcher = Launcher(
            graph.services,
            cell=cell,
            port=port,
            external_router=external,
            extra_env=env,
            router_conf=router_conf,
            child_env=child_env,
            log_dir=logs,
            on_change=lambda: write_state(folder, snapshot(base, launcher)),
        )
        write_state(folder, snapshot(base, launcher))

        def on_up() -> None:
            announce.up()
            if args.view is not None:
                print(f"live view on {view_url(args.view)}", flush=True)
            print(f"state and logs in {folder}; stop with `cableroute down`", flush=True)

        code = asyncio.run(launch(launcher, on_up))
    finally:
        shutil.rmtree(secure, ignore_errors=True)
        lock.release()
    if code != 0:
        went = "went down" if launcher.up.is_set() else "did not come up"
        why = f"the cell {went}: {launcher.failure} (service logs in {logs})"
        announce.failed(why)
        fail("up", why, from_service(code))
    return from_service(code)


def _detach(args: argparse.Namespace, graph: Graph, cell: str, folder: Path) -> int:
    """Start the launcher in its own session, its output in launcher.log; wait for it to say
    the cell is up (exit 0) or why not (its exit code)."""
    if is_up(folder):
        return fail("up", _already_up(folder, cell), EXIT_CANNOT_RUN)
    folder.mkdir(parents=True, exist_ok=True, mode=0o700)
    ready_fd = 3
    argv = [sys.executable, "-m", "services.cli", "up", "--state-dir", str(folder)]
    argv += ["--cell", cell, "--ready-fd", str(ready_fd)]
    if graph.source is not None:
        argv += ["-f", str(graph.source)]
    if args.only:
        argv += ["--only", args.only]
    if args.scene:
        argv += ["--scene", str(Path(args.scene).absolute())]
    if args.port is not None:
        argv += ["--port", str(args.port)]
    if args.secure:
        argv.append("--secure")
    if args.view is not None:
        argv += ["--view", str(args.view)]
    log_path = folder / LAUNCHER_LOG
    read_end, write_end = os.pipe()
    log_fd = os.open(log_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_CLOEXEC, 0o600)
    try:
        pid = os.posix_spawn(
            sys.executable,
            argv,
            dict(os.environ),
            file_actions=[
                (os.POSIX_SPAWN_OPEN, 0, os.devnull, os.O_RDONLY, 0),
                (os.POSIX_SPAWN_DUP2, log_fd, 1),
                (os.POSIX_SPAWN_DUP2, log_fd, 2),
                (os.POSIX_SPAWN_DUP2, write_end, ready_fd),
            ],
            setsid=True,
        )
    finally:
        os.close(write_end)
        os.close(log_fd)
    with os.fdopen(read_end, "rb") as said:
        line = said.readline().decode(errors="replace").strip()
    if line == UP:
        state = read_state(folder)
        print(f"cell {cell} up on {state.endpoint}, detached (launcher pid {pid})")
        if args.secure and state.operator_env is not None:
            print(f"operator: set -a; . {state.operator_env}; set +a")
        if args.view is not None:
            print(f"live view on {view_url(args.view)}")
        print(f"state and logs in {folder}; stop with `cableroute down`")
        return EXIT_DONE
    _, status = os.waitpid(pid, 0)
    code = os.waitstatus_to_exitcode(status)
    if line.startswith(FAILED):
        return fail("up", line.removeprefix(FAILED).strip(), code or EXIT_CANNOT_RUN)
    return fail("up", f"the launcher exited with code {code}: see {log_path}", EXIT_CANNOT_RUN)


def _wait_gone(pidfd: int, timeout_s: float) -> bool:
    """Whether the process of `pidfd` ended within `timeout_s` (the fd becomes readable)."""
    ready, _, _ = select.select([pidfd], [], [], timeout_s)
    return bool(ready)


def _down(args: argparse.Namespace) -> int:
    folder = find_cell(_state_dir(args), args.cell)
    state = read_state(folder)
    timeout_s = sum(s.stop_timeout_s for s in state.services) + ROUTER_CLOSE_S
    try:
        pidfd = os.pidfd_open(state.launcher_pid)
    except ProcessLookupError:
        print(f"cell {state.cell} down (its launcher had already exited)")
        return EXIT_DONE
    try:
        signal.pidfd_send_signal(pidfd, signal.SIGTERM)
        if not _wait_gone(pidfd, timeout_s):
            signal.pidfd_send_signal(pidfd, signal.SIGKILL)
            _wait_gone(pidfd, KILLED_GONE_S)
            why = f"the launcher (pid {state.launcher_pid}) did not stop within {timeout_s:g} s"
            return fail("down", f"{why}: killed it (its services get SIGTERM)", EXIT_CANNOT_RUN)
    except ProcessLookupError:
        pass  # it ended between the two calls
    finally:
        os.close(pidfd)
    print(f"cell {state.cell} down")
    return EXIT_DONE


def span(seconds: float) -> str:
    """A duration as people read it: 42s, 3m07s, 2h05m."""
    s = max(int(seconds), 0)
    if s < 60:
        return f"{s}s"
    if s < 3600:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s // 3600}h{s % 3600 // 60:02d}m"


def ps_lines(state: RunState, now_unix_s: float) -> list[str]:
    """The `ps` table: the cell, then one row per service."""
    head = (
        f"cell {state.cell} {state.state} on {state.endpoint}, launcher pid "
        f"{state.launcher_pid}, up {span(now_unix_s - state.started_unix_s)}"
    )
    rows = [head, f"{'SERVICE':20s} {'STATE':11s} {'RESTARTS':>8s} {'UPTIME':>8s} {'PID':>8s}"]
    for s in state.services:
        running = s.state in ("starting", "up") and s.started_unix_s is not None
        uptime = span(now_unix_s - s.started_unix_s) if running and s.started_unix_s else "-"
        pid = str(s.pid) if s.pid is not None and running else "-"
        rows.append(f"{s.name:20s} {s.state:11s} {max(s.starts - 1, 0):8d} {uptime:>8s} {pid:>8s}")
    return rows


def _ps(args: argparse.Namespace) -> int:
    state = read_state(find_cell(_state_dir(args), args.cell))
    if args.json:
        print(state.model_dump_json(indent=1))
        return EXIT_DONE
    print("\n".join(ps_lines(state, time.time())))
    return EXIT_DONE


def _state_dir(args: argparse.Namespace) -> Path | None:
    return Path(args.state_dir) if args.state_dir else None


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add up, down and ps."""
    up = sub.add_parser("up", help="bring a cell up from a graph file (router + services)")
    up.add_argument(
        "-f", "--file", metavar="GRAPH", help="graph file (default the shipped sim.yaml)"
    )
    up.add_argument("-d", "--detach", action="store_true", help="run in the background")
    up.add_argument("--cell", type=cell_name, help="cell name (default the graph's)")
    up.add_argument("--port", type=int, help="router port on 127.0.0.1 (default the graph's)")
    up.add_argument("--only", help="comma-separated services to start (default: all)")
    up.add_argument("--scene", help="scene file for the simulated cell (default the graph's)")
    up.add_argument(
        "--secure", action="store_true", help="router with fresh passwords and access control"
    )
    add_view_option(up)
    state_dir_arg(up)
    up.add_argument("--ready-fd", type=int, help=argparse.SUPPRESS)
    up.set_defaults(func=_up)

    down = sub.add_parser("down", help="stop the cell brought up by `up`, in reverse order")
    down.add_argument("--cell", type=cell_name, help="which cell (default: the one up)")
    state_dir_arg(down)
    down.set_defaults(func=_down)

    ps = sub.add_parser("ps", help="the services of the cell: state, restarts, uptime, pid")
    ps.add_argument("--cell", type=cell_name, help="which cell (default: the one up)")
    ps.add_argument("--json", action="store_true", help="the run-state as JSON")
    state_dir_arg(ps)
    ps.set_defaults(func=_ps)
