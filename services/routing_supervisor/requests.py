"""Requests to the shape estimator (S_F) and the field planner (one step).

Explicit arguments in, values out: nothing here changes the route. A request that gets no
reply (its service killed or restarting) is asked again once every service is back.
"""

from __future__ import annotations

import asyncio
import logging
import time
from dataclasses import dataclass
from typing import TypeVar

from services.routing_supervisor.inputs import Inputs
from services.routing_supervisor.pose import TcpPose
from services.routing_supervisor.route import Abort
from services.routing_supervisor.settings import Settings
from shared import keys
from shared.abort_reasons import AbortReason
from shared.arrays import F64Array
from shared.cell_config import gripper_of
from shared.curve import CableCurve
from shared.errors import BusError, RequestError
from shared.messages import (
    CableShape,
    ErrorCode,
    LocalShapeEstimate,
    Message,
    PlanRequest,
    PlanResult,
    Pose,
    ShapeRequest,
)
from shared.runtime import ServiceContext
from shared.scene import Scene

log = logging.getLogger("cableroute.routing_supervisor")
R = TypeVar("R", bound=Message)
_ATTEMPTS = 3
_BACKOFF_S = 0.1
"""Wait before asking again: this times the attempt number."""


@dataclass(frozen=True)
class Estimate:
    """S_F as estimated, and the wall time the request took (s)."""

    curve: CableCurve
    shape: CableShape
    compute_s: float


@dataclass(frozen=True)
class Plan:
    """One planned step: the goal poses, the planner's reply and the time it took (s)."""

    goals: list[TcpPose]
    result: PlanResult
    compute_s: float


class Requests:
    """Asks the estimator and the planner; holds (through `inputs`) while they are gone."""

    def __init__(self, ctx: ServiceContext, settings: Settings, inputs: Inputs) -> None:
        self.ctx = ctx
        self.s = settings
        self.inputs = inputs
        self.geometry = gripper_of(settings.cell_file)  # the cell file's gripper (or the sim's)

    async def estimate(
        self,
        request_id: int,
        scene: Scene,
        clipped: tuple[int, ...],
        tcp: TcpPose | None,
        tcp_arc_m: float | None,
        warm_start_m: F64Array | None,
    ) -> Estimate:
        """S_F with the cable held by the `clipped` clips (0-based) and, if given, the TCP
        `tcp_arc_m` along it; a warm start that does not converge is solved cold."""
        t0 = time.perf_counter()
        req = ShapeRequest(
            request_id=request_id,
            scene=scene,
            clipped=clipped,
            tcp=None if tcp is None else Pose.of(tcp.position_m, tcp.quat_wxyz),
            tcp_arc_m=tcp_arc_m,
            tcp_held_length_m=None if tcp is None else self.geometry.pad_length_m,
            warm_start_m=warm_start_m,
        )
        key = keys.query("shape.request").key(self.s.cell)
        try:
            try:
                shape = await self.ask(key, req, CableShape)
            except RequestError as exc:
                if req.warm_start_m is None or exc.code != ErrorCode.NOT_CONVERGED:
                    raise
                log.info("warm-started estimate did not converge: solving cold")
                cold = req.model_copy(update={"warm_start_m": None})
                shape = await self.ask(key, cold, CableShape)
        except RequestError as exc:
            raise Abort(AbortReason.IMPOSSIBLE, f"shape estimate: {exc.detail}") from None
        except BusError as exc:
            raise Abort(AbortReason.SERVICE_MISSING, f"shape estimator: {exc}") from None
        return Estimate(CableCurve(shape.nodes_m), shape, time.perf_counter() - t0)

    async def plan(
        self,
        request_id: int,
        scene: Scene,
        tcp: TcpPose,
        delta_chi_m: float,
        local: LocalShapeEstimate,
        nodes_m: F64Array | None,
        approach_clip: int,
        escape: bool = False,
    ) -> Plan:
        """One step of `delta_chi_m` on the potential field from `tcp` towards the clip
        `approach_clip` (0-based), around S_F's `nodes_m` (None: the local shape only);
        `escape`: with the vortex out of a local minimum."""
        t0 = time.perf_counter()
        req = PlanRequest(
            request_id=request_id,
            scene=scene,
            tcp=Pose.of(tcp.position_m, tcp.quat_wxyz),
            lookahead_m=delta_chi_m,
            local=local,
            shape_nodes_m=nodes_m,
            field=scene.planner.field,
            gripper=self.geometry,
            approach_clip=approach_clip,
            escape=escape,
        )
        try:
            result = await self.ask(keys.query("plan.request").key(self.s.cell), req, PlanResult)
        except RequestError as exc:
            raise Abort(AbortReason.IMPOSSIBLE, f"plan: {exc.detail}") from None
        except BusError as exc:
            raise Abort(AbortReason.SERVICE_MISSING, f"field planner: {exc}") from None
        goals = [
            TcpPose(p, q)
            for p, q in zip(result.goal_positions_m, result.goal_orientations_wxyz, strict=True)
        ]
        return Plan(goals, result, time.perf_counter() - t0)

    async def ask(self, key: str, req: Message, model: type[R], attempts: int = _ATTEMPTS) -> R:
        """A request; if it gets no reply, hold until every service is back and ask again,
        with a short backoff (a killed service's liveliness can take a moment to go)."""
        for attempt in range(1, attempts):
            try:
                return await self.ctx.bus.request(
                    key, req, model, timeout_s=self.s.request_timeout_s
                )
            except BusError as exc:
                log.warning("no reply, holding to ask again", extra={"key": key, "error": str(exc)})
                await asyncio.sleep(_BACKOFF_S * attempt)
                await self.inputs.fresh(self.inputs.robot, "services")
        return await self.ctx.bus.request(key, req, model, timeout_s=self.s.request_timeout_s)
