"""The gripper's geometry, as the cell file describes it (`robot.gripper.geometry`), in SI.

Heights are along the approach axis z_E from the TCP (the pads' centre; negative: below
it), horizontal sizes along x_E (the cable) and y_E (the closing axis). From the bottom up:

- two pads (length along x, thickness along y, height along z, centred on the TCP), each
  on a finger (width along x, thickness along y) that reaches from `finger_bottom_m` up to
  the first block; both slide along y, half the opening either side of the TCP;
- `blocks`: the rigid parts above the fingers, bottom up, each a box or a vertical
  cylinder on the axis that starts where the one below it ends: the palm (the first, which
  carries the fingers), then the housing up to the tool flange and the robot's wrist.

`stack(opening_m)` gives the bodies as `shared.footprint.BodyStack`: the pads and fingers
at that opening, then every block. The defaults are the simulated cell's gripper
(deploy/cells/sim.yaml states the same numbers; a test holds them equal): services run
without a cell file simulate that cell.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from shared.footprint import BodyStack

RESERVED_NAMES = frozenset({"pads", "fingers", "pad0", "pad1", "finger0", "finger1", "tcp"})
"""Body names the pads and fingers (and the simulated TCP body) use."""


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class Block(_Frozen):
    """A rigid part on the approach axis from `bottom_m` to `top_m` above the TCP: a box of
    half sizes `half_x_m` × `half_y_m` (along x_E, y_E) or a vertical cylinder of `radius_m`."""

    name: str = Field(pattern=r"^[a-z][a-z0-9_]*$", max_length=32)
    bottom_m: float
    top_m: float
    half_x_m: float | None = Field(None, gt=0)
    half_y_m: float | None = Field(None, gt=0)
    radius_m: float | None = Field(None, gt=0)

    @model_validator(mode="after")
    def _shape(self) -> Block:
        if self.top_m <= self.bottom_m:
            raise ValueError(
                f"{self.name}: top_m ({self.top_m}) must be above bottom_m ({self.bottom_m})"
            )
        box = self.half_x_m is not None and self.half_y_m is not None
        if box == (self.radius_m is not None) or (
            not box and (self.half_x_m is not None or self.half_y_m is not None)
        ):
            raise ValueError(f"{self.name}: give half_x_m and half_y_m (a box) or radius_m")
        if self.name in RESERVED_NAMES:
            raise ValueError(f"{self.name}: name is taken by the pads and fingers")
        return self

    @property
    def is_box(self) -> bool:
        """A box (else a cylinder)."""
        return self.radius_m is None

    @property
    def reach_m(self) -> float:
        """How far it reaches from the TCP's axis seen from above: the box's corner or the
        cylinder's radius."""
        if self.radius_m is not None:
            return self.radius_m
        return math.hypot(self.half_x_m or 0.0, self.half_y_m or 0.0)


SIM_BLOCKS = (
    Block(name="palm", bottom_m=0.05, top_m=0.08, half_x_m=0.015, half_y_m=0.045),
    Block(name="housing", bottom_m=0.08, top_m=0.182, radius_m=0.0315),
    Block(name="wrist", bottom_m=0.182, top_m=0.282, radius_m=0.045),
)
"""The simulated gripper's palm (3 × 9 × 3 cm), its housing up to the tool flange 18.2 cm
above the TCP (a Ø 63 mm cylinder, the ISO 9409-1-50 flange's size) and the robot's wrist
above the flange (Ø 90 mm, 10 cm)."""


