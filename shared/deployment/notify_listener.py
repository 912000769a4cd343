"""The launcher's end of sd_notify: one datagram socket per child start, READY=1 sets an event.

Like systemd's `Type=notify`: the child finds the address in $NOTIFY_SOCKET (a leading
'@' is an abstract socket, which belongs to a network namespace; a child run under a
command prefix in another namespace gets a socket file in a private directory instead).
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import os
import socket
import tempfile

_LAUNCHERS = itertools.count()
"""Numbers the launchers of this process: two cells side by side (a suite's workers) must
not share an abstract address, as their children have the same names."""


class NotifyAddresses:
    """Fresh notify addresses: abstract sockets, or files in a private directory."""

    def __init__(self, use_files: bool) -> None:
        self._use_files = use_files
        self._dir: tempfile.TemporaryDirectory[str] | None = None
        self._prefix = f"cableroute-{os.getpid()}-{next(_LAUNCHERS)}"  # one per launcher

    def address(self, name: str) -> str:
        """The address for `name` (unique per child start)."""
        if not self._use_files:
            return f"@{self._prefix}-{name}"
        if self._dir is None:
            self._dir = tempfile.TemporaryDirectory(prefix="cableroute-notify-")
        return os.path.join(self._dir.name, f"{name}.sock")

    def cleanup(self) -> None:
        """Remove the directory of socket files, if one was made."""
        if self._dir is not None:
            self._dir.cleanup()
            self._dir = None


class NotifyListener:
    """A bound notify socket read on the running loop; `ready` is set on READY=1."""

    def __init__(self, address: str) -> None:
        self.ready = asyncio.Event()
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM | socket.SOCK_CLOEXEC)
        sock.bind("\0" + address[1:] if address.startswith("@") else address)
        sock.setblocking(False)
        self._sock: socket.socket | None = sock
        asyncio.get_running_loop().add_reader(sock.fileno(), self._readable)

    def _readable(self) -> None:
        if self._sock is None:
            return
        with contextlib.suppress(BlockingIOError):
            while True:
                data = self._sock.recv(4096).decode(errors="replace")
                if "READY=1" in data.split("\n"):
                    self.ready.set()

    def close(self) -> None:
        """Stop listening and close the socket (idempotent)."""
        if self._sock is not None:
            asyncio.get_running_loop().remove_reader(self._sock.fileno())
            self._sock.close()
            self._sock = None
