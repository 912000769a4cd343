"""A fake OmniCore controller on 127.0.0.1: an EGM peer and the few RWS 2.0 resources we use.

It is a test double and a demo device, shipped next to the driver it fakes (as dora ships
its nodes' doubles) because the integration tests, the benchmark and a bench demo all need
it, and tests are not an importable package.

EGM: while RAPID "runs", a thread sends `EgmRobot` packets to the driver's address at
`rate_hz` (250 Hz like the controller, deadline-paced) and reads the `EgmSensor` targets
that come back. What moves is pluggable (`Arm`): each cycle the arm gets the newest target
that arrived in it, if any, and the cycle's real duration, and gives the measured TCP pose
the next packet carries. By default (`LagArm`) the measured TCP moves towards the latest
target with a first-order lag (time constant `lag_s`): p ← p + (1 − e^(−dt/τ)) (target − p)
with dt the real time since the last packet, orientation by slerp with the same fraction;
services/sim_devices plugs in the simulated cell instead. Stopping RAPID ends the stream,
as `EGMRunPose` ending would.

RWS 2.0 over plain HTTP (the client accepts http:// for exactly this): Basic
authentication, the v=2.0 Accept and Content-Type checks, mastership, RAPID start / stop /
resetpp, controller state, the event log, I/O signals (with a gripper that follows its
command signals: `Fingers`, by default `InstantFingers`, which reach the commanded opening
at once) and RAPID data writes. Faults can be injected: `fail_next`, `delay_s`,
`drop_stream`, `set_controller_state`, `add_event`.
"""

from __future__ import annotations

import base64
import json
import math
import secrets
import socket
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from types import TracebackType
from typing import Any, Protocol
from urllib.parse import parse_qs, unquote, urlsplit

import numpy as np
from abb_robot_client._egm_protobuf import egm_pb2  # type: ignore[import-untyped]

from shared import rotations
from shared.arrays import F64Array

GRIPPER_SIGNALS = ("AO_GripOpening_mm", "AO_GripForce_N", "DO_GripGo", "AI_GripOpening_mm")
REQUESTS_KEPT = 10_000  # `FakeState.requests` keeps only the newest (a demo runs for hours)


@dataclass
class _Event:
    seqnum: int
    msgtype: int
    code: int
    title: str
    tstamp: str


@dataclass
class _Failure:
    prefix: str
    status: int
    msg: str
    remaining: int


@dataclass
class FakeState:
    """Everything the fake controller knows (guarded by `FakeOmniCore.lock`)."""

    ctrl_state: str = "motoron"
    opmode: str = "AUTO"
    rapid_running: bool = False
    edit_master: bool = False
    pp_reset: bool = False
    signals: dict[str, float] = field(default_factory=dict)
    rapid_data: dict[str, str] = field(default_factory=dict)
    events: list[_Event] = field(default_factory=list)
    failures: list[_Failure] = field(default_factory=list)
    delay_s: float = 0.0
    requests: deque[str] = field(default_factory=lambda: deque(maxlen=REQUESTS_KEPT))


class Arm(Protocol):
    """The arm behind the fake controller, called from its EGM thread (under its lock)."""

    def servo(self, position_m: F64Array, orientation_wxyz: F64Array) -> None:
        """The newest EGM target of this cycle (m, wxyz); not called in a cycle without one."""
        ...

    def advance(self, dt_s: float) -> None:
        """One EGM cycle of `dt_s` (real time, at most 0.1 s) has passed."""
        ...

    def pose(self) -> tuple[F64Array, F64Array]:
        """The measured TCP pose now (m, wxyz)."""
        ...


class LagArm:
    """The default arm: the measured TCP follows the latest target with a first-order lag."""

    def __init__(self, position_m: F64Array, orientation_wxyz: F64Array, lag_s: float) -> None:
        self.position_m = np.array(position_m, dtype=np.float64)
        self.orientation_wxyz = np.array(orientation_wxyz, dtype=np.float64)
        self.lag_s = lag_s
        self._target_m = self.position_m.copy()
        self._target_q = self.orientation_wxyz.copy()

    def servo(self, position_m: F64Array, orientation_wxyz: F64Array) -> None:
        """Remember the target."""
        self._target_m, self._target_q = position_m, orientation_wxyz

    def advance(self, dt_s: float) -> None:
        """p ← p + (1 − e^(−dt/τ)) (target − p), orientation by slerp with that fraction."""
        frac = 1.0 if self.lag_s <= 0 else 1.0 - math.exp(-dt_s / self.lag_s)
        self.position_m = self.position_m + frac * (self._target_m - self.position_m)
        self.orientation_wxyz = rotations.slerp_pair(self.orientation_wxyz, self._target_q, frac)

    def pose(self) -> tuple[F64Array, F64Array]:
        """The lagged pose."""
        return self.position_m.copy(), self.orientation_wxyz.copy()