class GripperGeometry(_Frozen):
    """The parallel gripper's pads, fingers and the blocks above them (module docstring)."""

    estimated: bool = Field(
        False, description="true: the sizes are estimates, not measured (the cell file says why)"
    )
    finger_width_m: float = Field(0.02, gt=0, description="finger extent along x of {E}")
    finger_thickness_m: float = Field(0.006, gt=0, description="finger extent along y of {E}")
    finger_bottom_m: float = Field(
        -0.01, lt=0, description="the fingers' lowest point along z of {E} (below the TCP)"
    )
    pad_thickness_m: float = Field(0.003, gt=0, description="pad extent along y of {E}")
    pad_length_m: float = Field(0.02, gt=0, description="pad extent along x of {E}")
    pad_height_m: float = Field(0.016, gt=0, description="pad extent along z of {E}")
    max_opening_m: float = Field(0.05, gt=0, description="the fingers' stroke (pad to pad)")
    slide_opening_m: float = Field(
        0.01, gt=0, description="the widest opening while sliding along the cable (D and more)"
    )
    blocks: tuple[Block, ...] = Field(SIM_BLOCKS, min_length=1)

    @model_validator(mode="after")
    def _stacked(self) -> GripperGeometry:
        if self.finger_bottom_m > -0.5 * self.pad_height_m:
            raise ValueError(
                f"finger_bottom_m ({self.finger_bottom_m}) must reach down to the pads' bottom "
                f"({-0.5 * self.pad_height_m})"
            )
        if self.slide_opening_m > self.max_opening_m:
            raise ValueError(
                f"slide_opening_m ({self.slide_opening_m}) exceeds max_opening_m "
                f"({self.max_opening_m})"
            )
        palm = self.blocks[0]
        if palm.bottom_m <= 0.5 * self.pad_height_m:
            raise ValueError(
                f"blocks[0].bottom_m ({palm.bottom_m}) must be above the pads' top "
                f"({0.5 * self.pad_height_m})"
            )
        names = [b.name for b in self.blocks]
        if len(set(names)) != len(names):
            raise ValueError(f"blocks: names must differ, got {names}")
        for i in range(1, len(self.blocks)):
            below, block = self.blocks[i - 1], self.blocks[i]
            if not math.isclose(block.bottom_m, below.top_m, abs_tol=1e-9):
                raise ValueError(
                    f"blocks[{i}].bottom_m ({block.bottom_m}) must be where blocks[{i - 1}] "
                    f"({below.name}) ends ({below.top_m})"
                )
        return self

    @property
    def palm(self) -> Block:
        """The first block: it carries the fingers."""
        return self.blocks[0]

    @property
    def top_m(self) -> float:
        """The top of the highest block above the TCP."""
        return self.blocks[-1].top_m

    def finger_reach_m(self, opening_m: float) -> float:
        """How far the fingers reach from the TCP's axis at this opening: a finger's outer
        corner, (w/2, opening/2 + pad + finger thickness)."""
        across = 0.5 * opening_m + self.pad_thickness_m + self.finger_thickness_m
        return float(math.hypot(0.5 * self.finger_width_m, across))

    def pad_reach_m(self, opening_m: float) -> float:
        """How far the pads reach from the TCP's axis at this opening (a pad's outer corner)."""
        return float(math.hypot(0.5 * self.pad_length_m, 0.5 * opening_m + self.pad_thickness_m))

    @property
    def reach_m(self) -> float:
        """The fingers' reach while sliding (`finger_reach_m` at `slide_opening_m`)."""
        return self.finger_reach_m(self.slide_opening_m)

    def stack(self, opening_m: float | None = None) -> BodyStack:
        """Pads, fingers (at `opening_m`, default the sliding opening) and every block."""
        opening = self.slide_opening_m if opening_m is None else opening_m
        if not 0.0 <= opening <= self.max_opening_m:
            raise ValueError(f"opening_m must be in [0, {self.max_opening_m}], got {opening}")
        half_pad = 0.5 * self.pad_height_m
        across = 0.5 * opening + self.pad_thickness_m
        boxes = [
            (0.5 * self.pad_length_m, across),
            (0.5 * self.finger_width_m, across + self.finger_thickness_m),
            *((b.half_x_m or math.nan, b.half_y_m or math.nan) for b in self.blocks),
        ]
        return BodyStack(
            ("pads", "fingers", *(b.name for b in self.blocks)),
            np.array([-half_pad, self.finger_bottom_m, *(b.bottom_m for b in self.blocks)]),
            np.array([half_pad, self.palm.bottom_m, *(b.top_m for b in self.blocks)]),
            np.array(
                [
                    self.pad_reach_m(opening),
                    self.finger_reach_m(opening),
                    *(b.reach_m for b in self.blocks),
                ]
            ),
            np.array(boxes),
        )
