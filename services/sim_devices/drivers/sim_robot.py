"""The fake OmniCore's arm and gripper: the simulated cell's robot, over `sim/cmd` and `sim/robot`.

`SimArm` and `SimFingers` plug into `FakeOmniCore` as its `Arm` and `Fingers`, so they are
called from the fake's EGM and RWS threads. What they command goes through `send`, which
hands the `SimCommand` to the event loop (the bus is used from the loop's thread only);
what they measure is the newest `sim/robot` state, which the loop keeps in `LatestState`.

The arm forwards every EGM target as a one-pose "follow" (services/sim_devices/servo.py),
so while the driver streams the simulated robot gets a command every EGM cycle, and when
the driver stops answering nothing is forwarded: the simulated robot's link timeout then
halts it, as EGM's communication timeout would.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np

from services.sim_devices.servo import follow_speed_m_s
from shared.arrays import F64Array
from shared.messages import SimCommand, SimRobotState

Send = Callable[[SimCommand], None]


class LatestState:
    """The newest simulated robot state: set on the event loop, read by the fake's threads."""

    def __init__(self, first: SimRobotState) -> None:
        self._lock = threading.Lock()
        self._state = first

    def set(self, state: SimRobotState) -> None:
        """A new `sim/robot` sample."""
        with self._lock:
            self._state = state

    def get(self) -> SimRobotState:
        """The newest sample."""
        with self._lock:
            return self._state


class SimArm:
    """EGM targets → `sim/cmd` follows; the measured TCP pose ← `sim/robot`."""

    def __init__(
        self, latest: LatestState, send: Send, period_s: float, max_speed_m_s: float = 0.5
    ) -> None:
        self._latest = latest
        self._send = send
        self._period_s = period_s
        self._max_speed_m_s = max_speed_m_s
        self._previous_m = latest.get().tcp.position_m.copy()
        self.forwarded = 0

    def servo(self, position_m: F64Array, orientation_wxyz: F64Array) -> None:
        """Forward the cycle's target as a move that reaches it within the cycle."""
        measured_m = self._latest.get().tcp.position_m
        speed = follow_speed_m_s(
            position_m,
            self._previous_m,
            measured_m,
            self._period_s,
            max_speed_m_s=self._max_speed_m_s,
        )
        self._send(
            SimCommand(
                kind="follow",
                positions_m=np.asarray(position_m, dtype=np.float64).reshape(1, 3),
                orientations_wxyz=np.asarray(orientation_wxyz, dtype=np.float64).reshape(1, 4),
                speed_m_s=speed,
            )
        )
        self._previous_m = np.array(position_m, dtype=np.float64)
        self.forwarded += 1

    def advance(self, dt_s: float) -> None:
        """Nothing to integrate: the simulated cell moves in its own real time."""

    def pose(self) -> tuple[F64Array, F64Array]:
        """The simulated robot's measured TCP pose (m, wxyz)."""
        tcp = self._latest.get().tcp
        return tcp.position_m.copy(), tcp.orientation_wxyz.copy()


class SimFingers:
    """Gripper I/O → `sim/cmd` gripper commands; the feedback input ← `sim/robot`."""

    def __init__(self, latest: LatestState, send: Send) -> None:
        self._latest = latest
        self._send = send
        self.commanded = 0

    def command(self, opening_mm: float, force_n: float) -> None:
        """Move the simulated fingers (an opening of 0 closes on the cable with `force_n`)."""
        self._send(
            SimCommand(
                kind="gripper",
                opening_m=max(opening_mm, 0.0) / 1000.0,
                max_force_n=force_n if force_n > 0.0 else None,
            )
        )
        self.commanded += 1

    def opening_mm(self) -> float:
        """The simulated fingers' measured opening, mm."""
        return self._latest.get().gripper_opening_m * 1000.0
