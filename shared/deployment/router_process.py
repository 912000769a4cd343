"""The cell's Zenoh router as a child process (`python -m services.router`): start, kill, stop.

For fault tests and anything that runs the router apart from the services (then give the
Launcher `external_router`). The router sends READY=1 on a notify socket once its session
is open (listening), as under systemd; `start()` waits for it. The socket is a file, not an
abstract socket, so a router run in another network namespace (under a prefix such as
`ip netns exec HOST`) reaches it too.
"""

from __future__ import annotations

import asyncio
import os
import signal
import socket
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

ROUTER_READY_TIMEOUT_S = 30.0


def _router_env(**extra: str) -> dict[str, str]:
    """This environment without the cell's and systemd's variables, plus `extra`."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("CABLEROUTE_", "WATCHDOG_"))}
    env.pop("CREDENTIALS_DIRECTORY", None)
    env.pop("NOTIFY_SOCKET", None)
    env.update(extra)
    return env


class RouterProcess:
    """The router as a child process, its notify socket and log in `work_dir`."""

    def __init__(
        self,
        config: Path,
        work_dir: Path,
        *,
        listen: Sequence[str],
        connect: Sequence[str] = (),
        prefix: Sequence[str] = (),
        name: str = "router",
        environment: Mapping[str, str] | None = None,
    ) -> None:
        self.config = config
        self.listen = tuple(listen)
        self.connect = tuple(connect)
        self.prefix = tuple(prefix)
        self.environment = dict(environment or {})  # e.g. the login to the linked router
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
                    env=_router_env(**self.environment, NOTIFY_SOCKET=str(self._notify_path)),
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
