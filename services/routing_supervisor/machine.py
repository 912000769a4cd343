"""The routing loop of the paper's Figure 6 as an explicit state machine (pure).

Every state and every allowed transition is named here; the supervisor's shell refuses a
transition that is not in `TRANSITIONS` (a bug, not a runtime condition) and logs every
transition as a RoutingEvent. A route ends in exactly one final state: ROUTED, or ABORTED
with an `AbortReason` (`shared.abort_reasons`). The recovery states (ESCAPING, REPLANNING,
BACKING_OFF, REACQUIRING) lead back into the loop; their budgets are in `recovery.py`.
"""

from __future__ import annotations

import enum

from shared.abort_reasons import AbortReason
from shared.route_phases import RoutePhase


class RoutingState(enum.StrEnum):
    """Where the supervisor is in the loop."""

    IDLE = "idle"  # waiting for a RouteStart
    WAITING = "waiting"  # services present and fresh data before anything moves
    APPROACHING = "approaching"  # to the cable just past c_1, gripper open
    CLOSING = "closing"  # closing in small steps to find D
    SENSING = "sensing"  # α, q, γ from the pads
    ALIGNING = "aligning"  # compensate q, then α, then γ
    ESTIMATING = "estimating"  # global shape S_F
    PLANNING = "planning"  # the potential field and its path
    MOVING = "moving"  # sliding along the planned path; ΔS integrated after
    FINAL_SLIDE = "final_slide"  # the last cm to the grasp point along the sensed cable
    GRASPING = "grasping"  # at the grasp point before c_i: close firmly
    CLIPPING = "clipping"  # the scripted skill: approach pose, insertion pose
    REOPENING = "reopening"  # back to D, on to the next clip
    ESCAPING = "escaping"  # recovery: the planner stuck short of O_T, planning with the vortex
    REPLANNING = "replanning"  # recovery: the planned step would over-pull a clip, shorter
    BACKING_OFF = "backing_off"  # recovery: the clip missed the cable, fingers open, up clear
    REACQUIRING = "reacquiring"  # recovery: over where S_F puts the cable, down to close on it
    HOLDING = "holding"  # inputs stale or a service missing: wait for fresh data
    ROUTED = "routed"
    ABORTED = "aborted"


# How a route can end on the cable and the world alone (no fault of the cell): a route run
# without faults may abort for these, and a fault the cell rode out must not add others.
WORLD_REASONS = (
    AbortReason.CABLE_LOST,
    AbortReason.INSERTION_MISSED,
    AbortReason.PLANNER_STUCK,
    AbortReason.CABLE_PULLED_OUT,
)

FINAL = frozenset({RoutingState.ROUTED, RoutingState.ABORTED})

_S = RoutingState
TRANSITIONS: dict[RoutingState, frozenset[RoutingState]] = {
    _S.IDLE: frozenset({_S.WAITING}),
    _S.WAITING: frozenset({_S.APPROACHING}),
    _S.APPROACHING: frozenset({_S.CLOSING}),
    _S.CLOSING: frozenset({_S.SENSING, _S.REACQUIRING}),
    _S.SENSING: frozenset(
        {_S.ALIGNING, _S.ESTIMATING, _S.PLANNING, _S.FINAL_SLIDE, _S.GRASPING, _S.REACQUIRING}
    ),
    _S.ALIGNING: frozenset(
        {_S.ESTIMATING, _S.PLANNING, _S.FINAL_SLIDE, _S.GRASPING, _S.REACQUIRING}
    ),
    _S.ESTIMATING: frozenset({_S.PLANNING}),
    _S.PLANNING: frozenset({_S.MOVING, _S.ESCAPING, _S.REPLANNING}),
    _S.ESCAPING: frozenset({_S.MOVING, _S.REPLANNING}),
    _S.REPLANNING: frozenset({_S.MOVING, _S.ESCAPING}),
    _S.BACKING_OFF: frozenset({_S.REACQUIRING}),
    _S.REACQUIRING: frozenset({_S.CLOSING}),
    _S.MOVING: frozenset({_S.SENSING}),
    _S.FINAL_SLIDE: frozenset({_S.GRASPING}),
    _S.GRASPING: frozenset({_S.CLIPPING}),
    _S.CLIPPING: frozenset({_S.REOPENING}),
    _S.REOPENING: frozenset({_S.SENSING, _S.ROUTED, _S.BACKING_OFF}),
    _S.HOLDING: frozenset(s for s in RoutingState if s not in (_S.IDLE, _S.HOLDING)),
    _S.ROUTED: frozenset({_S.IDLE}),
    _S.ABORTED: frozenset({_S.IDLE}),
}
# Any running state may hold on stale inputs or abort.
for _state in RoutingState:
    if _state not in FINAL and _state is not _S.IDLE:
        TRANSITIONS[_state] = TRANSITIONS[_state] | {_S.ABORTED, _S.HOLDING}


PHASES: dict[RoutingState, RoutePhase] = {
    _S.APPROACHING: RoutePhase.APPROACH,
    _S.CLOSING: RoutePhase.APPROACH,
    **{
        s: RoutePhase.SLIDING
        for s in (_S.SENSING, _S.ALIGNING, _S.ESTIMATING, _S.PLANNING, _S.MOVING, _S.FINAL_SLIDE)
    },
    _S.GRASPING: RoutePhase.CLIPPING,
    _S.CLIPPING: RoutePhase.CLIPPING,
    _S.REOPENING: RoutePhase.CLIPPING,
    **{s: RoutePhase.SLIDING for s in (_S.ESCAPING, _S.REPLANNING)},
    **{s: RoutePhase.RECOVERY for s in (_S.BACKING_OFF, _S.REACQUIRING)},
}
"""The phase of the executed path each moving state belongs to; the others (waiting,
holding, the final states) keep the phase the route was in."""


def phase_in(state: RoutingState, previous: RoutePhase) -> RoutePhase:
    """The phase of the path once the loop is in `state`, having been in `previous`."""
    return PHASES.get(state, previous)


def allowed(current: RoutingState, target: RoutingState) -> bool:
    """Whether the loop may go from `current` to `target`."""
    return target in TRANSITIONS[current]
