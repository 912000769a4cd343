"""The simulated cell's messages, on the `cableroute/<cell>/sim/...` key space only.

`SimCommand`/`SimRobotState`/`SimPadForces` link the gateways' sim drivers to the
`sim_cell` service (the stand-in for the robot controller and the pads' electronics).
`SimTruth` and `SimEvent` are ground truth the real world does not give: only sim drivers,
tests and pictures may read them. `SimFaults` and `SimDisturbance` are tests' hooks into the
simulated cell (docs/faults.md).
"""

from __future__ import annotations

from typing import Annotated, ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from shared.arrays import F64Array, NdArray, Points3
from shared.messages.base import Message, Pose, QuaternionPath
from shared.messages.codes import GRIPPER_PART_PATTERN, GripperPart, SolidKind

Vec3Array = Annotated[F64Array, NdArray("float64", shape=(3,))]
PadForces = Annotated[F64Array, NdArray("float64", shape=(2, 5, 4))]


class SimContact(BaseModel):
    """A gripper part touching a clip or an obstacle (index in the scene's clips or
    obstacles)."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    body: GripperPart = Field(pattern=GRIPPER_PART_PATTERN, max_length=32)
    solid: SolidKind
    solid_index: int = Field(ge=0)
    position_m: Vec3Array
    depth_m: float = Field(ge=0)
    force_n: float = Field(ge=0)


class SimCommand(Message):
    """A command from the robot gateway's sim driver to the simulated robot.

    Like EGM's communication timeout, the simulated robot halts with a fault when no
    command (a `keepalive` at least) arrives for its link timeout while it moves; the next
    command clears that fault.
    """

    kind: Literal["follow", "halt", "gripper", "keepalive"]
    motion_id: int = Field(0, ge=0)
    positions_m: Points3 | None = None
    orientations_wxyz: QuaternionPath | None = None
    speed_m_s: float | None = Field(None, gt=0)
    opening_m: float | None = Field(None, ge=0)
    max_force_n: float | None = Field(None, gt=0)


class SimRobotState(Message):
    """The simulated robot's measured state (250 Hz); `link_lost`: the fault is the command
    link's timeout, which the next command clears."""

    SCHEMA_VERSION: ClassVar[int] = 2

    sim_time_s: float = Field(ge=0)
    tcp: Pose
    gripper_opening_m: float = Field(ge=0)
    moving: bool
    motion_id: int = Field(0, ge=0)
    contacts: tuple[SimContact, ...] = ()
    fault: str | None = None
    link_lost: bool = False

    @model_validator(mode="after")
    def _link_fault(self) -> SimRobotState:
        if self.link_lost and self.fault is None:
            raise ValueError("link_lost: a lost link is a fault, and fault is None")
        return self


class SimPadForces(Message):
    """Per-taxel normal forces of both pads, averaged over the frame period (N)."""

    sim_time_s: float = Field(ge=0)
    forces_n: PadForces


class SimTruth(Message):
    """Ground truth: the hose centreline and which clips hold it."""

    sim_time_s: float = Field(ge=0)
    centreline_m: Points3
    captured: tuple[bool, ...]
    clip_forces_n: Points3 = Field(description="(N − 2, 3) pull on each intermediate clip")


class SimEvent(Message):
    """Something the physical cell would do: capture, release, collision; or a test's
    `SimDisturbance` applied (`disturbed`)."""

    sim_time_s: float = Field(ge=0)
    kind: Literal["captured", "left_clip", "collision", "disturbed"]
    clip: int | None = None
    detail: str = ""


class StreamFaults(BaseModel):
    """Faults injected on one of the simulated cell's output streams."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    drop: float = Field(0.0, ge=0, le=1, description="probability a message is lost")
    delay_s: float = Field(0.0, ge=0, le=5, description="fixed delay of every message")
    jitter_s: float = Field(0.0, ge=0, le=5, description="extra delay, uniform in [0, jitter]")
    duplicate: float = Field(0.0, ge=0, le=1, description="probability a message is sent twice")
    reorder: float = Field(0.0, ge=0, le=1, description="probability it swaps with the next")
    frozen: bool = Field(False, description="the device stops answering: nothing is sent")


class SimFaults(Message):
    """The faults the simulated cell injects from now on (replaces the previous set)."""

    robot: StreamFaults = StreamFaults()
    pads: StreamFaults = StreamFaults()
    robot_fault: str | None = Field(
        None, max_length=200, description="the simulated controller reports this fault"
    )


DISTURBANCE_LIMIT_M = 0.05
"""Largest push a `SimDisturbance` may ask for: a hose pushed out of the fingers, not moved
somewhere else."""


class SimDisturbance(Message):
    """A one-shot push of the hose between the simulated pads (tests only, never a real cell).

    `displace_cable_m` (3,) m in the TCP frame {E}: x along the cable, y the fingers'
    closing axis, z the approach axis (up, from the fingertips to the wrist). Or
    `out_of_fingers`: the simulated cell's push down past the fingertips, −z by
    h_pad/2 − z_fingertips + 2·r_cable (26 mm on the simulated gripper). Exactly one.
    """

    displace_cable_m: Vec3Array | None = None
    out_of_fingers: bool = False
    hold_s: float = Field(
        0.0,
        ge=0,
        le=10,
        description="keep the pushed stretch where the push left it this long, then let go "
        "(a hand holding it: held at rest, the hose springs back between the pads at once)",
    )

    @model_validator(mode="after")
    def _one_push(self) -> SimDisturbance:
        if (self.displace_cable_m is not None) == self.out_of_fingers:
            raise ValueError("give exactly one of displace_cable_m and out_of_fingers")
        if self.displace_cable_m is not None:
            size = float(np.linalg.norm(self.displace_cable_m))
            if size > DISTURBANCE_LIMIT_M:
                raise ValueError(
                    f"displace_cable_m is {size * 1000:.1f} mm long, more than the "
                    f"{DISTURBANCE_LIMIT_M * 1000:.0f} mm limit"
                )
        return self
