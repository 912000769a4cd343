"""The fake OmniCore's controller state and the RWS 2.0 resources it answers.

`FakeController.route(method, path, form)` is the resource table: mastership, RAPID
start / stop / resetpp, controller state and operating mode, the event log, I/O signals
(a rising edge on `DO_GripGo` commands the `Fingers`) and RAPID data writes. It returns
(HTTP status, JSON body) and is called with the fake's lock held.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any

from services.robot_gateway.drivers.fake_mechanics import Fingers

REQUESTS_KEPT = 10_000  # `FakeState.requests` keeps only the newest (a demo runs for hours)

Reply = tuple[int, dict[str, Any] | None]


@dataclass
class Event:
    """One event-log message (msgtype 3 = error)."""

    seqnum: int
    msgtype: int
    code: int
    title: str
    tstamp: str


@dataclass
class Failure:
    """An injected failure: answer `remaining` requests under `prefix` with `status`."""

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
    events: list[Event] = field(default_factory=list)
    failures: list[Failure] = field(default_factory=list)
    delay_s: float = 0.0
    requests: deque[str] = field(default_factory=lambda: deque(maxlen=REQUESTS_KEPT))


class FakeController:
    """The controller's state and its RWS resources; every method runs under the lock."""

    def __init__(self, state: FakeState, fingers: Fingers) -> None:
        self.state = state
        self.fingers = fingers

    def add_event(self, msgtype: int, code: int, title: str) -> None:
        """Append an event-log message, numbered after the last one."""
        seq = (self.state.events[-1].seqnum + 1) if self.state.events else 1
        stamp = time.strftime("%Y-%m-%d T %H:%M:%S", time.gmtime())
        self.state.events.append(Event(seq, msgtype, code, title, stamp))

    def set_ctrl_state(self, ctrl_state: str) -> None:
        """motoron, motoroff, guardstop, emergencystop...; anything but motoron stops RAPID."""
        self.state.ctrl_state = ctrl_state
        if ctrl_state != "motoron" and self.state.rapid_running:
            self.state.rapid_running = False
            self.add_event(3, 20205, f"Motion stopped: {ctrl_state}")

    def route(  # noqa: PLR0911, PLR0912 (one branch per resource reads like the RWS table)
        self, method: str, path: str, form: dict[str, str]
    ) -> Reply:
        """Answer one request: (HTTP status, JSON body or None)."""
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
                self.add_event(3, 20055, "Program must start in Motor On state")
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

    def _route_get(self, path: str) -> Reply:  # noqa: PLR0911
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
