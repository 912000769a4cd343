"""Why a route was aborted, and what it recovers from instead: the typed causes a
`RouteSummary` carries (pure)."""

from __future__ import annotations

import enum


class AbortReason(enum.StrEnum):
    """Why a route was aborted."""

    COLLISION = "collision reported"
    PLANNER_STUCK = "planner stuck"
    CABLE_LOST = "cable lost"
    CABLE_PINCHED = "cable pinched too hard"
    CABLE_PULLED_OUT = "cable pulled out of a clip"
    STEP_BUDGET = "step budget spent"
    SERVICE_MISSING = "a service missing or stale"
    OPERATOR_STOP = "operator stop"
    MOTION_FAILED = "motion refused or stopped by the robot"
    CLOSING_FAILED = "could not close on the cable"
    INSERTION_MISSED = "insertion missed"
    IMPOSSIBLE = "impossible request"


class RecoveryKind(enum.StrEnum):
    """A situation the routing loop recovers from instead of aborting (docs/recovery.md)."""

    ESCAPE = "local minimum"  # the planner ended short of O_T: escape with the vortex
    MISSED_INSERTION = "missed insertion"  # the clip did not take the cable: insert again
    CABLE_LOST = "cable lost"  # the fingers lost the cable: find it and close on it again
    OVER_PULL = "over-pull"  # a planned step would over-pull a clip: a shorter step


RECOVERY_GIVES_UP: dict[RecoveryKind, AbortReason] = {
    RecoveryKind.ESCAPE: AbortReason.PLANNER_STUCK,
    RecoveryKind.MISSED_INSERTION: AbortReason.INSERTION_MISSED,
    RecoveryKind.CABLE_LOST: AbortReason.CABLE_LOST,
    RecoveryKind.OVER_PULL: AbortReason.CABLE_PULLED_OUT,
}
"""The cause a route ends with when that recovery's budget is spent."""
