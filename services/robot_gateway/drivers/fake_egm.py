"""The fake OmniCore's EGM peer: a UDP thread that, while RAPID runs, sends `EgmRobot`
packets to the driver's address every `period_s` (deadline-paced) and reads the
`EgmSensor` targets that come back.

Each cycle the `Arm` gets the newest target that arrived in it, if any, and the cycle's
real duration dt (at most 0.1 s); the packet carries the arm's measured pose and the
latest target as the planned pose (mm, unit quaternion).
"""

from __future__ import annotations

import socket
import threading
import time

import numpy as np
from abb_robot_client._egm_protobuf import egm_pb2  # type: ignore[import-untyped]

from services.robot_gateway.drivers.fake_controller import FakeState
from services.robot_gateway.drivers.fake_mechanics import Arm
from shared.arrays import F64Array

MAX_CYCLE_S = 0.1  # the longest cycle the arm is advanced by, however long the thread stalled


class FakeEgm:
    """The EGM side of the fake: `arm` and `state` are read and changed under `lock`."""

    def __init__(
        self,
        target: tuple[str, int],
        period_s: float,
        arm: Arm,
        state: FakeState,
        lock: threading.Lock,
        host: str,
    ) -> None:
        self.target = target
        self.period_s = period_s
        self.arm = arm
        self.state = state
        self.lock = lock
        self.target_position_m, self.target_orientation_wxyz = arm.pose()
        self.packets_sent = 0
        self.targets_received = 0
        self.stream_dropped = False
        self._stop = threading.Event()
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind((host, 0))
        self._sock.setblocking(False)
        self._thread = threading.Thread(target=self._loop, name="fake-egm", daemon=True)
        self._seq = 0
        self._t0 = time.monotonic()

    def start(self) -> None:
        """Start the EGM thread (it sends only while RAPID runs)."""
        self._thread.start()

    def close(self) -> None:
        """Stop the thread and close the socket."""
        self._stop.set()
        self._thread.join(2.0)
        self._sock.close()

    @property
    def address(self) -> tuple[str, int]:
        """Where the packets come from."""
        host, port = self._sock.getsockname()
        return str(host), int(port)

    def _packet(self, position_m: F64Array, orientation_wxyz: F64Array) -> bytes:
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
                buf, _ = self._sock.recvfrom(65536)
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

    def _loop(self) -> None:
        deadline = time.monotonic()
        last_tick = deadline
        while not self._stop.is_set():
            deadline += self.period_s
            now = time.monotonic()
            dt = min(now - last_tick, MAX_CYCLE_S)  # the robot moves in real time
            last_tick = now
            with self.lock:
                if self._read_targets():
                    self.arm.servo(self.target_position_m, self.target_orientation_wxyz)
                self.arm.advance(dt)
                running = self.state.rapid_running
                packet = (
                    self._packet(*self.arm.pose()) if running and not self.stream_dropped else None
                )
            if packet is not None:
                try:
                    self._sock.sendto(packet, self.target)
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
