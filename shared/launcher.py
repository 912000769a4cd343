"""`cableroute up`: the local bring-up of a cell, no Docker, no systemd needed.

Starts a Zenoh router inside this process (mode "router", listening on 127.0.0.1 only),
then every service of the table as its own process (a client of that router), in order.
With `external_router` it opens no router: the children connect to that endpoint (a router
run as its own process, `python -m services.router`, or on another host). With
`command_prefix` every child runs under that command (e.g. `ip netns exec HOST`, a test
host in a network namespace). Each child gets its own notify socket, exactly like
systemd's `Type=notify`: a service counts as up only once it sends READY=1. A crashed
child is restarted up to its limit within a window; past that the whole cell is stopped.
On SIGINT/SIGTERM the services stop in reverse order (SIGTERM, then SIGKILL after their
stop timeout). `RouterProcess` runs the router itself as a child process.
"""

from __future__ import annotations

import asyncio
import contextlib
import ctypes
import logging
import os
import signal
import socket
import sys
import tempfile
import time
from collections.abc import AsyncIterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import zenoh

from shared.runtime import EXIT_CONFIG, EXIT_FAILURE
from shared.service_table import ServiceSpec
from shared.zenoh_config import router_config

log = logging.getLogger("cableroute.launcher")

_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:  # runs in the child between fork and exec
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


@dataclass
class Child:
    """One supervised service process."""

    spec: ServiceSpec
    process: asyncio.subprocess.Process | None = None
    sock: socket.socket | None = None
    ready: asyncio.Event = field(default_factory=asyncio.Event)
    restarts: list[float] = field(default_factory=list)
    stopping: bool = False
    starts: int = 0


class LaunchError(RuntimeError):
    """A service did not come up, or crashed more often than its limit."""

    def __init__(self, reason: str, exit_code: int = EXIT_FAILURE) -> None:
        super().__init__(reason)
        self.exit_code = exit_code  # EXIT_CONFIG: a service refused its settings