class Fingers(Protocol):
    """The gripper behind the controller's I/O, called from the RWS threads (under its lock)."""

    def command(self, opening_mm: float, force_n: float) -> None:
        """A rising edge on the execute signal: move to `opening_mm` with at most `force_n`."""
        ...

    def opening_mm(self) -> float:
        """The measured opening, mm (what the feedback input reads)."""
        ...


class InstantFingers:
    """The default gripper: the feedback reads the commanded opening at once."""

    def __init__(self, opening_mm: float = 20.0) -> None:
        self._opening_mm = opening_mm

    def command(self, opening_mm: float, force_n: float) -> None:
        """Be there."""
        self._opening_mm = opening_mm

    def opening_mm(self) -> float:
        """The last commanded opening."""
        return self._opening_mm


class FakeOmniCore:
    """The fake controller; `async with` is not needed, it is a plain context manager.

    `arm` and `fingers` replace the built-in lagged arm (`lag_s`, `start_*`) and the instant
    gripper; `rws_port` 0 picks a free port.
    """

    def __init__(
        self,
        egm_target: tuple[str, int],
        *,
        rate_hz: float = 250.0,
        lag_s: float = 0.015,
        start_position_m: F64Array | None = None,
        start_orientation_wxyz: F64Array | None = None,
        username: str = "cableroute",
        password: str = "test-only",
        host: str = "127.0.0.1",
        rws_port: int = 0,
        arm: Arm | None = None,
        fingers: Fingers | None = None,
    ) -> None:
        self.egm_target = egm_target
        self.period_s = 1.0 / rate_hz
        self.lock = threading.Lock()
        self.state = FakeState(
            signals={
                "AO_GripOpening_mm": 20.0,
                "AO_GripForce_N": 5.0,
                "DO_GripGo": 0.0,
                "AI_GripOpening_mm": 20.0,
            }
        )
        self.arm: Arm = arm or LagArm(
            np.array([0.4, 0.0, 0.3]) if start_position_m is None else np.array(start_position_m),
            np.array([0.0, 1.0, 0.0, 0.0])
            if start_orientation_wxyz is None
            else np.array(start_orientation_wxyz),
            lag_s,
        )
        self.fingers: Fingers = fingers or InstantFingers(self.state.signals["AI_GripOpening_mm"])
        self.target_position_m, self.target_orientation_wxyz = self.arm.pose()
        self.packets_sent = 0
        self.targets_received = 0
        self.stream_dropped = False
        self._creds = base64.b64encode(f"{username}:{password}".encode()).decode()
        self._cookie = secrets.token_hex(8)
        self._host = host
        self._stop = threading.Event()
        self._egm_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._egm_sock.bind((host, 0))
        self._egm_sock.setblocking(False)
        self._egm_thread = threading.Thread(target=self._egm_loop, name="fake-egm", daemon=True)
        self._http = ThreadingHTTPServer((host, rws_port), self._handler_class())
        self._http.daemon_threads = True
        self._http_thread = threading.Thread(
            target=self._http.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True
        )
        self._seq = 0
        self._t0 = time.monotonic()

    # -- life cycle ------------------------------------------------------------------------

    def start(self) -> FakeOmniCore:
        """Start serving RWS and (while RAPID runs) EGM."""
        self._egm_thread.start()
        self._http_thread.start()
        return self

    def close(self) -> None:
        """Stop both threads and close the sockets."""
        self._stop.set()
        self._http.shutdown()
        self._http.server_close()
        self._http_thread.join(2.0)
        self._egm_thread.join(2.0)
        self._egm_sock.close()

    def __enter__(self) -> FakeOmniCore:
        return self.start()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    @property
    def rws_url(self) -> str:
        """Base URL of the RWS endpoint (plain HTTP on loopback)."""
        host, port = self._http.server_address[:2]
        return f"http://{host!s}:{port}"

    @property
    def egm_address(self) -> tuple[str, int]:
        """Where the fake's EGM packets come from."""
        host, port = self._egm_sock.getsockname()
        return str(host), int(port)

    # -- fault injection ---------------------------------------------------------------------

    def drop_stream(self, dropped: bool = True) -> None:
        """Stop (or resume) sending EGM packets without telling anyone, like a pulled cable."""
        self.stream_dropped = dropped

    def fail_next(
        self, path_prefix: str, status: int, msg: str = "injected", times: int = 1
    ) -> None:
        """Answer the next `times` requests whose path starts with `path_prefix` with `status`."""
        with self.lock:
            self.state.failures.append(_Failure(path_prefix, status, msg, times))

    def set_delay(self, delay_s: float) -> None:
        """Delay every RWS answer by `delay_s` (to provoke client timeouts)."""
        with self.lock:
            self.state.delay_s = delay_s

    def set_controller_state(self, ctrl_state: str) -> None:
        """motoron, motoroff, guardstop, emergencystop...; anything but motoron stops RAPID."""
        with self.lock:
            self.state.ctrl_state = ctrl_state
            if ctrl_state != "motoron" and self.state.rapid_running:
                self.state.rapid_running = False
                self._add_event_locked(3, 20205, f"Motion stopped: {ctrl_state}")

    def add_event(self, msgtype: int, code: int, title: str) -> None:
        """Append an event-log message (msgtype 3 = error)."""
        with self.lock:
            self._add_event_locked(msgtype, code, title)

    def _add_event_locked(self, msgtype: int, code: int, title: str) -> None:
        seq = (self.state.events[-1].seqnum + 1) if self.state.events else 1
        stamp = time.strftime("%Y-%m-%d T %H:%M:%S", time.gmtime())
        self.state.events.append(_Event(seq, msgtype, code, title, stamp))

    def measured_pose(self) -> tuple[F64Array, F64Array]:
        """The fake robot's TCP pose now (m, wxyz)."""
        with self.lock:
            return self.arm.pose()

    # -- EGM -------------------------------------------------------------------------------

    def _egm_packet(self, position_m: F64Array, orientation_wxyz: F64Array) -> bytes:
        msg = egm_pb2.EgmRobot()
        self._seq += 1
        msg.header.seqno = self._seq
        msg.header.tm = int((time.monotonic() - self._t0) * 1000) & 0xFFFFFFFF
        msg.header.mtype = egm_pb2.EgmHeader.MessageType.Value("MSGTYPE_DATA")
        for pose, pos, quat in (
            (msg.feedBack.cartesian, position_m, orientation_wxyz),
            (msg.planned.cartesian, self.target_position_m, self.target_orientation_wxyz),
        ):
            pose.pos.x, pose.pos.y, pose.pos.z = (float(v) * 1000.0 for v in pos)
            pose.orient.u0, pose.orient.u1, pose.orient.u2, pose.orient.u3 = (
                float(v) for v in quat
            )
        msg.feedBack.joints.joints.extend([0.0] * 6)
        msg.motorState.state = (
            egm_pb2.EgmMotorState.MOTORS_ON
            if self.state.ctrl_state == "motoron"
            else egm_pb2.EgmMotorState.MOTORS_OFF
        )
        msg.rapidExecState.state = egm_pb2.EgmRapidCtrlExecState.RAPID_RUNNING
        msg.mciState.state = egm_pb2.EgmMCIState.MCI_RUNNING
        data: bytes = msg.SerializeToString()
        return data

    def _read_targets(self) -> bool:
        """Take every target that came in; True if there was one."""
        got = False
        while True:
            try:
                buf, _ = self._egm_sock.recvfrom(65536)
            except (BlockingIOError, ConnectionRefusedError):
                return got
            sensor = egm_pb2.EgmSensor()
            sensor.ParseFromString(buf)
            if not sensor.planned.HasField("cartesian"):
                continue
            c = sensor.planned.cartesian
            self.target_position_m = np.array([c.pos.x, c.pos.y, c.pos.z]) / 1000.0
            q = np.array([c.orient.u0, c.orient.u1, c.orient.u2, c.orient.u3])
            self.target_orientation_wxyz = q / np.linalg.norm(q)
            self.targets_received += 1
            got = True

    def _egm_loop(self) -> None:
        deadline = time.monotonic()
        last_tick = deadline
        while not self._stop.is_set():
            deadline += self.period_s
            now = time.monotonic()
            dt = min(now - last_tick, 0.1)  # the robot moves in real time, even if we stall
            last_tick = now
            with self.lock:
                if self._read_targets():
                    self.arm.servo(self.target_position_m, self.target_orientation_wxyz)
                self.arm.advance(dt)
                running = self.state.rapid_running
                packet = (
                    self._egm_packet(*self.arm.pose())
                    if running and not self.stream_dropped
                    else None
                )
            if packet is not None:
                try:
                    self._egm_sock.sendto(packet, self.egm_target)
                    self.packets_sent += 1
                except OSError:
                    pass  # nobody listening yet: a real controller keeps sending too
            remaining = deadline - time.monotonic()
            if remaining > 0:
                self._stop.wait(remaining)
            elif remaining < -self.period_s:
                # Stalled (a loaded test machine): skip the missed cycles rather than send
                # them back to back, as a controller never bursts.
                deadline = time.monotonic()

    # -- RWS -------------------------------------------------------------------------------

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
        with self.lock:
            self.state.requests.append(f"{method} {path}")
            delay = self.state.delay_s
            failure = next((f for f in self.state.failures if path.startswith(f.prefix)), None)
            if failure is not None:
                failure.remaining -= 1
                if failure.remaining <= 0:
                    self.state.failures.remove(failure)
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
        with self.lock:
            result = self._route(method, path, form)
        status, body = result
        if status >= 400:
            message = str(body.get("msg", "")) if body else ""
            self._error(h, status, message, int(body.get("code", -1)) if body else -1)
        else:
            self._reply(h, status, body if status != 204 else None)

    def _route(  # noqa: PLR0911, PLR0912 (one branch per resource reads like the RWS table)
        self, method: str, path: str, form: dict[str, str]
    ) -> tuple[int, dict[str, Any] | None]:
        s = self.state
        if method == "GET":
            return self._route_get(path)
        if path in ("/rw/mastership/edit/request", "/rw/mastership/edit/release"):
            s.edit_master = path.endswith("request")
            return 204, None
        if path.startswith("/rw/mastership/"):
            return 403, {"code": -1073445874, "msg": "mastership held by RAPID (motion)"}
        if path == "/rw/rapid/execution/resetpp":
            if not s.edit_master:
                return 403, {"code": -1073442804, "msg": "edit mastership not held"}
            s.pp_reset = True
            return 204, None
        if path == "/rw/rapid/execution/start":
            if s.ctrl_state != "motoron":
                # Like OmniCore: the request is accepted, RAPID does not start, the log says why.
                self._add_event_locked(3, 20055, "Program must start in Motor On state")
                return 204, None
            s.rapid_running = True
            return 204, None
        if path == "/rw/rapid/execution/stop":
            s.rapid_running = False
            return 204, None
        if path.startswith("/rw/iosystem/signals/") and path.endswith("/set-value"):
            name = path[len("/rw/iosystem/signals/") : -len("/set-value")]
            if name not in s.signals:
                return 404, {"code": -1073445859, "msg": f"signal {name} not found"}
            try:
                value = float(form["lvalue"])
            except (KeyError, ValueError):
                return 400, {"code": -1073445865, "msg": "lvalue missing or not a number"}
            rising = name == "DO_GripGo" and value >= 1.0 and s.signals[name] < 1.0
            s.signals[name] = value
            if rising:
                self.fingers.command(s.signals["AO_GripOpening_mm"], s.signals["AO_GripForce_N"])
            return 204, None
        if path.startswith("/rw/rapid/symbol/RAPID/") and path.endswith("/data"):
            if not s.edit_master:
                return 403, {"code": -1073442804, "msg": "edit mastership not held"}
            if "value" not in form:
                return 400, {"code": -1073445865, "msg": "value missing"}
            s.rapid_data[path[len("/rw/rapid/symbol/RAPID/") : -len("/data")]] = form["value"]
            return 204, None
        return 404, {"code": -1073445883, "msg": f"resource not found: {path}"}

    def _route_get(self, path: str) -> tuple[int, dict[str, Any] | None]:  # noqa: PLR0911
        s = self.state
        if path == "/logout":
            return 204, None
        if path == "/rw/system":
            return 200, {
                "state": [
                    {"_type": "sys-system", "name": "fake-omnicore", "rwversion": "7.16.0+fake"}
                ]
            }
        if path == "/rw/panel/ctrl-state":
            return 200, {"state": [{"_type": "pnl-ctrlstate", "ctrlstate": s.ctrl_state}]}
        if path == "/rw/panel/opmode":
            return 200, {"state": [{"_type": "pnl-opmode", "opmode": s.opmode}]}
        if path == "/rw/rapid/execution":
            exec_state = "running" if s.rapid_running else "stopped"
            return 200, {
                "state": [
                    {"_type": "rap-execution", "ctrlexecstate": exec_state, "cycle": "forever"}
                ]
            }
        if path == "/rw/elog/0":
            items = [
                {
                    "_type": "elog-message-li",
                    "_title": f"/rw/elog/0/{e.seqnum}",
                    "msgtype": str(e.msgtype),
                    "code": str(e.code),
                    "title": e.title,
                    "tstamp": e.tstamp,
                }
                for e in reversed(s.events)
            ]
            return 200, {"_embedded": {"resources": items}}
        if path.startswith("/rw/iosystem/signals/"):
            name = path[len("/rw/iosystem/signals/") :]
            if name not in s.signals:
                return 404, {"code": -1073445859, "msg": f"signal {name} not found"}
            if name == "AI_GripOpening_mm":
                s.signals[name] = self.fingers.opening_mm()
            value = s.signals[name]
            lvalue = str(int(value)) if name.startswith("DO") else f"{value:g}"
            return 200, {
                "_embedded": {
                    "resources": [{"_type": "ios-signal-li", "name": name, "lvalue": lvalue}]
                }
            }
        return 404, {"code": -1073445883, "msg": f"resource not found: {path}"}
