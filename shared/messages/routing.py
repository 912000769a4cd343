"""Routing status and events, published by the routing supervisor."""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from shared.abort_reasons import AbortReason, RecoveryKind
from shared.arrays import Points3
from shared.messages.base import Message
from shared.route_phases import RoutePhase
from shared.scene import Scene


class RoutingStatus(Message):
    """The supervisor's state, streamed (latest only)."""

    state: str
    strategy: str
    next_clip: int | None = Field(None, description="0-based clip being approached")
    clipped: tuple[int, ...]
    delta_s_m: float = Field(ge=0, description="ΔS travelled along the cable since the last clip")
    lookahead_m: float | None = None
    step: int = Field(ge=0)
    outcome: str | None = Field(None, description="routed or aborted, once finished")
    reason: str = ""


class RoutingEvent(Message):
    """A state transition or anything notable, in order (every sample matters)."""

    kind: str = Field(description="transition, clipped, collision, abort, routed, ...")
    from_state: str = ""
    to_state: str = ""
    step: int = Field(0, ge=0)
    detail: str = ""


class SceneAnnouncement(Message):
    """The scene a route runs on, published once at its start (for recordings and views)."""

    scene: Scene
    route_id: str


class RouteStart(Message):
    """Start routing `scene` (its planner section holds every parameter of the run)."""

    route_id: str = Field(min_length=1)
    scene: Scene
    strategy: Literal["field", "local-only"] = "field"
    recovery: bool = Field(
        True,
        description="recover from a local minimum, a missed insertion, a lost cable or "
        "an over-pull instead of aborting (False: abort, as the paper does)",
    )


class PhaseStart(BaseModel):
    """Where a phase of the executed path begins: the index of its first sample."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    phase: RoutePhase
    start: int = Field(ge=0, description="index into executed_path_m")


class RecoveryTally(BaseModel):
    """How often a route entered one kind of recovery, and how often it came out of it."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    kind: RecoveryKind
    entered: int = Field(ge=0)
    recovered: int = Field(ge=0)

    @model_validator(mode="after")
    def _no_more_than_entered(self) -> RecoveryTally:
        if self.recovered > self.entered:
            raise ValueError(f"recovered {self.recovered} > entered {self.entered}")
        return self


class RouteSummary(Message):
    """How a route ended, published once when it does: `cause` for decisions, `reason`
    (which starts with its value) for people."""

    SCHEMA_VERSION: ClassVar[int] = 4

    route_id: str
    outcome: Literal["routed", "aborted"]
    cause: AbortReason | None = Field(None, description="why it was aborted (None: routed)")
    reason: str
    clips_inserted: tuple[int, ...] = Field(description="1-based, as users count clips")
    collisions: int = Field(ge=0)
    max_bending_strain: float = Field(ge=0)
    steps: int = Field(ge=0)
    compute_s: float = Field(ge=0)
    motion_s: float = Field(ge=0)
    executed_path_m: Points3
    planned_paths_m: tuple[Points3, ...] = ()
    phases: tuple[PhaseStart, ...] = Field(
        (), description="the executed path's phases in order; each lasts to the next's start"
    )
    recoveries: tuple[RecoveryTally, ...] = Field(
        (), description="the recoveries the route entered, one per kind, in entering order"
    )

    @model_validator(mode="after")
    def _reason_fits(self) -> RouteSummary:
        if (self.outcome == "aborted") != (self.cause is not None):
            raise ValueError("cause: required for an aborted route, and only then")
        return self

    @model_validator(mode="after")
    def _phases_in_the_path(self) -> RouteSummary:
        starts = [p.start for p in self.phases]
        if starts and (starts[0] != 0 or starts != sorted(set(starts))):
            raise ValueError(f"phases: starts must rise from 0, got {starts}")
        if starts and starts[-1] >= len(self.executed_path_m):
            raise ValueError(
                f"phases: a start {starts[-1]} past the {len(self.executed_path_m)} path samples"
            )
        return self
