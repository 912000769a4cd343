"""`cableroute up`: the local bring-up of a cell, no Docker, no systemd needed.

Starts a Zenoh router inside this process (mode "router", listening on 127.0.0.1 only),
then every service of a graph as its own process (a client of that router), in order.
With `external_router` it opens no router: the children connect to that endpoint (a router
run as its own process, `python -m services.router`, or on another host). With
`command_prefix` every child runs under that command (e.g. `ip netns exec HOST`, a test
host in a network namespace). Each child gets its own notify socket, exactly like
systemd's `Type=notify`: a service counts as up only once it sends READY=1. A crashed
child is restarted up to its limit within a window; past that the whole cell is stopped.
On SIGINT/SIGTERM the services stop in reverse order (SIGTERM, then SIGKILL after their
stop timeout); each runs in a process group of its own, so a terminal's Ctrl-C reaches the
launcher only, and dies with it (PR_SET_PDEATHSIG). Every change of a child's state
(starting, up, restarting, exited, stopping, stopped) calls `on_change`, which `cableroute
up` uses to keep its run-state.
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
import time
from collections.abc import AsyncIterator, Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import zenoh

from shared.deployment.notify_listener import NotifyAddresses, NotifyListener
from shared.deployment.service_table import ServiceSpec
from shared.runtime import EXIT_CONFIG, EXIT_FAILURE
from shared.zenoh_config import router_config

log = logging.getLogger("cableroute.launcher")

_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:  # runs in the child between fork and exec
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


@dataclass
class Child:
    """One supervised service process: its state (waiting, starting, up, restarting, exited,
    stopping, stopped), how often it was started and when (wall clock, s)."""

    spec: ServiceSpec
    process: asyncio.subprocess.Process | None = None
    listener: NotifyListener | None = None
    restarts: list[float] = field(default_factory=list)
    stopping: bool = False
    starts: int = 0
    state: str = "waiting"
    started_unix_s: float | None = None
    exit_code: int | None = None

    @property
    def ready(self) -> bool:
        """Whether the current process sent READY=1."""
        return self.listener is not None and self.listener.ready.is_set()

    @property
    def pid(self) -> int | None:
        """The current process's pid (None before the first start)."""
        return None if self.process is None else self.process.pid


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
        on_change: Callable[[], None] | None = None,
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
        self._notify = NotifyAddresses(use_files=bool(self.command_prefix))
        self.on_change = on_change
        self.state = "starting"  # up, stopping, down
        self._failed: str | None = None
        self.exit_code = 0  # of run(): EXIT_CONFIG when a service refused its settings
        self._wake = asyncio.Event()
        self.up = asyncio.Event()  # set once every service has sent READY=1

    def _env(self, child: Child) -> dict[str, str]:
        env = dict(os.environ)
        env.update(self.extra_env)
        env.update(child.spec.environment)
        env.update(self.child_env.get(child.spec.name, {}))
        env["CABLEROUTE_CELL"] = self.cell
        env["CABLEROUTE_ZENOH_CONNECT"] = f'["{self.endpoint}"]'
        env["NOTIFY_SOCKET"] = self._notify.address(f"{child.spec.name}-{child.starts}")
        env.pop("WATCHDOG_USEC", None)
        env.pop("WATCHDOG_PID", None)
        return env

    def _changed(self, child: Child | None = None, state: str | None = None) -> None:
        if child is not None and state is not None:
            child.state = state
        if self.on_change is not None:
            self.on_change()

    def _close_socket(self, child: Child) -> None:
        if child.listener is not None:
            child.listener.close()
            child.listener = None

    async def _start(self, child: Child) -> None:
        env = self._env(child)
        self._close_socket(child)
        child.listener = NotifyListener(env["NOTIFY_SOCKET"])
        ready_event = child.listener.ready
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
                stdin=asyncio.subprocess.DEVNULL,
                stdout=out,
                stderr=out,
                preexec_fn=_die_with_parent,
                process_group=0,  # Ctrl-C reaches the launcher only: it stops them in order
            )
        child.started_unix_s = time.time()
        child.exit_code = None
        self._changed(child, "starting")
        log.info("started", extra={"service": child.spec.name, "pid": child.process.pid})
        ready = asyncio.create_task(ready_event.wait())
        exited = asyncio.create_task(child.process.wait())
        await asyncio.wait(
            {ready, exited}, timeout=self.ready_timeout_s, return_when=asyncio.FIRST_COMPLETED
        )
        ready.cancel()
        exited.cancel()
        if not ready_event.is_set():
            code = child.process.returncode
            if code is None:
                raise LaunchError(
                    f"{child.spec.name} sent no READY=1 within {self.ready_timeout_s} s"
                )
            raise LaunchError(_exited(child.spec.name, code) + " before it was ready", code)
        self._changed(child, "up")
        log.info("ready", extra={"service": child.spec.name, "pid": child.process.pid})

    async def _watch(self, child: Child) -> None:
        while True:
            process = child.process
            if process is None:
                return
            code = await process.wait()
            if child.stopping:
                return
            child.exit_code = code
            now = time.monotonic()
            policy = child.spec.restart
            child.restarts = [t for t in child.restarts if now - t < policy.window_s]
            log.warning("exited", extra={"service": child.spec.name, "code": code})
            if code == EXIT_CONFIG:  # its settings will not change by a restart
                self._changed(child, "exited")
                self._fail(_exited(child.spec.name, code), code)
                return
            if len(child.restarts) >= policy.limit:
                self._changed(child, "exited")
                self._fail(f"{child.spec.name} crashed {len(child.restarts) + 1} times")
                return
            child.restarts.append(now)
            self._changed(child, "restarting")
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
            self._changed(child, "stopping")
            process.send_signal(signal.SIGTERM)
            try:
                await asyncio.wait_for(process.wait(), child.spec.stop_timeout_s)
            except TimeoutError:
                log.warning("did not stop: killing", extra={"service": child.spec.name})
                process.kill()
                await process.wait()
            log.info("stopped", extra={"service": child.spec.name, "code": process.returncode})
            child.exit_code = process.returncode
            self._changed(child, "stopped")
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
            self.state = "up"
            self._changed()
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
            self.state = "stopping"
            self._changed()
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
            self._notify.cleanup()
            self.state = "down"
            self._changed()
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


async def launch(launcher: Launcher, on_up: Callable[[], None] | None = None) -> int:
    """Run `launcher` until SIGINT/SIGTERM or a failure; `on_up()` once the cell is up."""
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    task = asyncio.create_task(launcher.run(stop))
    up = asyncio.create_task(launcher.up.wait())
    await asyncio.wait({up, task}, return_when=asyncio.FIRST_COMPLETED)
    up.cancel()
    if launcher.up.is_set() and on_up is not None:
        on_up()
    return await task
