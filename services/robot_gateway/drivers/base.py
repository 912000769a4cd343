"""The robot driver interface: what the robot gateway needs from a robot and its gripper.

The gateway's own logic (validation, limits, deadman, state, staleness) is the same for
every driver; a driver only moves the hardware (or the simulated cell) and reports what it
measures. All positions in metres in the world frame, quaternions (w, x, y, z).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from shared.arrays import F64Array
from shared.messages.codes import GripperPart, SolidKind


@dataclass(frozen=True)
class Contact:
    """The gripper touching something it must not (reported by the device or simulation)."""

    body: GripperPart  # pad0, pad1, finger0, finger1 or a block of the cell's gripper
    solid: SolidKind
    solid_index: int  # 0-based, in the scene's clips or obstacles
    position_m: F64Array  # (3,)
    depth_m: float
    force_n: float


@dataclass(frozen=True)
class RobotSample:
    """One measurement of the robot, as often as the device gives one (EGM: 250 Hz)."""

    stamp_ns: int  # when the device measured it (wall clock, ns)
    tcp_position_m: F64Array  # (3,)
    tcp_orientation_wxyz: F64Array  # (4,)
    gripper_opening_m: float
    moving: bool  # a path is being executed
    joints_rad: F64Array | None = None
    fault: str | None = None  # the device reports a fault; the gateway stops
    link_lost: bool = False  # the fault is the command link's timeout (the next command clears it)
    contacts: tuple[Contact, ...] = ()  # touches detected during this sample


@dataclass(frozen=True)
class PathCommand:
    """A path of TCP goal poses to follow with linear moves, at most at `speed_m_s`."""

    motion_id: int
    positions_m: F64Array  # (n, 3)
    orientations_wxyz: F64Array  # (n, 4)
    speed_m_s: float


class RobotDriver(Protocol):
    """A robot arm with a parallel gripper."""

    async def open(self) -> None:
        """Connect; raise DriverError if the device cannot be reached."""
        ...

    async def close(self) -> None:
        """Stop the robot and disconnect (called in `finally`)."""
        ...

    async def next_sample(self) -> RobotSample:
        """Wait for the next measurement; raise DriverError when the device is lost."""
        ...

    async def follow(self, path: PathCommand) -> None:
        """Start following `path` (returns at once; progress shows in the samples)."""
        ...

    async def halt(self) -> None:
        """Stop now, as fast as the device allows (no further motion until `follow`)."""
        ...

    async def set_gripper(self, opening_m: float, max_force_n: float) -> None:
        """Move the fingers to `opening_m` between the pads, with a force limit."""
        ...
