"""The recoveries as moves of the robot: escape a local minimum, plan a shorter step when
one would over-pull a clip, back off a missed clip, find a lost cable again.

Each is entered through `RecoveryLog.enter` (its budget per clip approached), logged as
the machine's transitions and as a `recovery` RoutingEvent, and ends either back in the
loop (`came_back`) or with the named cause `RECOVERY_GIVES_UP` gives it
(docs/recovery.md).
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np

from services.routing_supervisor.inputs import Inputs
from services.routing_supervisor.machine import RoutingState
from services.routing_supervisor.pose import TcpPose
from services.routing_supervisor.procedure.actions import Actions
from services.routing_supervisor.recovery import (
    Budget,
    clear_arc_m,
    descent_gap_m,
    search_offsets_m,
    travel_height_m,
)
from services.routing_supervisor.robot_link import RobotLink
from services.routing_supervisor.route import (
    UP,
    Abort,
    Route,
    check_retention,
    consistent_sbar,
    horizontal,
)
from services.routing_supervisor.settings import Settings
from services.routing_supervisor.touch import TouchParams
from services.routing_supervisor.transitions import Transitions
from shared.abort_reasons import RECOVERY_GIVES_UP, AbortReason, RecoveryKind
from shared.curve import CableCurve
from shared.messages import LocalShapeEstimate

log = logging.getLogger("cableroute.routing_supervisor")
S = RoutingState
K = RecoveryKind


class Recover:
    """The recoveries of the route running, with the settings' budgets."""

    def __init__(
        self,
        settings: Settings,
        inputs: Inputs,
        link: RobotLink,
        act: Actions,
        machine: Transitions,
    ) -> None:
        self.s = settings
        self.inputs = inputs
        self.link = link
        self.act = act
        self.machine = machine
        s = settings
        self.budgets = {
            K.ESCAPE: Budget(s.escape_tries, s.recovery_time_s),
            K.MISSED_INSERTION: Budget(s.insertion_tries - 1, s.recovery_time_s),
            K.CABLE_LOST: Budget(s.reacquire_tries, s.recovery_time_s),
            K.OVER_PULL: Budget(s.shorter_step_tries, s.recovery_time_s),
        }

    def enter(self, r: Route, kind: RecoveryKind, why: Abort) -> None:
        """Enter a recovery of `kind` for `why`, or end the route if its budget is spent."""
        if not r.recoveries.enter(kind, r.next_clip, self.budgets[kind]):
            used = r.recoveries.used(kind, r.next_clip)
            raise Abort(
                RECOVERY_GIVES_UP[kind],
                f"{why.detail} ({used} {kind} recoveries towards clip {r.next_clip + 1} spent)",
            )
        self.machine.recovery(kind, why.detail)

    # ------------------------------------------------------------------ planning
    async def planned_step(
        self, r: Route, tcp: TcpPose, delta_chi_m: float, local: LocalShapeEstimate
    ) -> tuple[list[TcpPose], float | None]:
        """The plan of one step (`Actions.plan`); with recovery on, out of a local minimum
        with the vortex, and shortened (Δχ halved) while S_F predicts its end would pull a
        clip past its retention."""
        escaping = False
        halvings = 0
        while True:
            try:
                goals, clearance = await self.act.plan(r, tcp, delta_chi_m, local, escaping)
            except Abort as stuck:
                if stuck.reason is not AbortReason.PLANNER_STUCK or not r.recovery:
                    raise
                if escaping:
                    raise Abort(stuck.reason, f"{stuck.detail}, the vortex too") from None
                self.enter(r, K.ESCAPE, stuck)
                self.machine.goto(S.ESCAPING, stuck.detail)
                escaping = True
                continue
            pull = await self._over_pull(r, tcp, goals[-1]) if r.recovery else None
            if pull is None:
                if escaping:
                    r.recoveries.came_back(K.ESCAPE)
                if halvings:
                    r.recoveries.came_back(K.OVER_PULL)
                return goals, clearance
            if halvings == 0:
                self.enter(r, K.OVER_PULL, pull)
            elif halvings >= self.s.shorter_step_tries:
                raise Abort(pull.reason, f"{pull.detail}, at Δχ {delta_chi_m * 1000:.1f} mm too")
            halvings += 1
            delta_chi_m *= 0.5
            self.machine.goto(S.REPLANNING, f"Δχ {delta_chi_m * 1000:.1f} mm: {pull.detail}")

    async def _over_pull(self, r: Route, tcp: TcpPose, end: TcpPose) -> Abort | None:
        """The over-pull S_F predicts with the TCP at `end` (None: none)."""
        slid = float(np.linalg.norm(end.position_m - tcp.position_m))
        ahead = dataclasses.replace(r, sbar_m=r.sbar_m + slid)
        try:
            sbar = consistent_sbar(ahead, end.position_m)
        except Abort:
            return None  # the plan's end is off the cable's reach: the next estimate says so
        est = await self.act.requests.estimate(
            r.step, r.scene, tuple(sorted(r.clipped)), end, sbar, r.nodes_m
        )
        try:
            check_retention(r.scene, est.shape.clipped, est.shape.clip_forces_n)
        except Abort as pull:
            return pull
        return None

    # ------------------------------------------------------------------ the cable again
    async def back_off(self, r: Route) -> None:
        """Fingers open as wide as they go, straight up clear of every solid."""
        self.machine.goto(S.BACKING_OFF)
        geometry = self.act.requests.geometry
        await self.link.gripper(geometry.max_opening_m, self.s.slide_force_n)
        tcp = await self.inputs.tcp()
        stack = geometry.stack(geometry.max_opening_m)
        z = travel_height_m(
            r.scene.solids(), stack, self.s.travel_clearance_m, float(tcp.position_m[2])
        )
        up = TcpPose(np.array([*tcp.position_m[:2], z]), tcp.quat_wxyz)
        await self.link.move([up], self.s.approach_speed_m_s, "back off the clip")

    async def reacquire(self, r: Route, kind: RecoveryKind, wanted_sbar_m: float) -> None:
        """Find the cable where S_F (no gripper) puts it nearest ΔS = `wanted_sbar_m` with a
        clear descent, go there over every solid and close on it, searching across it;
        ΔS and D as found. Raises CABLE_LOST when no closing there finds it."""
        self.machine.goto(S.REACQUIRING, f"{kind}: ΔS {wanted_sbar_m * 1000:.0f} mm")
        started_s = self.inputs.now()
        r.nodes_m = None  # held differently now: a warm start would keep the old hold
        curve = await self.act.estimate(r, None)
        last = r.scene.clips[r.next_clip - 1]
        arc_last = curve.closest_arc(np.asarray(last.position_m))
        arc = self._clear_arc(r, curve, arc_last, wanted_sbar_m)
        point, tangent = curve.point(arc), horizontal(curve.tangent(arc))
        grasp = TcpPose.from_axes(point, tangent, UP)
        geometry = self.act.requests.geometry
        opening = self.s.approach_opening_m
        await self.link.gripper(opening, self.s.slide_force_n)
        tcp = await self.inputs.tcp()
        stack = geometry.stack(opening)
        solids = r.scene.solids()
        z = travel_height_m(
            solids, stack, self.s.travel_clearance_m, float(tcp.position_m[2]), float(point[2])
        )
        up = TcpPose(np.array([*tcp.position_m[:2], z]), tcp.quat_wxyz)
        over = TcpPose(np.array([*point[:2], z]), grasp.quat_wxyz)
        await self.link.move([up, over, grasp], self.s.approach_speed_m_s, "to the cable")
        touch = TouchParams(cable_radius_m=r.scene.cable.outer_diameter_m / 2)
        hop = geometry.pad_height_m + r.scene.cable.outer_diameter_m
        offsets = search_offsets_m(opening, r.scene.cable.outer_diameter_m)
        for i, offset in enumerate(offsets):
            if self.inputs.now() - started_s > self.s.recovery_time_s:
                break
            at = grasp.position_m + offset * grasp.y_axis
            if i > 0:
                if descent_gap_m(at, solids, stack) < self.s.travel_clearance_m:
                    continue
                self.machine.goto(S.REACQUIRING, f"searching {offset * 1000:+.0f} mm across")
                await self.link.gripper(opening, self.s.slide_force_n)
                lifted = await self.inputs.tcp()
                poses = [
                    TcpPose(lifted.position_m + hop * UP, grasp.quat_wxyz),
                    TcpPose(at + hop * UP, grasp.quat_wxyz),
                    TcpPose(at, grasp.quat_wxyz),
                ]
                await self.link.move(poses, self.s.approach_speed_m_s, "search across the cable")
            try:
                await self.act.close(r, touch, self.machine)
            except Abort as missed:
                if missed.reason is not AbortReason.CLOSING_FAILED:
                    raise
                log.info("no cable where the closing searched", extra={"offset_m": offset})
                continue
            r.sbar_m = arc - arc_last
            r.near_solid = False
            r.recoveries.came_back(kind)
            return
        width = 2 * max(offsets) + r.scene.cable.outer_diameter_m
        raise Abort(
            AbortReason.CABLE_LOST,
            f"not found where S_F puts it (ΔS {(arc - arc_last) * 1000:.0f} mm), "
            f"searched {width * 1000:.0f} mm across",
        )

    def _clear_arc(
        self, r: Route, curve: CableCurve, arc_last_m: float, wanted_sbar_m: float
    ) -> float:
        """The arc nearest `wanted_sbar_m` past the last clip whose descent is clear."""
        clip = r.scene.clips[r.next_clip - 1]
        span = clip.arc_to_next_m or 0.0
        geometry = self.act.requests.geometry
        step = 0.5 * geometry.finger_width_m
        arcs = arc_last_m + np.arange(step, span, step)
        points = curve.point(arcs)
        stack = geometry.stack(self.s.approach_opening_m)
        solids = r.scene.solids()
        gaps = np.array([descent_gap_m(p, solids, stack) for p in points])
        arc = clear_arc_m(points, arcs, arc_last_m + wanted_sbar_m, self.s.travel_clearance_m, gaps)
        if arc is None:
            raise Abort(
                AbortReason.CABLE_LOST,
                f"no place between clips {r.next_clip} and {r.next_clip + 1} to close on it "
                "clear of every solid",
            )
        return arc
