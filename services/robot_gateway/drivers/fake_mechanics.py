"""What moves behind the fake OmniCore: its arm (driven by EGM targets) and its gripper
(driven by I/O signals), as protocols and their default implementations.

`LagArm` moves the measured TCP towards the latest target with a first-order lag (time
constant `lag_s`): p ← p + (1 − e^(−dt/τ)) (target − p), orientation by slerp with the
same fraction. `InstantFingers` reach the commanded opening at once.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from shared import rotations
from shared.arrays import F64Array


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
