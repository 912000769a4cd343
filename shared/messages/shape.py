"""Shape requests and estimates (paper Section IV), exchanged with the shape estimator."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from shared.arrays import F64Array, NdArray, Points3
from shared.messages.base import Message, Pose
from shared.scene import Scene

Vec3Array = Annotated[F64Array, NdArray("float64", shape=(3,))]


class ShapeRequest(Message):
    """Estimate S_F: which clips hold the cable (0-based, ascending) and where the TCP is.

    `tcp` is None when the gripper is open; otherwise `tcp_arc_m` is s̄, the cable arc
    length from the last clipped clip before the TCP to the TCP, and `tcp_held_length_m`
    the stretch the pads hold (their length along x_E, the cell file's; None: the simulated
    cell's).
    """

    request_id: int = Field(ge=0)
    scene: Scene
    clipped: tuple[int, ...] = Field(min_length=2)
    tcp: Pose | None = None
    tcp_arc_m: float | None = Field(None, gt=0)
    tcp_held_length_m: float | None = Field(None, gt=0)
    solver: Literal["fast", "euler"] = "fast"
    warm_start_m: Points3 | None = None

    @model_validator(mode="after")
    def _tcp_arc(self) -> ShapeRequest:
        if (self.tcp is None) != (self.tcp_arc_m is None):
            raise ValueError("tcp_arc_m: give it exactly when tcp is given")
        if self.tcp is None and self.tcp_held_length_m is not None:
            raise ValueError("tcp_held_length_m: give it only with tcp")
        return self


class CableShape(Message):
    """The estimated rest shape: nodes of the mass-spring model, reactions, strain."""

    request_id: int = Field(ge=0)
    nodes_m: Points3
    clipped: tuple[int, ...]
    clip_forces_n: Points3 = Field(description="(k, 3) force each clipped clip exerts")
    clip_moments_nm: Points3 = Field(description="(k, 3) moment each clipped clip exerts")
    gripper_force_n: Vec3Array | None = None
    gripper_moment_nm: Vec3Array | None = None
    max_bending_strain: float = Field(ge=0)
    solver: str
    iterations: int = Field(ge=0)
    residual_n: float = Field(ge=0)
    solve_ms: float = Field(ge=0)
