"""A fake OmniCore controller on 127.0.0.1: an EGM peer and the few RWS 2.0 resources we use.

EGM (`fake_egm.FakeEgm`): while RAPID "runs", `EgmRobot` packets go to the driver's address
at `rate_hz` (250 Hz like the controller) and the `EgmSensor` targets that come back drive
the `Arm` (`fake_mechanics`; by default `LagArm`, services/sim_devices plugs in the
simulated cell instead). Stopping RAPID ends the stream, as `EGMRunPose` ending would.

RWS 2.0 over plain HTTP (`fake_rws.FakeRws`; the client accepts http:// for exactly this)
answering from the controller's state (`fake_controller.FakeController`), with a gripper
that follows its command signals (`Fingers`, by default `InstantFingers`). Faults can be
injected: `fail_next`, `set_delay`, `drop_stream`, `set_controller_state`, `add_event`.
"""

from __future__ import annotations

import threading
from types import TracebackType

import numpy as np

from services.robot_gateway.drivers.fake_controller import Failure, FakeController, FakeState
from services.robot_gateway.drivers.fake_egm import FakeEgm
from services.robot_gateway.drivers.fake_mechanics import Arm, Fingers, InstantFingers, LagArm
from services.robot_gateway.drivers.fake_rws import FakeRws
from shared.arrays import F64Array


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
        self.controller = FakeController(self.state, self.fingers)
        self.egm = FakeEgm(egm_target, 1.0 / rate_hz, self.arm, self.state, self.lock, host)
        self.rws = FakeRws(self.controller, self.lock, username, password, host, rws_port)

    # -- life cycle ------------------------------------------------------------------------

    def start(self) -> FakeOmniCore:
        """Start serving RWS and (while RAPID runs) EGM."""
        self.egm.start()
        self.rws.start()
        return self

    def close(self) -> None:
        """Stop both threads and close the sockets."""
        self.egm.close()
        self.rws.close()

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
        return self.rws.url

    @property
    def egm_address(self) -> tuple[str, int]:
        """Where the fake's EGM packets come from."""
        return self.egm.address

    @property
    def packets_sent(self) -> int:
        """EGM packets sent so far."""
        return self.egm.packets_sent

    @property
    def targets_received(self) -> int:
        """EGM targets received so far."""
        return self.egm.targets_received

    def measured_pose(self) -> tuple[F64Array, F64Array]:
        """The fake robot's TCP pose now (m, wxyz)."""
        with self.lock:
            return self.arm.pose()

    # -- fault injection ---------------------------------------------------------------------

    def drop_stream(self, dropped: bool = True) -> None:
        """Stop (or resume) sending EGM packets without telling anyone, like a pulled cable."""
        self.egm.stream_dropped = dropped

    def fail_next(
        self, path_prefix: str, status: int, msg: str = "injected", times: int = 1
    ) -> None:
        """Answer the next `times` requests whose path starts with `path_prefix` with `status`."""
        with self.lock:
            self.state.failures.append(Failure(path_prefix, status, msg, times))

    def set_delay(self, delay_s: float) -> None:
        """Delay every RWS answer by `delay_s` (to provoke client timeouts)."""
        with self.lock:
            self.state.delay_s = delay_s

    def set_controller_state(self, ctrl_state: str) -> None:
        """motoron, motoroff, guardstop, emergencystop...; anything but motoron stops RAPID."""
        with self.lock:
            self.controller.set_ctrl_state(ctrl_state)

    def add_event(self, msgtype: int, code: int, title: str) -> None:
        """Append an event-log message (msgtype 3 = error)."""
        with self.lock:
            self.controller.add_event(msgtype, code, title)
