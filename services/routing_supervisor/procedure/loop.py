"""The routing loop of the paper's Figure 6 step by step: the only code that changes a `Route`.

Close on the cable at c_1 and find D; then repeat sense (α, q, γ) → align → estimate S_F →
plan on the potential field → move → integrate ΔS, until the grasp point before the next
clip is near; then grasp, run the scripted clipping skill, reopen to D past the clip, and
go on until c_{N−1} is clipped. With `strategy="local-only"` it follows the local shape
straight ahead, with no S_F and no field. A lost cable and a missed insertion are
recovered from (`recover.py`) instead of ending the route, within their budgets.
"""

from __future__ import annotations

import asyncio
import logging

import numpy as np

from services.routing_supervisor.alignment import align, aligned, compensate_q
from services.routing_supervisor.inputs import Inputs
from services.routing_supervisor.lookahead import lookahead
from services.routing_supervisor.machine import RoutingState
from services.routing_supervisor.pose import TcpPose
from services.routing_supervisor.procedure.actions import Actions
from services.routing_supervisor.procedure.recover import Recover
from services.routing_supervisor.recovery import recovery_for
from services.routing_supervisor.requests import Requests
from services.routing_supervisor.robot_link import RobotLink
from services.routing_supervisor.route import (
    UP,
    Abort,
    Route,
    horizontal,
    lookahead_gamma,
    slid_m,
    trusted,
)
from services.routing_supervisor.settings import Settings
from services.routing_supervisor.skill import ClipSkill
from services.routing_supervisor.summary import route_summary
from services.routing_supervisor.touch import LocalShape, TouchParams, TouchStatus
from services.routing_supervisor.transitions import Transitions
from shared import keys
from shared.abort_reasons import AbortReason, RecoveryKind
from shared.messages import (
    CollisionEvent,
    LocalShapeEstimate,
    RouteStart,
    RouteSummary,
    SceneAnnouncement,
    SolidKind,
)
from shared.runtime import ServiceContext

log = logging.getLogger("cableroute.routing_supervisor")
S = RoutingState
_REACHED_TOLERANCE_M = 0.004
_Q_RESENSE_M = 0.002
_WAIT_FOR_SERVICES_S = 30.0
_ABOVE_M = 0.05  # the approach comes down, and the end lifts, this far


