"""The route's actions that record on it: fingers at D, sensing, S_F, a plan, closing.

Each is one sensing, gripper setting, request or closing of the route, and writes what it
learns into the `Route` (this package is the route's only writer).
"""

from __future__ import annotations

import asyncio
import logging
from dataclasses import dataclass

import numpy as np

from services.routing_supervisor.clipping import grasp_before_m
from services.routing_supervisor.closing import ClosingOutcome, ClosingParams, closing_step
from services.routing_supervisor.inputs import Inputs
from services.routing_supervisor.machine import RoutingState
from services.routing_supervisor.near_target import near_enough
from services.routing_supervisor.pose import TcpPose
from services.routing_supervisor.requests import Requests
from services.routing_supervisor.robot_link import RobotLink
from services.routing_supervisor.route import (
    Abort,
    Route,
    check_retention,
    check_touch,
    consistent_sbar,
    felt,
)
from services.routing_supervisor.settings import Settings
from services.routing_supervisor.touch import LocalShape, TouchParams, estimate_local_shape
from services.routing_supervisor.transitions import Transitions
from shared.abort_reasons import AbortReason
from shared.curve import CableCurve
from shared.messages import LocalShapeEstimate

log = logging.getLogger("cableroute.routing_supervisor")
S = RoutingState


@dataclass(frozen=True)
class Actions:
    """One sensing, gripper setting or request of the route, and what it records on it."""

    s: Settings
    inputs: Inputs
    link: RobotLink
    requests: Requests

    async def at_d(self, r: Route, keep: bool) -> None:
        """The fingers at D: with the sliding force, or kept with `past_solid_force_n`."""
        force = self.s.past_solid_force_n if keep else self.s.slide_force_n
        await self.link.grip_at(r.opening_d_m, force)

    async def feel(self, r: Route, touch: TouchParams, *, steers: bool = False) -> LocalShape:
        """The local shape from two new tactile frames; `steers`: the next motion acts on it."""
        frame = await self.inputs.new_frames(2)
        if steers:
            self.link.sensed = frame  # named in that motion's request (tactile_seq)
        return await asyncio.to_thread(estimate_local_shape, frame.forces_n, r.opening_d_m, touch)

    async def sense(self, r: Route, touch: TouchParams) -> LocalShape:
        """α, q, γ, with the limits of the fingers as they are; abort if lost or pinched."""
        kept = felt(touch, r.near_solid, self.s.past_solid_force_n)
        local = await self.feel(r, kept, steers=True)
        check_touch(local)
        return local

    def grasp_before_m(self, r: Route) -> float:
        """Arc from the grasp point to the next clip (`clipping.grasp_before_m`)."""
        clip = r.scene.clips[r.next_clip]
        return grasp_before_m(clip, self.requests.geometry, self.s.grasp_clearance_m)

    async def estimate(
        self, r: Route, tcp: TcpPose | None, also_clipped: tuple[int, ...] = ()
    ) -> CableCurve:
        """S_F, the cable held by the route's clipped clips and `also_clipped` (one just
        filled, not yet counted); s̄ first made consistent with the TCP, if given."""
        if tcp is not None:
            fitted = consistent_sbar(r, tcp.position_m)
            if abs(fitted - r.sbar_m) > 0.002:
                moved = {"from_m": round(r.sbar_m, 4), "to_m": round(fitted, 4)}
                log.info("ΔS corrected by the geometry", extra=moved)
            r.sbar_m = fitted
        est = await self.requests.estimate(
            r.step,
            r.scene,
            tuple(sorted({*r.clipped, *also_clipped})),
            tcp,
            None if tcp is None else r.sbar_m,
            r.nodes_m,  # the previous estimate: a few Newton steps, not twenty
        )
        shape = est.shape
        r.compute_s += est.compute_s
        r.max_strain = max(r.max_strain, shape.max_bending_strain)
        r.nodes_m = shape.nodes_m
        check_retention(r.scene, shape.clipped, shape.clip_forces_n)
        return est.curve

    async def plan(
        self,
        r: Route,
        tcp: TcpPose,
        delta_chi_m: float,
        local: LocalShapeEstimate,
        escape: bool = False,
    ) -> tuple[list[TcpPose], float | None]:
        """The goal poses of one step towards the next clip, and the planned fingers'
        smallest gap to a solid along them (None: none in reach); `escape`: with the vortex
        round a solid that traps the TCP (raises PLANNER_STUCK if it still ends short)."""
        plan = await self.requests.plan(
            r.step, r.scene, tcp, delta_chi_m, local, r.nodes_m, r.next_clip, escape=escape
        )
        result = plan.result
        r.compute_s += plan.compute_s
        if result.outcome != "reached":
            end = result.goal_positions_m[-1] if len(result.goal_positions_m) else None
            if not near_enough(
                result.target_m, tcp.position_m, end, r.scene, self.requests.geometry, r.next_clip
            ):
                stuck = result.stuck_at_m
                where = "" if stuck is None else f" at {np.round(stuck, 3).tolist()} m"
                raise Abort(AbortReason.PLANNER_STUCK, f"{result.outcome}{where}")
            log.info(
                "the field's minimum lies short of O_T: moving there",
                extra={"outcome": result.outcome, "step": r.step},
            )
        r.planned.append(result.path_m)
        return plan.goals, result.clearance_m

    async def close(self, r: Route, touch: TouchParams, machine: Transitions) -> None:
        """Close in small steps until the pads feel the cable: that opening is D."""
        machine.goto(S.CLOSING)
        await self.link.gripper(self.s.closing_start_m, self.s.slide_force_n)
        opening = self.s.closing_start_m
        max_opening = self.requests.geometry.max_opening_m
        params = ClosingParams(max_opening_m=max_opening, start_opening_m=opening, touch=touch)
        start = await self.inputs.tcp()
        shifted = 0.0  # the TCP's shift along its y axis, onto the cable (closing.py)
        while True:
            frame = await self.inputs.new_frames(3)
            decision = closing_step(opening, frame.forces_n, params, shifted)
            if decision.outcome is ClosingOutcome.DONE:
                r.opening_d_m = decision.opening_m
                break
            if decision.outcome is ClosingOutcome.FAILED:
                raise Abort(AbortReason.CLOSING_FAILED, decision.reason)
            if decision.outcome is ClosingOutcome.SHIFT:
                shifted += decision.shift_m
                onto = TcpPose(start.position_m + shifted * start.y_axis, start.quat_wxyz)
                await self.link.move([onto], self.s.approach_speed_m_s, "centre on the cable")
                continue
            opening = decision.opening_m
            await self.link.gripper(opening, self.s.slide_force_n)
        log.info("found D", extra={"opening_m": r.opening_d_m, "shifted_m": shifted})
