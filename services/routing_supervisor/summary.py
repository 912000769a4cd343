"""The summary of one ended route, read off its bookkeeping and the robot link's trace."""

from __future__ import annotations

from services.routing_supervisor.robot_link import RobotLink
from services.routing_supervisor.route import Abort, Route
from shared.messages import RouteSummary


def route_summary(r: Route, abort: Abort | None, link: RobotLink) -> RouteSummary:
    """`RouteSummary` of route `r`: routed when `abort` is None, else aborted with its cause;
    the inner clips inserted (1-based), the counts and times, the executed path by phase."""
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
        motion_s=link.motion_s,
        executed_path_m=link.executed_path_m(),
        planned_paths_m=tuple(r.planned),
        phases=link.executed_phases(),
    )