class Procedure:
    """Runs one route at a time through the machine's states."""

    def __init__(
        self,
        ctx: ServiceContext,
        settings: Settings,
        machine: Transitions,
        inputs: Inputs,
        link: RobotLink,
        requests: Requests,
    ) -> None:
        self.ctx = ctx
        self.s = settings
        self.machine = machine
        self.inputs = inputs
        self.link = link
        self.act = Actions(settings, inputs, link, requests)
        self.recover = Recover(settings, inputs, link, self.act, machine)
        self.skill = ClipSkill(settings, inputs, link)
        self.route: Route | None = None
        self._scene_key = keys.topic("routing.scene").key(settings.cell)
        self._summary_key = keys.topic("routing.summary").key(settings.cell)

    async def run_route(self, start: RouteStart) -> RouteSummary:
        """One whole route; always ends in a summary."""
        scene = start.scene
        r = Route(
            start.route_id,
            start.strategy,
            scene,
            clipped=[0, len(scene.clips) - 1],
            recovery=start.recovery,
        )
        self.route = r
        self.machine.begin(r)
        self.inputs.uses_field = r.uses_field
        self.link.begin_route()
        self.ctx.bus.publish(
            self._scene_key, SceneAnnouncement(scene=scene, route_id=start.route_id)
        )
        abort: Abort | None = None
        try:
            await self._route(r)
        except Abort as raised:
            abort = raised
        except asyncio.CancelledError:
            abort = self.link.take_pending_abort()
            if abort is None:
                raise
        finally:
            self.link.end_route()
        reason = "" if abort is None else str(abort)
        if abort is not None:
            self.link.halt(reason)
            self.machine.aborted(reason)
        self.machine.publish_status("routed" if abort is None else "aborted", reason)
        link = self.link
        summary = route_summary(
            r, abort, link.motion_s, link.executed_path_m(), link.executed_phases()
        )
        self.ctx.bus.publish(self._summary_key, summary)
        return summary

    def collided(self, event: CollisionEvent) -> Abort | None:
        """The abort a reported touch calls for (None: no route, or the clip being filled)."""
        r = self.route
        if r is None or not self.machine.running:
            return None
        solid = f"{event.solid} {event.solid_index + 1}"
        if event.solid is SolidKind.CLIP and event.solid_index == r.expected_clip:
            log.info("expected contact during clipping", extra={"solid": solid})
            return None
        r.collisions += 1
        return Abort(
            AbortReason.COLLISION,
            f"{event.body} touched {solid} at {np.round(event.position_m, 3).tolist()} m",
        )

    # ------------------------------------------------------------------ start and end
    async def _route(self, r: Route) -> None:
        touch = TouchParams(cable_radius_m=r.scene.cable.outer_diameter_m / 2)
        self.machine.goto(S.WAITING)
        await self.inputs.wait_present(_WAIT_FOR_SERVICES_S)
        await self.inputs.fresh(self.inputs.robot, "robot state")
        await self.inputs.fresh(self.inputs.tactile, "tactile frames")
        await self._approach(r)
        await self.act.close(r, touch, self.machine)
        while not r.routed:
            try:
                await self._step(r, touch)
            except Abort as abort:
                await self._recover(r, abort)
        # Done: let go of the cable and lift clear.
        await self.link.gripper(self.s.approach_opening_m, self.s.slide_force_n)
        tcp = await self.inputs.tcp()
        up = TcpPose(tcp.position_m + _ABOVE_M * UP, tcp.quat_wxyz)
        await self.link.move([up], self.s.approach_speed_m_s, "lift clear")
        self.machine.goto(S.ROUTED)

    async def _approach(self, r: Route) -> None:
        """To the cable just past c_1, gripper open."""
        self.machine.goto(S.APPROACHING)
        c1 = r.scene.clips[0]
        r.sbar_m = self.s.start_arc_m
        if r.uses_field:
            curve = await self.act.estimate(r, None)
            arc0 = curve.closest_arc(np.asarray(c1.position_m)) + r.sbar_m
            point, tangent = curve.point(arc0), horizontal(curve.tangent(arc0))
        else:
            tangent = np.array(c1.axis)
            point = np.asarray(c1.position_m) + r.sbar_m * tangent
        grip_pose = TcpPose.from_axes(point, tangent, UP)
        above = TcpPose(point + _ABOVE_M * UP, grip_pose.quat_wxyz)
        await self.link.gripper(self.s.approach_opening_m, self.s.slide_force_n)
        await self.link.move([above, grip_pose], self.s.approach_speed_m_s, "approach")

    async def _recover(self, r: Route, abort: Abort) -> None:
        """Recover from `abort` back into the loop, trying again while the budget lasts;
        re-raise what no recovery is for."""
        while True:
            kind = recovery_for(abort.reason, r.recovery, r.uses_field)
            if kind is None:
                raise abort
            self.recover.enter(r, kind, abort)
            try:
                if kind is RecoveryKind.MISSED_INSERTION:
                    await self.recover.back_off(r)
                    clip = r.scene.clips[r.next_clip - 1]
                    before = self.act.grasp_before_m(r) + self.s.final_slide_m
                    await self.recover.reacquire(r, kind, (clip.arc_to_next_m or 0.0) - before)
                else:
                    await self.recover.reacquire(r, kind, r.sbar_m)
                return
            except Abort as again:
                abort = again

    # ------------------------------------------------------------------ one step
    async def _step(self, r: Route, touch: TouchParams) -> None:
        """Sense, align, estimate, plan, move; or clip once the grasp point is near."""
        scene = r.scene
        speed = scene.planner.motion.speed_limit_m_s
        kept = r.near_solid  # past a solid the pads sense with the fingers still kept at D
        self.machine.goto(S.SENSING, "fingers kept at D" if kept else "")
        await self.act.at_d(r, keep=kept)
        local = await self.act.sense(r, touch)
        clip = scene.clips[r.next_clip - 1]
        remaining = (clip.arc_to_next_m or 0.0) - self.act.grasp_before_m(r) - r.sbar_m
        tcp = await self.inputs.tcp()
        if not aligned(local):
            tcp, local = await self._align(r, tcp, local, touch)
        if remaining <= self.s.final_slide_m:
            await self._clip(r, tcp, remaining)
            return
        sure = trusted(local, touch, kept=kept)
        gamma = lookahead_gamma(local, kept)
        la = lookahead(sure.alpha_rad, sure.q_m, gamma, remaining, scene.planner.lookahead)
        r.lookahead_m = la.delta_chi_m
        r.step += 1
        if r.step > scene.planner.motion.max_steps:
            raise Abort(AbortReason.STEP_BUDGET, f"{r.step - 1} steps")
        if r.uses_field:
            self.machine.goto(S.ESTIMATING)
            tcp = await self.inputs.tcp()
            await self.act.estimate(r, tcp)
            self.machine.goto(S.PLANNING, f"Δχ {la.delta_chi_m * 1000:.1f} mm")
            local_msg = LocalShapeEstimate(
                alpha_rad=local.alpha_rad, q_m=local.q_m, gamma_rad=local.gamma_rad
            )
            goals, clearance = await self.recover.planned_step(r, tcp, la.delta_chi_m, local_msg)
            # A step past a solid, the sensing and aligning after it and the step after
            # keep the fingers at D (docs/routing-supervisor.md, fingers at D).
            past = clearance is not None and clearance < self.s.past_solid_within_m
            keep = past or r.near_solid
            r.near_solid = past
        else:
            self.machine.goto(S.PLANNING, f"Δχ {la.delta_chi_m * 1000:.1f} mm, local only")
            goals = [TcpPose(tcp.position_m + la.delta_chi_m * tcp.x_axis, tcp.quat_wxyz)]
            r.planned.append(np.array([tcp.position_m, goals[0].position_m]))
            keep = False
        self.machine.goto(S.MOVING, "past a solid: fingers kept at D" if keep else "")
        await self.act.at_d(r, keep=keep)
        r.sbar_m += slid_m(*await self.link.move(goals, speed, f"step {r.step}"))

    async def _align(
        self, r: Route, tcp: TcpPose, local: LocalShape, touch: TouchParams
    ) -> tuple[TcpPose, LocalShape]:
        """Compensate q, then α and γ; the aligned pose and the reading to plan from."""
        speed = r.scene.planner.motion.speed_limit_m_s
        self.machine.goto(
            S.ALIGNING,
            f"α {np.degrees(local.alpha_rad):.1f}°, "
            f"q {local.q_m * 1000:.1f} mm, γ {np.degrees(local.gamma_rad):.1f}°",
        )
        sensed = local
        if abs(local.q_m) > _Q_RESENSE_M:
            # q first (a translation); α and γ are read again with the cable centred,
            # since the pads see the cable's direction poorly near their edge.
            await self.act.at_d(r, keep=r.near_solid)
            await self.link.move([compensate_q(tcp, local.q_m)], speed, "align q")
            local = await self.act.sense(r, touch)
            tcp = await self.inputs.tcp()
        tcp = align(tcp, trusted(local, touch, kept=r.near_solid))
        await self.act.at_d(r, keep=r.near_solid)
        await self.link.move([tcp], speed, "align")
        return tcp, (sensed if abs(sensed.q_m) > abs(local.q_m) else local)

    # ------------------------------------------------------------------ clipping
    async def _clip(self, r: Route, tcp: TcpPose, remaining_m: float) -> None:
        """Slide the last `remaining_m` to the grasp point, grasp, insert the stretch ahead
        into the next clip with the scripted skill, reopen to D past the clip and feel that
        the cable is there."""
        clip_index = r.next_clip
        clip = r.scene.clips[clip_index]
        if remaining_m > _REACHED_TOLERANCE_M:
            # The sensed cable's direction, no field: the clip's repulsion would keep the
            # TCP out of the last centimetres.
            self.machine.goto(S.FINAL_SLIDE, f"{remaining_m * 1000:.1f} mm to the grasp point")
            to = TcpPose(tcp.position_m + remaining_m * tcp.x_axis, tcp.quat_wxyz)
            speed = r.scene.planner.motion.speed_limit_m_s
            r.sbar_m += slid_m(*await self.link.move([to], speed, "final slide"))
        self.machine.goto(S.GRASPING, f"ΔS {r.sbar_m * 1000:.0f} mm at clip {clip_index + 1}")
        await self.link.gripper(0.0, self.s.grasp_force_n)  # close fully: the force limit grips
        self.machine.goto(S.CLIPPING, f"clip {clip_index + 1}")
        r.expected_clip = clip_index
        missed = r.recoveries.used(RecoveryKind.MISSED_INSERTION, clip_index)
        x_axis = await self.skill.insert(clip, r.opening_d_m, self.act.grasp_before_m(r), missed)
        self.machine.goto(S.REOPENING)
        # Let go as wide as the gripper opens, then over the clip to past it, down on the
        # cable and close to D (docs/routing-supervisor.md, reopening).
        await self.link.gripper(self.act.requests.geometry.max_opening_m, self.s.slide_force_n)
        tcp = await self.inputs.tcp()
        curve = None
        if r.uses_field:
            r.nodes_m = None  # held differently now: a warm start found a buckled shape
            try:
                curve = await self.act.estimate(r, None, also_clipped=(clip_index,))
            except Abort as pulled:
                if pulled.reason is not AbortReason.CABLE_PULLED_OUT:
                    raise
                raise Abort(
                    pulled.reason,
                    f"{pulled.detail} with the cable at rest in it: no motion of the gripper "
                    "changes that",
                ) from None
        await self.skill.regrasp(clip, tcp, x_axis, curve, r.opening_d_m)
        r.expected_clip = None
        touch = TouchParams(cable_radius_m=r.scene.cable.outer_diameter_m / 2)
        if (await self.act.feel(r, touch)).status is TouchStatus.LOST:
            raise Abort(
                AbortReason.INSERTION_MISSED,
                f"no cable beside clip {clip_index + 1} after inserting it: the clip did not "
                "take it",
            )
        r.clipped.append(clip_index)
        r.next_clip += 1
        r.sbar_m = self.s.clear_after_clip_m
        r.near_solid = False
