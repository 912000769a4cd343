"""The fake OmniCore's RWS 2.0 server over plain HTTP on loopback.

Each request is checked as the controller checks it (Basic authentication, the v=2.0
Accept header, the form Content-Type of a POST), then answered by an injected failure if
one matches its path, else by `FakeController.route`. Every reply sets the session cookie.
"""

from __future__ import annotations

import base64
import json
import secrets
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any
from urllib.parse import parse_qs, unquote, urlsplit

from services.robot_gateway.drivers.fake_controller import FakeController


class FakeRws:
    """An HTTP server on (`host`, `port`; 0 picks a free port) for `controller`, whose state
    it reads and changes under `lock`."""

    def __init__(
        self,
        controller: FakeController,
        lock: threading.Lock,
        username: str,
        password: str,
        host: str,
        port: int,
    ) -> None:
        self.controller = controller
        self._lock = lock
        self._creds = base64.b64encode(f"{username}:{password}".encode()).decode()
        self._cookie = secrets.token_hex(8)
        self._http = ThreadingHTTPServer((host, port), self._handler_class())
        self._http.daemon_threads = True
        self._thread = threading.Thread(
            target=self._http.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True
        )

    def start(self) -> None:
        """Serve requests on a thread of its own."""
        self._thread.start()

    def close(self) -> None:
        """Stop serving and close the socket."""
        self._http.shutdown()
        self._http.server_close()
        self._thread.join(2.0)

    @property
    def url(self) -> str:
        """Base URL of the endpoint (plain HTTP)."""
        host, port = self._http.server_address[:2]
        return f"http://{host!s}:{port}"

    def _handler_class(self) -> type[BaseHTTPRequestHandler]:
        fake = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"
            # Headers and body go out as two writes: with Nagle's algorithm the body waits
            # for the client's delayed ACK of the headers, 40 ms a request on Linux.
            disable_nagle_algorithm = True

            def log_message(self, format: str, *args: Any) -> None:
                """Quiet: the tests read `state.requests` instead."""

            def do_GET(self) -> None:
                """Dispatch a GET."""
                fake._serve(self, "GET")

            def do_POST(self) -> None:
                """Dispatch a POST."""
                fake._serve(self, "POST")

        return Handler

    def _reply(
        self,
        h: BaseHTTPRequestHandler,
        status: int,
        body: dict[str, Any] | None = None,
        headers: dict[str, str] | None = None,
    ) -> None:
        data = json.dumps(body).encode() if body is not None else b""
        h.send_response(status)
        h.send_header("Content-Type", "application/hal+json;v=2.0")
        h.send_header("Content-Length", str(len(data)))
        h.send_header("Set-Cookie", f"ABBCX={self._cookie}; Path=/")
        for key, value in (headers or {}).items():
            h.send_header(key, value)
        h.end_headers()
        h.wfile.write(data)

    def _error(self, h: BaseHTTPRequestHandler, status: int, msg: str, code: int = -1) -> None:
        self._reply(h, status, {"status": {"code": code, "msg": msg}})

    def _serve(self, h: BaseHTTPRequestHandler, method: str) -> None:
        url = urlsplit(h.path)
        path = unquote(url.path)
        length = int(h.headers.get("Content-Length") or 0)
        form = {k: v[0] for k, v in parse_qs(h.rfile.read(length).decode()).items()}
        state = self.controller.state
        with self._lock:
            state.requests.append(f"{method} {path}")
            delay = state.delay_s
            failure = next((f for f in state.failures if path.startswith(f.prefix)), None)
            if failure is not None:
                failure.remaining -= 1
                if failure.remaining <= 0:
                    state.failures.remove(failure)
        if delay > 0:
            time.sleep(delay)  # a slow controller (this is a handler thread, not async code)
        if h.headers.get("Authorization") != f"Basic {self._creds}":
            self._reply(
                h,
                401,
                {"status": {"code": -1, "msg": "unauthorized"}},
                {"WWW-Authenticate": 'Basic realm="validusers@robapi.abb"'},
            )
            return
        if "v=2.0" not in (h.headers.get("Accept") or ""):
            self._error(h, 406, "Server cannot generate response for given accept header")
            return
        if (
            method == "POST"
            and h.headers.get("Content-Type") != "application/x-www-form-urlencoded;v=2.0"
        ):
            self._error(h, 415, "unsupported media type")
            return
        if failure is not None:
            self._error(h, failure.status, failure.msg)
            return
        with self._lock:
            status, body = self.controller.route(method, path, form)
        if status >= 400:
            message = str(body.get("msg", "")) if body else ""
            self._error(h, status, message, int(body.get("code", -1)) if body else -1)
        else:
            self._reply(h, status, body if status != 204 else None)
