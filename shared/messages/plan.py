"""Plan requests and results (paper Section V), exchanged with the field planner."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from shared.arrays import F64Array, NdArray, Points3
from shared.gripper import GripperGeometry
from shared.messages.base import Message, Pose, QuaternionPath
from shared.params import FieldParams
from shared.scene import Scene

Vec3Array = Annotated[F64Array, NdArray("float64", shape=(3,))]


class LocalShapeEstimate(Message):
    """α, q, γ sensed by touch (radians and metres)."""

    alpha_rad: float
    q_m: float
    gamma_rad: float


class PlanRequest(Message):
    """Plan one step: the TCP (aligned with the cable), Δχ, local and global shape."""

    request_id: int = Field(ge=0)
    scene: Scene
    tcp: Pose
    lookahead_m: float = Field(gt=0, description="Δχ")
    local: LocalShapeEstimate
    shape_nodes_m: Points3 | None = Field(None, description="S_F's nodes; None = local only")
    field: FieldParams
    gripper: GripperGeometry
    approach_clip: int | None = Field(
        None,
        ge=0,
        description="the clip (0-based) the gripper slides towards: it repels only while "
        "O_T lies outside its repulsive region (the grasp point before it lies inside)",
    )
    escape: bool = Field(
        False,
        description="where the planner makes no progress, turn a vortex round the solids "
        "trapping it (docs/vortex-escape.md); False plans exactly as without it",
    )


class PlanResult(Message):
    """The planned path and how the planner ended."""

    request_id: int = Field(ge=0)
    outcome: str = Field(description="reached, no_progress or max_steps")
    steps_m: Points3
    path_m: Points3
    goal_positions_m: Points3
    goal_orientations_wxyz: QuaternionPath
    target_m: Vec3Array
    local_point_m: Vec3Array
    global_point_m: Vec3Array | None = None
    stuck_at_m: Vec3Array | None = None
    ascending: bool
    plan_ms: float = Field(ge=0)
    clearance_m: float | None = Field(
        None,
        description="the smallest gap between any gripper body (the planner's footprints: "
        "pads, fingers, palm, ...) and any solid along the path; None with no solid in reach",
    )
    escape_steps: int = Field(
        0,
        ge=0,
        description="planner steps taken with the vortex on (0: not asked for or not "
        "needed); with outcome reached the path escaped through them, otherwise the escape "
        "failed and the path is the one planned without it",
    )
