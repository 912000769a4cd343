"""The field-planner service: answers plan requests with one planned step.

Each `PlanRequest` on `field_planner/plan` (TCP pose, Δχ, local shape, S_F's nodes, the
scene and the field parameters) is planned in a worker thread and answered with a
`PlanResult`, also published on `field_planner/plan/out` for recordings. A request the
planner cannot use (NaN, a zero look-ahead...) gets an ErrorReply saying why.
"""

from __future__ import annotations

import math
import time

from services.field_planner.plan import PlanResult as Planned
from services.field_planner.plan import approach_split, plan_step
from services.field_planner.settings import Settings
from shared.curve import CableCurve
from shared.errors import RequestError
from shared.messages import ErrorCode, PlanRequest, PlanResult
from shared.runtime import ServiceContext, serve_computed, service_main


def plan(req: PlanRequest) -> tuple[Planned, float]:
    """The planned step for a request and the planning time in ms."""
    start = time.perf_counter()
    try:
        curve = None if req.shape_nodes_m is None else CableCurve(req.shape_nodes_m)
        others, approached = approach_split(req.scene, req.approach_clip)
        planned = plan_step(
            req.tcp.position_m,
            req.tcp.orientation_wxyz,
            req.lookahead_m,
            curve,
            others,
            req.field,
            req.gripper,
            approached=approached,
            escape=req.escape,
        )
    except ValueError as exc:
        raise RequestError(ErrorCode.INVALID_REQUEST, str(exc)) from None
    return planned, (time.perf_counter() - start) * 1000.0


def to_message(req: PlanRequest, planned: Planned, plan_ms: float) -> PlanResult:
    """The plan as a message."""
    return PlanResult(
        request_id=req.request_id,
        outcome=planned.outcome.value,
        steps_m=planned.steps_m,
        path_m=planned.path_m,
        goal_positions_m=planned.goal_positions_m,
        goal_orientations_wxyz=planned.goal_orientations_wxyz,
        target_m=planned.target_m,
        local_point_m=planned.local_point_m,
        global_point_m=planned.global_point_m,
        stuck_at_m=planned.stuck_at_m,
        ascending=planned.ascending,
        plan_ms=plan_ms,
        clearance_m=planned.clearance_m if math.isfinite(planned.clearance_m) else None,
        escape_steps=planned.escape_steps,
    )


def answer(req: PlanRequest) -> PlanResult:
    """The reply to one request."""
    planned, plan_ms = plan(req)
    return to_message(req, planned, plan_ms)


async def run(ctx: ServiceContext) -> None:
    """Serve plan requests until stopped."""
    await serve_computed(ctx, "plan.request", answer, replies_topic="plan.result")


def main(argv: list[str] | None = None) -> None:
    """Entry point of `python -m services.field_planner`."""
    service_main(Settings, run, argv)
