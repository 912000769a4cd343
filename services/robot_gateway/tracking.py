"""Progress of the running motion and gripper command, sample by sample.

A motion is done when the robot has moved and stopped again, or when it stopped within
`AT_GOAL_M` of its last goal; it failed to start when it is neither after
`start_timeout_s`. A gripper command is done when the opening is within `tolerance_m` of
its target, blocked (the force limit holds it) once the opening has changed by less than
`STEADY_M` per sample for `settle_s`, and timed out after `timeout_s`. A motion's newest
keep-alive is the latest one naming it, in order and sent after its request was.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from services.robot_gateway.safety import distance_to_polyline_m
from shared.arrays import F64Array

AT_GOAL_M = 2e-3  # a stopped TCP this close to the last goal has arrived (m)
STEADY_M = 2e-5  # an opening change below this between two samples is standing still (m)


class MotionVerdict(Enum):
    """Where a motion stands after a sample."""

    RUNNING = "running"
    COMPLETED = "completed"
    NOT_STARTED = "not_started"


class GripperVerdict(Enum):
    """Where a gripper command stands after a sample."""

    RUNNING = "running"
    REACHED = "reached"
    BLOCKED = "blocked"
    TIMED_OUT = "timed_out"


@dataclass
class MotionTrack:
    """A running motion: its path, (n + 1, 3) m from the TCP start through every goal,
    its last goal (3,) m, when it started (monotonic s), the TCP's travel so far (m), and
    when its newest keep-alive came (monotonic s; its start until one has)."""

    motion_id: int
    polyline_m: F64Array
    final_m: F64Array
    started_s: float
    request_stamp_ns: int = 0  # when the request was sent (its sender's clock)
    seen_moving: bool = False
    travelled_m: float = 0.0
    last_m: F64Array | None = None
    alive_s: float = field(init=False)
    alive_seq: int = -1

    def __post_init__(self) -> None:
        self.alive_s = self.started_s

    def keep_alive(self, seq: int, stamp_ns: int, received_s: float) -> bool:
        """Take a keep-alive of this motion received at `received_s` (monotonic s), unless
        it is out of order (`seq` not above the newest taken) or stale (stamped before the
        request, on the same sender's clock); whether it was taken."""
        if seq <= self.alive_seq or stamp_ns < self.request_stamp_ns:
            return False
        self.alive_seq = seq
        self.alive_s = max(self.alive_s, received_s)
        return True

    def advance(self, position_m: F64Array) -> float:
        """Add the step to `position_m` (3,) m to the travel; its distance to the path (m)."""
        if self.last_m is not None:
            self.travelled_m += float(np.linalg.norm(position_m - self.last_m))
        self.last_m = position_m
        return distance_to_polyline_m(self.polyline_m, position_m)

    def settle(
        self, moving: bool, position_m: F64Array, now_s: float, start_timeout_s: float
    ) -> MotionVerdict:
        """Whether the motion has ended, given the robot's `moving` flag and TCP (3,) m."""
        if moving:
            self.seen_moving = True
            return MotionVerdict.RUNNING
        at_goal = float(np.linalg.norm(position_m - self.final_m)) < AT_GOAL_M
        if self.seen_moving or at_goal:
            return MotionVerdict.COMPLETED
        if now_s - self.started_s > start_timeout_s:
            return MotionVerdict.NOT_STARTED
        return MotionVerdict.RUNNING


@dataclass
class GripperTrack:
    """A running gripper command: its target opening (m) and when it started (monotonic s)."""

    command_id: int
    target_m: float
    started_s: float
    last_opening_m: float | None = None
    steady_since_s: float | None = None

    def step(
        self,
        opening_m: float,
        now_s: float,
        tolerance_m: float,
        settle_s: float,
        timeout_s: float,
    ) -> GripperVerdict:
        """Where the command stands once the fingers measure `opening_m` (m) at `now_s`."""
        if abs(opening_m - self.target_m) <= tolerance_m:
            return GripperVerdict.REACHED
        if self.last_opening_m is not None and abs(opening_m - self.last_opening_m) < STEADY_M:
            self.steady_since_s = self.steady_since_s if self.steady_since_s is not None else now_s
        else:
            self.steady_since_s = None
        self.last_opening_m = opening_m
        settled = self.steady_since_s is not None and now_s - self.steady_since_s >= settle_s
        if settled and now_s - self.started_s >= settle_s:
            return GripperVerdict.BLOCKED
        if now_s - self.started_s > timeout_s:
            return GripperVerdict.TIMED_OUT
        return GripperVerdict.RUNNING
