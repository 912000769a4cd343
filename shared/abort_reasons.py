"""Why a route was aborted: the typed cause a `RouteSummary` carries (pure)."""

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
    IMPOSSIBLE = "impossible request"