class Launcher:
    """Supervises the router and the service processes of one cell."""

    def __init__(
        self,
        specs: Sequence[ServiceSpec],
        *,
        cell: str,
        port: int | None = None,
        extra_env: dict[str, str] | None = None,
        ready_timeout_s: float = 30.0,
        router_conf: zenoh.Config | None = None,
        child_env: Mapping[str, Mapping[str, str]] | None = None,
        external_router: str | None = None,
        command_prefix: Sequence[str] = (),
        log_dir: Path | None = None,
    ) -> None:
        if (port is None) == (external_router is None):
            raise ValueError("give either a port for the in-process router or external_router")
        if external_router is not None and router_conf is not None:
            raise ValueError(
                "router_conf configures the in-process router: not with external_router"
            )
        self.specs = tuple(specs)
        self.cell = cell
        self.port = port
        self.external_router = external_router
        self.endpoint = external_router or f"tcp/127.0.0.1:{port}"
        self.command_prefix = tuple(command_prefix)
        # Each service's output goes to log_dir/<service>.log (None: this process's own).
        self.log_dir = log_dir
        self.extra_env = dict(extra_env or {})
        self.ready_timeout_s = ready_timeout_s
        # A router configuration listening on self.endpoint (None: open, no auth), and
        # per-service environment (credentials); see `cableroute up --secure`.
        self.router_conf = router_conf
        self.child_env = {name: dict(env) for name, env in (child_env or {}).items()}
        self.children = {s.name: Child(s) for s in self.specs}
        self._router: zenoh.Session | None = None
        # Abstract notify sockets belong to a network namespace: a child run under a
        # command prefix (another namespace) gets a socket file in a private directory.
        self._notify_dir: tempfile.TemporaryDirectory[str] | None = None
        self._failed: str | None = None
        self.exit_code = 0  # of run(): EXIT_CONFIG when a service refused its settings
        self._wake = asyncio.Event()
        self.up = asyncio.Event()  # set once every service has sent READY=1

    def _env(self, child: Child) -> dict[str, str]:
        env = dict(os.environ)
        env.update(self.extra_env)
        env.update(self.child_env.get(child.spec.name, {}))
        env["CABLEROUTE_CELL"] = self.cell
        env["CABLEROUTE_ZENOH_CONNECT"] = f'["{self.endpoint}"]'
        env["NOTIFY_SOCKET"] = self._notify_address(child)
        env.pop("WATCHDOG_USEC", None)
        env.pop("WATCHDOG_PID", None)
        return env

    def _notify_address(self, child: Child) -> str:
        name = f"{child.spec.name}-{child.starts}"
        if not self.command_prefix:
            return f"@cableroute-{os.getpid()}-{name}"
        if self._notify_dir is None:
            self._notify_dir = tempfile.TemporaryDirectory(prefix="cableroute-notify-")
        return os.path.join(self._notify_dir.name, f"{name}.sock")

    def _listen(self, child: Child, address: str) -> None:
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM | socket.SOCK_CLOEXEC)
        sock.bind("\0" + address[1:] if address.startswith("@") else address)
        sock.setblocking(False)
        child.sock = sock
        loop = asyncio.get_running_loop()

        def readable() -> None:
            with contextlib.suppress(BlockingIOError):
                while True:
                    data = sock.recv(4096).decode(errors="replace")
                    if "READY=1" in data.split("\n"):
                        child.ready.set()

        loop.add_reader(sock.fileno(), readable)

    def _close_socket(self, child: Child) -> None:
        if child.sock is not None:
            asyncio.get_running_loop().remove_reader(child.sock.fileno())
            child.sock.close()
            child.sock = None

    async def _start(self, child: Child) -> None:
        child.ready.clear()
        env = self._env(child)
        self._close_socket(child)
        self._listen(child, env["NOTIFY_SOCKET"])
        child.starts += 1
        with contextlib.ExitStack() as files:
            out: int | IO[bytes] | None = None
            if self.log_dir is not None:
                self.log_dir.mkdir(parents=True, exist_ok=True)
                out = files.enter_context((self.log_dir / f"{child.spec.name}.log").open("ab"))
            child.process = await asyncio.create_subprocess_exec(
                *self.command_prefix,
                sys.executable,
                *child.spec.argv,
                env=env,
                stdout=out,
                stderr=out,
                preexec_fn=_die_with_parent,
            )
        log.info("started", extra={"service": child.spec.name, "pid": child.process.pid})
        ready = asyncio.create_task(child.ready.wait())
        exited = asyncio.create_task(child.process.wait())
        await asyncio.wait(
            {ready, exited}, timeout=self.ready_timeout_s, return_when=asyncio.FIRST_COMPLETED
        )
        ready.cancel()
        exited.cancel()
        if not child.ready.is_set():
            code = child.process.returncode
            if code is None:
                raise LaunchError(
                    f"{child.spec.name} sent no READY=1 within {self.ready_timeout_s} s"
                )
            raise LaunchError(_exited(child.spec.name, code) + " before it was ready", code)
        log.info("ready", extra={"service": child.spec.name, "pid": child.process.pid})

    async def _watch(self, child: Child) -> None:
        while True:
            process = child.process
            if process is None:
                return
            code = await process.wait()
            if child.stopping:
                return
            now = time.monotonic()
            child.restarts = [t for t in child.restarts if now - t < child.spec.restart_window_s]
            log.warning("exited", extra={"service": child.spec.name, "code": code})
            if code == EXIT_CONFIG:  # its settings will not change by a restart
                self._fail(_exited(child.spec.name, code), code)
                return
            if len(child.restarts) >= child.spec.restart_limit:
                self._fail(f"{child.spec.name} crashed {len(child.restarts) + 1} times")
                return
            child.restarts.append(now)
            if not await self._restart(child):
                return

    async def _restart(self, child: Child) -> bool:
        """Back off a little, then start `child` again; False if that was not possible."""
        await asyncio.sleep(0.2 * len(child.restarts))
        if child.stopping:  # the cell went down meanwhile: start nothing more
            return False
        try:
            await self._start(child)
        except LaunchError as exc:
            self._fail(str(exc), exc.exit_code)
            return False
        return True

    def _fail(self, reason: str, code: int = EXIT_FAILURE) -> None:
        log.error("giving up", extra={"reason": reason})
        if self._failed is None:
            self._failed = reason
            self.exit_code = EXIT_CONFIG if code == EXIT_CONFIG else EXIT_FAILURE
        self._wake.set()

    @property
    def failure(self) -> str | None:
        """Why the cell went down on its own (None: it did not, or was stopped)."""
        return self._failed

    async def _stop(self, child: Child) -> None:
        child.stopping = True
        process = child.process
        if process is not None and process.returncode is None:
            process.send_signal(signal.SIGTERM)
            try:
                await asyncio.wait_for(process.wait(), child.spec.stop_timeout_s)
            except TimeoutError:
                log.warning("did not stop: killing", extra={"service": child.spec.name})
                process.kill()
                await process.wait()
            log.info("stopped", extra={"service": child.spec.name, "code": process.returncode})
        self._close_socket(child)

    async def run(self, stop: asyncio.Event) -> int:
        """Bring the cell up, supervise it until `stop` is set, bring it down; exit code
        (0; EXIT_CONFIG when a service refused its settings; else 1 for a failure)."""
        if self.external_router is None:
            conf = (
                self.router_conf if self.router_conf is not None else router_config([self.endpoint])
            )
            self._router = await asyncio.to_thread(zenoh.open, conf)
            log.info("router up", extra={"endpoint": self.endpoint})
        else:
            log.info("external router", extra={"endpoint": self.endpoint})
        watchers: list[asyncio.Task[None]] = []
        code = 0
        try:
            for child in self.children.values():
                await self._start(child)
                watchers.append(asyncio.create_task(self._watch(child)))
            log.info("cell up", extra={"cell": self.cell, "services": len(self.children)})
            self.up.set()
            print(f"cell {self.cell} up on {self.endpoint}", flush=True)
            stop_task = asyncio.create_task(stop.wait())
            stop_task.add_done_callback(lambda _: self._wake.set())
            await self._wake.wait()
            stop_task.cancel()
            code = self.exit_code
        except LaunchError as exc:  # logged as "giving up"
            self._fail(str(exc), exc.exit_code)
            code = self.exit_code
        finally:
            for child in self.children.values():
                child.stopping = True  # no restarts from here on
            for task in watchers:  # not even one already backing off to restart
                task.cancel()
            for child in reversed(list(self.children.values())):
                await self._stop(child)
            if self._router is not None:
                self._router.close()  # type: ignore[no-untyped-call]
                self._router = None
                log.info("router down")
            if self._notify_dir is not None:
                self._notify_dir.cleanup()
                self._notify_dir = None
        return code


