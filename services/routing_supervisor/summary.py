"""The summary of one ended route, read off its bookkeeping and the robot's trace."""

from __future__ import annotations

from services.routing_supervisor.route import Abort, Route
from shared.arrays import F64Array
from shared.messages import PhaseStart, RecoveryTally, RouteSummary


def route_summary(
    r: Route,
    abort: Abort | None,
    motion_s: float,
    executed_path_m: F64Array,
    phases: tuple[PhaseStart, ...],
) -> RouteSummary:
    """`RouteSummary` of route `r`: routed when `abort` is None, else aborted with its cause;
    the inner clips inserted (1-based), the counts, the time computing and `motion_s`
    moving (s), the executed TCP path (n, 3) m and its `phases`."""
    n = len(r.scene.clips)
    return RouteSummary(
        route_id=r.route_id,
        outcome="routed" if abort is None else "aborted",
        cause=None if abort is None else abort.reason,
        reason="" if abort is None else str(abort),
        clips_inserted=tuple(i + 1 for i in sorted(r.clipped) if 0 < i < n - 1),
        collisions=r.collisions,
        max_bending_strain=r.max_strain,
        steps=r.step,
        compute_s=r.compute_s,
        motion_s=motion_s,
        executed_path_m=executed_path_m,
        planned_paths_m=tuple(r.planned),
        phases=phases,
        recoveries=tuple(
            RecoveryTally(kind=kind, entered=entered, recovered=r.recoveries.recovered.get(kind, 0))
            for kind, entered in r.recoveries.entered.items()
        ),
    )