def _exited(name: str, code: int) -> str:
    what = " (bad configuration: see its log)" if code == EXIT_CONFIG else ""
    return f"{name} exited with code {code}{what}"


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


@contextlib.asynccontextmanager
async def running_cell(
    specs: Sequence[ServiceSpec],
    *,
    cell: str,
    extra_env: dict[str, str] | None = None,
    up_timeout_s: float = 180.0,
    external_router: str | None = None,
    command_prefix: Sequence[str] = (),
    child_env: Mapping[str, Mapping[str, str]] | None = None,
) -> AsyncIterator[Launcher]:
    """A cell up for the `async with` block, stopped cleanly after it.

    Its own router on a free port, or the children joined to `external_router`.
    """
    launcher = Launcher(
        specs,
        cell=cell,
        port=free_port() if external_router is None else None,
        extra_env=extra_env,
        child_env=child_env,
        external_router=external_router,
        command_prefix=command_prefix,
    )
    stop = asyncio.Event()
    task = asyncio.create_task(launcher.run(stop))
    up = asyncio.create_task(launcher.up.wait())
    await asyncio.wait({up, task}, timeout=up_timeout_s, return_when=asyncio.FIRST_COMPLETED)
    up.cancel()
    try:
        if not launcher.up.is_set():
            raise LaunchError(f"cell {cell} did not come up within {up_timeout_s} s")
        yield launcher
    finally:
        stop.set()
        code = await task
        if code != 0:
            log.warning("cell stopped with code %d", code)


async def launch(
    specs: Sequence[ServiceSpec],
    *,
    cell: str,
    port: int,
    extra_env: dict[str, str] | None = None,
    router_conf: zenoh.Config | None = None,
    child_env: Mapping[str, Mapping[str, str]] | None = None,
) -> int:
    """Run the launcher until SIGINT/SIGTERM."""
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    launcher = Launcher(
        specs,
        cell=cell,
        port=port,
        extra_env=extra_env,
        router_conf=router_conf,
        child_env=child_env,
    )
    return await launcher.run(stop)


ROUTER_READY_TIMEOUT_S = 30.0


def _router_env(**extra: str) -> dict[str, str]:
    """This environment without the cell's and systemd's variables, plus `extra`."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("CABLEROUTE_", "WATCHDOG_"))}
    env.pop("CREDENTIALS_DIRECTORY", None)
    env.pop("NOTIFY_SOCKET", None)
    env.update(extra)
    return env


class RouterProcess:
    """The router as a child process (`python -m services.router`): start, kill, stop.

    For fault tests and anything that runs the router apart from the services (then give
    the Launcher `external_router`). The router sends READY=1 on a notify socket once its
    session is open (listening), as under systemd; `start()` waits for it and returns when
    it came. The socket is a file, not an abstract socket, so a router run in another
    network namespace (under a prefix such as `ip netns exec HOST`) reaches it too.
    """

    def __init__(
        self,
        config: Path,
        work_dir: Path,
        *,
        listen: Sequence[str],
        connect: Sequence[str] = (),
        prefix: Sequence[str] = (),
        name: str = "router",
    ) -> None:
        self.config = config
        self.listen = tuple(listen)
        self.connect = tuple(connect)
        self.prefix = tuple(prefix)
        self._notify_path = work_dir / f"{name}.notify"
        self._log_path = work_dir / f"{name}.log"
        self.process: asyncio.subprocess.Process | None = None

    def _argv(self) -> list[str]:
        argv = [*self.prefix, sys.executable, "-m", "services.router"]
        argv += ["--config", str(self.config), "--log-format", "text"]
        for endpoint in self.listen:
            argv += ["--listen", endpoint]
        for endpoint in self.connect:
            argv += ["--connect", endpoint]
        return argv

    async def start(self) -> float:
        """Start the router; the `time.monotonic()` at which it said READY=1."""
        if self.process is not None and self.process.returncode is None:
            raise RuntimeError("the router is already running")
        self._notify_path.unlink(missing_ok=True)
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM | socket.SOCK_CLOEXEC)
        try:
            sock.bind(str(self._notify_path))
            sock.setblocking(False)
            with self._log_path.open("ab") as log:
                self.process = await asyncio.create_subprocess_exec(
                    *self._argv(),
                    env=_router_env(NOTIFY_SOCKET=str(self._notify_path)),
                    stdout=log,
                    stderr=log,
                )
            ready = asyncio.create_task(_router_ready(sock))
            exited = asyncio.create_task(self.process.wait())
            done, _ = await asyncio.wait(
                {ready, exited}, timeout=ROUTER_READY_TIMEOUT_S, return_when=asyncio.FIRST_COMPLETED
            )
            ready.cancel()
            exited.cancel()
            if ready not in done or ready.cancelled():
                raise RuntimeError(f"the router did not come up; see {self._log_path.name}")
            return ready.result()
        finally:
            sock.close()
            self._notify_path.unlink(missing_ok=True)

    async def kill(self) -> None:
        """SIGKILL: no goodbye to the clients, sockets closed by the kernel."""
        if self.process is not None and self.process.returncode is None:
            self.process.send_signal(signal.SIGKILL)
            await self.process.wait()

    async def stop(self, timeout_s: float = 10.0) -> None:
        """SIGTERM, then SIGKILL if it does not stop in time."""
        if self.process is None or self.process.returncode is not None:
            return
        self.process.send_signal(signal.SIGTERM)
        try:
            await asyncio.wait_for(self.process.wait(), timeout_s)
        except TimeoutError:
            await self.kill()

    def log_tail(self, lines: int = 20) -> str:
        """The end of the router's log (for failure messages)."""
        if not self._log_path.exists():
            return ""
        return "\n".join(self._log_path.read_text(errors="replace").splitlines()[-lines:])


async def _router_ready(sock: socket.socket) -> float:
    loop = asyncio.get_running_loop()
    while True:
        data = await loop.sock_recv(sock, 4096)
        if "READY=1" in data.decode(errors="replace").split("\n"):
            return time.monotonic()
