"""The routing supervisor: the loop of the paper's Figure 6 over the real services.

It waits for a `RouteStart` on `routing_supervisor/cmd/start`, then runs the state machine
of `machine.py` (every transition published as a `RoutingEvent`):
close on the cable at c_1 and find D; then repeat sense (α, q, γ) → align → estimate S_F
→ plan on the potential field → move → integrate ΔS, until ΔS reaches the next clip; then
grasp, run the scripted clipping skill (approach pose, insertion pose, no field), add the
clip to the clipped set, reopen to D, and go on until c_{N−1} is clipped. It ends in
exactly one of ROUTED or ABORTED with a reason, published as a `RouteSummary`.

The fingers slide at D with the low `slide_force_n`, at which the pads sense; a step the
planner reports passing close to a solid (`past_solid_within_m`), the sensing and aligning
after it and the step after that keep them at D with `past_solid_force_n`, or the cable
pulled aside pushes the gripper open and the nearer finger into the solid (`at_d`).

It never sends a motion computed from data older than `max_data_age_s`: when the robot
state or the tactile frames are stale, or a service is missing, it HOLDs and resumes only
on fresh data (or aborts after `hold_timeout_s`). Collisions and operator stops abort at
once and halt the robot. With `strategy="local-only"` (the paper's ref. [3]) it follows
the local shape straight ahead, with no global shape and no field.
"""

from __future__ import annotations

import asyncio
import dataclasses
import logging
import time
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np

from services.routing_supervisor.alignment import align, aligned, compensate_q
from services.routing_supervisor.clipping import (
    ClippingParams,
    clipping_poses,
    clipping_x_axis,
    grasp_before_m,
)
from services.routing_supervisor.closing import ClosingOutcome, ClosingParams, closing_step
from services.routing_supervisor.lookahead import lookahead
from services.routing_supervisor.machine import RoutingState, allowed
from services.routing_supervisor.near_target import near_enough
from services.routing_supervisor.pose import TcpPose
from services.routing_supervisor.progress import travelled_along_cable_m
from services.routing_supervisor.retention import pulled_out
from services.routing_supervisor.settings import Settings
from services.routing_supervisor.touch import (
    LocalShape,
    TouchParams,
    TouchStatus,
    estimate_local_shape,
)
from services.routing_supervisor.waypoints import densify
from shared import keys
from shared.abort_reasons import AbortReason
from shared.arrays import F64Array
from shared.bus import Subscription
from shared.curve import CableCurve
from shared.errors import BusError, RequestError
from shared.messages import (
    CableShape,
    CollisionEvent,
    CommandStatus,
    GripperCommand,
    LocalShapeEstimate,
    Message,
    MotionOutcome,
    MotionRequest,
    PlanRequest,
    PlanResult,
    Pose,
    RobotState,
    RouteStart,
    RouteSummary,
    RoutingEvent,
    RoutingStatus,
    SceneAnnouncement,
    ShapeRequest,
    StopCommand,
    TactileFrame,
)
from shared.polyline import distance_to_polyline_m
from shared.runtime import ServiceContext, service_main
from shared.scene import Scene

log = logging.getLogger("cableroute.routing_supervisor")
M = TypeVar("M", bound=Message)
R = TypeVar("R", bound=Message)
S = RoutingState
_FINAL_COMMAND = {
    CommandStatus.COMPLETED,
    CommandStatus.REJECTED,
    CommandStatus.STOPPED,
    CommandStatus.FAULT,
}
_UP = np.array([0.0, 0.0, 1.0])
_REACHED_TOLERANCE_M = 0.004
_OVER_CLIP_M = 0.03  # TCP height above a clip point when moving over it, fingers open
_Q_RESENSE_M = 0.002
_OFF_CABLE_M = 0.005  # the estimator accepts a span taut within this
_MAX_GAMMA_TURN_RAD = np.radians(10.0)
# A motion stopped for one of these is held and resumed, not a failed route: the data went
# stale, a service went away, or the controller's command link timed out (and came back).
_TRANSIENT = ("stale", "deadman", "no fresh", "command link lost")


class Abort(Exception):  # noqa: N818 (it is the route's outcome, not a program error)
    """Ends a route as ABORTED with a reason and a detail."""

    def __init__(self, reason: AbortReason, detail: str) -> None:
        super().__init__(f"{reason.value}: {detail}")
        self.reason = reason
        self.detail = detail


@dataclass
class Route:
    """The bookkeeping of one route."""

    start: RouteStart
    scene: Scene
    state: RoutingState = S.IDLE
    clipped: list[int] = field(default_factory=list)
    next_clip: int = 1
    sbar_m: float = 0.0  # arc from the last clipped clip to the TCP
    opening_d_m: float = 0.0
    step: int = 0
    collisions: int = 0
    max_strain: float = 0.0
    compute_s: float = 0.0
    motion_s: float = 0.0
    lookahead_m: float | None = None
    nodes_m: F64Array | None = None
    planned: list[F64Array] = field(default_factory=list)
    expected_contact: str | None = None  # the clip the skill is inserting into
    near_solid: bool = False  # the last planned step passed close to a solid
    grip: tuple[float, float] | None = None  # the last gripper command (opening m, force N)


def _pose(state: RobotState) -> TcpPose:
    return TcpPose(state.tcp.position_m, state.tcp.orientation_wxyz)


def _slid_m(positions_m: F64Array, quats_wxyz: F64Array) -> float:
    """ΔS of an executed sliding motion: its chord (or its projection on x_E, if longer).

    A step is a few cm along a cable bent gently, so the chord is within a fraction of a
    percent of the arc; the length of the measured 250 Hz trace would add its noise, and
    the projection on x_E alone undercounts wherever the cable turns.
    """
    chord = float(np.linalg.norm(positions_m[-1] - positions_m[0]))
    return max(chord, travelled_along_cable_m(positions_m, quats_wxyz), 0.0)


def _trusted(local: LocalShape, touch: TouchParams, kept: bool = False) -> LocalShape:
    """The local shape with γ limited to what one alignment may turn.

    γ comes from the front/rear pressure imbalance between the pads; it saturates at the
    model's bound when the image does not fit it (a cable squeezed deep into soft pads), and
    a wrong γ turns the fingers off the cable. A saturated γ is not used, and one alignment
    turns by at most `_MAX_GAMMA_TURN_RAD`; the next sensing corrects the rest. Nor is a γ
    sensed with the fingers `kept` at D: its model assumes the constant sliding force.
    """
    gamma = local.gamma_rad
    if kept or abs(gamma) >= 0.9 * touch.gamma_max_rad:
        gamma = 0.0
    gamma = float(np.clip(gamma, -_MAX_GAMMA_TURN_RAD, _MAX_GAMMA_TURN_RAD))
    return dataclasses.replace(local, gamma_rad=gamma)


def _ahead_of(poses: list[TcpPose], tcp_m: F64Array) -> list[TcpPose]:
    """The goal poses still ahead of the TCP (the last one always stays)."""
    pts = np.array([p.position_m for p in poses])
    k = int(np.argmin(np.linalg.norm(pts - tcp_m, axis=1)))
    if k + 1 < len(poses) and float((tcp_m - pts[k]) @ (pts[k + 1] - pts[k])) > 0:
        k += 1
    return poses[k:]


def _horizontal(v: F64Array) -> F64Array:
    h = np.array([v[0], v[1], 0.0])
    out: F64Array = h / np.linalg.norm(h)
    return out


class Supervisor:
    """Runs routes; one at a time."""

    def __init__(self, ctx: ServiceContext, settings: Settings) -> None:
        self.ctx = ctx
        self.s = settings
        cell = settings.cell
        bus = ctx.bus
        self.cell = cell
        self.robot = bus.subscribe(
            keys.topic("robot.state").key(cell), RobotState, latest_only=True
        )
        self.trace_sub = bus.subscribe(
            keys.topic("robot.state").key(cell), RobotState, latest_only=False, depth=4096
        )
        self.tactile = bus.subscribe(
            keys.topic("tactile.frame").key(cell), TactileFrame, latest_only=True
        )
        self.outcomes = bus.subscribe(
            keys.topic("robot.outcome").key(cell), MotionOutcome, latest_only=False
        )
        self.collision_sub = bus.subscribe(
            keys.topic("robot.collision").key(cell), CollisionEvent, latest_only=False
        )
        self.stop_sub = bus.subscribe(
            keys.topic("robot.cmd.stop").key(cell), StopCommand, latest_only=False
        )
        self.starts = bus.subscribe(
            keys.topic("routing.cmd.start").key(cell), RouteStart, latest_only=False
        )
        self.presence = bus.watch_alive(keys.alive_all(cell))
        self.keys = {
            name: keys.topic(name).key(cell)
            for name in (
                "robot.cmd.motion",
                "robot.cmd.gripper",
                "robot.cmd.stop",
                "routing.status",
                "routing.event",
                "routing.summary",
                "routing.scene",
            )
        }
        self.route: Route | None = None
        self.task: asyncio.Task[RouteSummary] | None = None
        self.pending_abort: Abort | None = None
        self.command_id = 0
        self.trace_p: list[F64Array] = []
        self.trace_q: list[F64Array] = []
        self.tracing = False
        self.sensed: TactileFrame | None = None  # a reading no motion has acted on yet

    # ------------------------------------------------------------------ plumbing
    def goto(self, state: RoutingState, detail: str = "") -> None:
        """Take a transition of the machine, publish it."""
        r = self.route
        if r is None:
            raise RuntimeError("no route running")
        if not allowed(r.state, state):
            raise RuntimeError(f"transition {r.state} → {state} is not in the machine")
        self.ctx.bus.publish(
            self.keys["routing.event"],
            RoutingEvent(
                kind="transition",
                from_state=r.state.value,
                to_state=state.value,
                step=r.step,
                detail=detail,
            ),
        )
        log.info(
            "transition",
            extra={"from": r.state.value, "to": state.value, "step": r.step, "detail": detail},
        )
        r.state = state
        self.publish_status()

    def publish_status(self, outcome: str | None = None, reason: str = "") -> None:
        """The supervisor's state, for anyone watching."""
        r = self.route
        if r is None:
            return
        self.ctx.bus.publish(
            self.keys["routing.status"],
            RoutingStatus(
                state=r.state.value,
                strategy=r.start.strategy,
                next_clip=r.next_clip if r.next_clip < len(r.scene.clips) else None,
                clipped=tuple(sorted(r.clipped)),
                delta_s_m=max(r.sbar_m, 0.0),
                lookahead_m=r.lookahead_m,
                step=r.step,
                outcome=outcome,
                reason=reason,
            ),
            reliable=False,
        )

    def now(self) -> float:
        """Monotonic seconds."""
        return self.ctx.clock.monotonic()

    def needed_services(self) -> set[str]:
        """The liveliness keys a route needs."""
        names = [keys.ROBOT_GATEWAY, keys.TACTILE_GATEWAY]
        if self.s.require_recorder:
            names.append(keys.RECORDER)
        r = self.route
        if r is not None and r.start.strategy == "field":
            names += [keys.SHAPE_ESTIMATOR, keys.FIELD_PLANNER]
        return {keys.alive(self.cell, n) for n in names}

    async def fresh(self, sub: Subscription[M], what: str) -> M:
        """The newest sample of `sub` if fresh; else HOLD until it is, or abort."""
        msg = sub.fresh(self.now(), self.s.max_data_age_s)
        if msg is not None and self.needed_services() <= self.presence.alive:
            return msg
        r = self.route
        resume = r.state if r is not None else S.IDLE
        self.goto(S.HOLDING, f"waiting for fresh {what}")
        deadline = self.now() + self.s.hold_timeout_s
        while True:
            missing = self.needed_services() - self.presence.alive
            msg = sub.fresh(self.now(), self.s.max_data_age_s)
            if msg is not None and not missing:
                self.goto(resume, f"fresh {what} again")
                return msg
            if self.now() > deadline:
                gone = ", ".join(sorted(keys.service_of_alive_key(k) for k in missing))
                raise Abort(
                    AbortReason.SERVICE_MISSING, f"missing: {gone}" if missing else f"{what} stale"
                )
            wait = asyncio.ensure_future(sub.wait_received(sub.received + 1))
            try:
                await asyncio.wait({wait}, timeout=0.05)
            finally:
                wait.cancel()

    async def newer(self, sub: Subscription[M], what: str, count: int = 1) -> M:
        """`count` samples that arrive after now, the newest returned (HOLD while they do not
        come, abort past the timeout)."""
        target = sub.received + count
        wait = asyncio.ensure_future(sub.wait_received(target))
        try:
            done, _ = await asyncio.wait({wait}, timeout=self.s.guard_period_s * 5 * count)
            if not done:
                r = self.route
                resume = r.state if r is not None else S.IDLE
                self.goto(S.HOLDING, f"waiting for new {what}")
                done, _ = await asyncio.wait({wait}, timeout=self.s.hold_timeout_s)
                if not done:
                    raise Abort(AbortReason.SERVICE_MISSING, f"no new {what}")
                self.goto(resume, f"new {what} again")
        finally:
            wait.cancel()
        return await self.fresh(sub, what)

    async def new_frames(self, count: int) -> TactileFrame:
        """Wait for `count` tactile frames newer than now; the newest (fresh) one."""
        return await self.newer(self.tactile, "tactile frames", count)

    async def trace(self) -> None:
        """Record the executed TCP path while a route runs."""
        while True:
            state = await self.trace_sub.recv()
            if self.tracing:
                self.trace_p.append(state.tcp.position_m)
                self.trace_q.append(state.tcp.orientation_wxyz)

    async def watch_collisions(self) -> None:
        """Abort on any touch the skill does not expect."""
        while True:
            event = await self.collision_sub.recv()
            r = self.route
            if r is None or r.state in (S.IDLE, S.ROUTED, S.ABORTED):
                continue
            if r.expected_contact is not None and event.other == r.expected_contact:
                log.info("expected contact during clipping", extra={"other": event.other})
                continue
            r.collisions += 1
            self.abort_now(
                Abort(
                    AbortReason.COLLISION,
                    f"{event.body} touched {event.other} at "
                    f"{np.round(event.position_m, 3).tolist()} m",
                )
            )

    async def watch_stops(self) -> None:
        """An operator stop aborts the route."""
        while True:
            cmd = await self.stop_sub.recv()
            if cmd.source == keys.ROUTING_SUPERVISOR:
                continue
            self.abort_now(Abort(AbortReason.OPERATOR_STOP, f"{cmd.source}: {cmd.reason}"))

    def take_pending_abort(self) -> Abort | None:
        """The abort a watcher asked for, if any (cleared)."""
        pending, self.pending_abort = self.pending_abort, None
        return pending

    def abort_now(self, abort: Abort) -> None:
        """Abort the running route from a watcher.

        The abort is kept as well as the route's task cancelled: a cancellation can be lost
        (Python 3.11's `asyncio.wait_for` drops one that arrives in the turn of the loop its
        result does; the supervisor and the bus wait with `asyncio.timeout` instead, but a
        library may not), and `command` raises the kept abort before anything is sent.
        """
        if self.task is not None and not self.task.done() and self.pending_abort is None:
            self.pending_abort = abort
            self.task.cancel()

    def raise_pending_abort(self) -> None:
        """Raise (once) the abort a watcher asked for, if any."""
        pending = self.take_pending_abort()
        if pending is not None:
            raise pending

    def halt(self, reason: str, motion_id: int | None = None) -> None:
        """Tell the robot gateway to stop now (only motion `motion_id`, if given)."""
        self.ctx.bus.publish(
            self.keys["robot.cmd.stop"],
            StopCommand(reason=reason, source=keys.ROUTING_SUPERVISOR, motion_id=motion_id),
        )

    # ------------------------------------------------------------------ robot
    async def command(
        self, kind: str, msg: MotionRequest | GripperCommand, timeout_s: float
    ) -> MotionOutcome:
        """Send a command and wait for its final outcome.

        Nothing is sent once a watcher has aborted the route, and an abort that lands while
        the outcome is awaited ends the command with that abort.
        """
        self.raise_pending_abort()
        key = self.keys["robot.cmd.motion" if kind == "motion" else "robot.cmd.gripper"]
        self.ctx.bus.publish(key, msg)
        command_id = msg.motion_id if isinstance(msg, MotionRequest) else msg.command_id
        deadline = self.now() + timeout_s
        while True:
            left = deadline - self.now()
            if left <= 0:
                self.halt(f"{kind} {command_id} timed out")
                raise Abort(AbortReason.MOTION_FAILED, f"{kind} {command_id}: no outcome")
            if kind == "motion":
                self.guard_motion(command_id)
            try:
                # asyncio.timeout, not wait_for: on Python 3.11 wait_for drops a cancellation
                # that arrives in the turn of the loop its result does.
                async with asyncio.timeout(min(left, self.s.guard_period_s)):
                    out = await self.outcomes.recv()
            except TimeoutError:
                continue
            except asyncio.CancelledError:
                self.raise_pending_abort()
                raise
            if out.command_id == command_id and out.kind == kind and out.status in _FINAL_COMMAND:
                if out.status is not CommandStatus.COMPLETED:
                    # The gateway's outcome can arrive before the stop itself: an operator
                    # stop is an operator stop whichever message comes first.
                    stopped_by = out.reason.removeprefix("stop from ").partition(":")[0]
                    if (
                        out.reason.startswith("stop from ")
                        and stopped_by != keys.ROUTING_SUPERVISOR
                    ):
                        raise Abort(
                            AbortReason.OPERATOR_STOP, out.reason.removeprefix("stop from ")
                        )
                    raise Abort(
                        AbortReason.MOTION_FAILED,
                        f"{kind} {command_id} {out.status.value}: {out.reason}",
                    )
                return out

    def guard_motion(self, command_id: int) -> None:
        """While a motion runs: stop it the moment an input goes stale or a service goes.

        Raised as a transient abort (the detail says "stale"), so `move` holds and resumes
        the rest of the path once everything is back.
        """
        now = self.now()
        missing = self.needed_services() - self.presence.alive
        why = None
        if missing:
            gone = ", ".join(sorted(keys.service_of_alive_key(k) for k in missing))
            why = f"{gone} went away"
        elif self.robot.age_s(now) > self.s.max_data_age_s:
            why = f"robot state {self.robot.age_s(now):.2f} s old"
        elif self.tactile.age_s(now) > self.s.max_data_age_s:
            why = f"tactile frames {self.tactile.age_s(now):.2f} s old"
        if why is not None:
            self.halt(f"motion {command_id} held, stale: {why}", command_id)
            raise Abort(AbortReason.SERVICE_MISSING, f"stale while moving: {why}")

    async def move(
        self, poses: list[TcpPose] | tuple[TcpPose, ...], speed_m_s: float, what: str
    ) -> tuple[F64Array, F64Array]:
        """Execute linear moves through `poses`; the executed path (positions, quats).

        A motion stopped because the data went stale or a service went away (the robot
        gateway's deadman or silent driver, or this supervisor's own guard) is not a
        failure of the route: hold until everything is fresh again and send the rest of the
        path (at most `max_resumes` times) — but only if the TCP is still where the motion
        stopped: a robot that moved meanwhile (a restarted cell) ends the route.
        """
        start = len(self.trace_p)
        t0 = self.now()
        remaining = list(poses)
        held_at: F64Array | None = None
        for attempt in range(self.s.max_resumes + 1):
            await self.fresh(self.tactile, "tactile frames")  # the guard needs them too
            state = await self.fresh(self.robot, "robot state")
            if held_at is not None:
                # It may have coasted on along the path (a dead gateway: up to the
                # controller's link timeout), never off it.
                path = np.vstack([held_at, *(p.position_m for p in remaining)])
                off = distance_to_polyline_m(path, state.tcp.position_m)
                if off > self.s.resume_tolerance_m:
                    raise Abort(
                        AbortReason.MOTION_FAILED,
                        f"the TCP is {off * 1000:.0f} mm off the path it was held on: not resuming",
                    )
            remaining = _ahead_of(remaining, state.tcp.position_m)
            try:
                await self._move_once(remaining, speed_m_s, state)
                break
            except Abort as abort:
                transient = any(w in abort.detail for w in _TRANSIENT)
                if not transient or attempt == self.s.max_resumes:
                    raise
                seen = self.robot.last
                held_at = state.tcp.position_m if seen is None else seen.tcp.position_m
                log.warning(
                    "motion interrupted, resuming on fresh data",
                    extra={"what": what, "detail": abort.detail},
                )
                await self.newer(self.robot, "robot state")  # measured after the stop
        if self.route is not None:
            self.route.motion_s += self.now() - t0
        if len(self.trace_p) <= start:
            last = poses[-1]
            return last.position_m[None, :], last.quat_wxyz[None, :]
        return np.array(self.trace_p[start:]), np.array(self.trace_q[start:])

    async def _move_once(self, poses: list[TcpPose], speed_m_s: float, state: RobotState) -> None:
        self.command_id += 1
        positions, quats = densify(
            state.tcp.position_m,
            state.tcp.orientation_wxyz,
            np.array([p.position_m for p in poses]),
            np.array([p.quat_wxyz for p in poses]),
            self.s.waypoint_spacing_m,
        )
        length = float(
            np.linalg.norm(
                np.diff(np.vstack([state.tcp.position_m, positions]), axis=0), axis=1
            ).sum()
        )
        sensed, self.sensed = self.sensed, None
        req = MotionRequest(
            motion_id=self.command_id,
            positions_m=positions,
            orientations_wxyz=quats,
            speed_limit_m_s=speed_m_s,
            data_stamp_ns=state.stamp_ns,
            tactile_seq=None if sensed is None else sensed.seq,
        )
        timeout = length / speed_m_s + 2.0 + self.s.motion_timeout_margin_s
        await self.command("motion", req, timeout)

    async def gripper(self, opening_m: float, force_n: float) -> None:
        """Move the fingers and wait until they stop."""
        if self.route is not None:
            self.route.grip = None  # unknown until the command has completed
        self.command_id += 1
        await self.command(
            "gripper",
            GripperCommand(command_id=self.command_id, opening_m=opening_m, max_force_n=force_n),
            timeout_s=5.0,
        )
        if self.route is not None:
            self.route.grip = (opening_m, force_n)

    async def at_d(self, r: Route, keep: bool) -> None:
        """The fingers at D: with the sliding force, or kept there with `past_solid_force_n`
        past a solid (the cable pulled aside pushes the gripper open at the sliding force).
        No command when the fingers already are so."""
        force = self.s.past_solid_force_n if keep else self.s.slide_force_n
        if r.grip != (r.opening_d_m, force):
            await self.gripper(r.opening_d_m, force)

    # ------------------------------------------------------------------ services
    async def estimate(
        self, r: Route, tcp: TcpPose | None, also_clipped: tuple[int, ...] = ()
    ) -> CableCurve:
        """S_F from the shape estimator (and the checks its reactions allow), the cable held
        by the route's clipped clips and `also_clipped` (one just filled, not yet counted)."""
        if tcp is not None:
            r.sbar_m = self._consistent_sbar(r, tcp)
        t0 = time.perf_counter()
        req = ShapeRequest(
            request_id=r.step,
            scene=r.scene,
            clipped=tuple(sorted({*r.clipped, *also_clipped})),
            tcp=None if tcp is None else Pose.of(tcp.position_m, tcp.quat_wxyz),
            tcp_arc_m=None if tcp is None else r.sbar_m,
            warm_start_m=r.nodes_m,  # the previous estimate: a few Newton steps, not twenty
        )
        key = keys.query("shape.request").key(self.cell)
        try:
            try:
                shape = await self.ask(key, req, CableShape)
            except RequestError as exc:
                if req.warm_start_m is None or "converge" not in exc.detail:
                    raise
                log.info("warm-started estimate did not converge: solving cold")
                cold = req.model_copy(update={"warm_start_m": None})
                shape = await self.ask(key, cold, CableShape)
        except RequestError as exc:
            raise Abort(AbortReason.IMPOSSIBLE, f"shape estimate: {exc.detail}") from None
        except BusError as exc:
            raise Abort(AbortReason.SERVICE_MISSING, f"shape estimator: {exc}") from None
        r.compute_s += time.perf_counter() - t0
        r.max_strain = max(r.max_strain, shape.max_bending_strain)
        r.nodes_m = shape.nodes_m
        out = pulled_out(r.scene, shape.clipped, shape.clip_forces_n)
        if out is not None:
            raise Abort(
                AbortReason.CABLE_PULLED_OUT,
                f"clip {out.clip_index + 1} would be pulled up with {out.pull_n:.2f} N > "
                f"its {out.retention_n:.2f} N",
            )
        return CableCurve(shape.nodes_m)

    async def ask(self, key: str, req: Message, model: type[R], attempts: int = 3) -> R:
        """A request; if it gets no reply (its service killed or restarting), hold until
        every service is back and ask again, with a short backoff (the liveliness of a
        service killed mid-request can take a moment to go)."""
        for attempt in range(1, attempts):
            try:
                return await self.ctx.bus.request(
                    key, req, model, timeout_s=self.s.request_timeout_s
                )
            except BusError as exc:
                log.warning("no reply, holding to ask again", extra={"key": key, "error": str(exc)})
                await asyncio.sleep(0.1 * attempt)
                await self.fresh(self.robot, "services")
        return await self.ctx.bus.request(key, req, model, timeout_s=self.s.request_timeout_s)

    def _consistent_sbar(self, r: Route, tcp: TcpPose) -> float:
        """s̄ kept within what the geometry allows.

        ΔS is integrated from motions and drifts; the cable between two holders is at
        least as long as their distance. So s̄ ≥ |p_E − p_last| and the rest of the arc to
        the next clipped clip ≥ |p_E − p_next| (with a millimetre to spare on that side,
        which is long). No spare on the near side: just after a clipping the gripper closes
        a few cm from the clip on its axis, and a millimetre too much on a stretch that short
        is a straight tube squeezed 5 % shorter (the estimate then pulled 57 N on the clip).
        If no s̄ fits, the TCP is not on the cable any more.
        """
        clips = r.scene.clips
        last = r.next_clip - 1
        following = min(c for c in r.clipped if c > last)
        span = sum(clips[k].arc_to_next_m or 0.0 for k in range(last, following))
        lower = float(np.linalg.norm(tcp.position_m - np.asarray(clips[last].position_m)))
        upper = span - float(
            np.linalg.norm(tcp.position_m - np.asarray(clips[following].position_m))
        )
        spare = 0.001
        if lower > upper + _OFF_CABLE_M:
            raise Abort(
                AbortReason.CABLE_LOST,
                f"the TCP is {(lower - upper) * 1000:.1f} mm off any place the cable can be",
            )
        if lower > upper - spare:
            fitted = 0.5 * (lower + upper)  # taut on both sides: the only place left
        else:
            fitted = float(np.clip(r.sbar_m, lower, upper - spare))
        if abs(fitted - r.sbar_m) > 0.002:
            log.info(
                "ΔS corrected by the geometry",
                extra={"from_m": round(r.sbar_m, 4), "to_m": round(fitted, 4)},
            )
        return fitted

    async def plan(
        self, r: Route, tcp: TcpPose, delta_chi_m: float, local: LocalShapeEstimate
    ) -> tuple[list[TcpPose], float | None]:
        """The goal poses of one step on the potential field towards the next clip, and
        the planned fingers' smallest gap to a solid along them (None: none in reach)."""
        t0 = time.perf_counter()
        req = PlanRequest(
            request_id=r.step,
            scene=r.scene,
            tcp=Pose.of(tcp.position_m, tcp.quat_wxyz),
            lookahead_m=delta_chi_m,
            local=local,
            shape_nodes_m=r.nodes_m,
            field=r.scene.planner.field,
            gripper=r.scene.planner.gripper,
            approach_clip=r.next_clip,
        )
        try:
            result = await self.ask(keys.query("plan.request").key(self.cell), req, PlanResult)
        except RequestError as exc:
            raise Abort(AbortReason.IMPOSSIBLE, f"plan: {exc.detail}") from None
        except BusError as exc:
            raise Abort(AbortReason.SERVICE_MISSING, f"field planner: {exc}") from None
        r.compute_s += time.perf_counter() - t0
        end = result.goal_positions_m[-1] if len(result.goal_positions_m) else None
        if result.outcome != "reached" and near_enough(
            result.target_m, tcp.position_m, end, r.scene, r.next_clip
        ):
            log.info(
                "the field's minimum lies short of O_T: moving there",
                extra={"outcome": result.outcome, "step": r.step},
            )
        elif result.outcome != "reached":
            where = (
                ""
                if result.stuck_at_m is None
                else (f" at {np.round(result.stuck_at_m, 3).tolist()} m")
            )
            raise Abort(AbortReason.PLANNER_STUCK, f"{result.outcome}{where}")
        r.planned.append(result.path_m)
        goals = [
            TcpPose(p, q)
            for p, q in zip(result.goal_positions_m, result.goal_orientations_wxyz, strict=True)
        ]
        return goals, result.clearance_m

    # ------------------------------------------------------------------ the loop
    async def run_route(self, start: RouteStart) -> RouteSummary:
        """One whole route; always ends in a summary."""
        scene = start.scene
        r = Route(start=start, scene=scene, clipped=[0, len(scene.clips) - 1])
        self.route = r
        self.pending_abort = None
        self.sensed = None
        self.trace_p.clear()
        self.trace_q.clear()
        self.tracing = True
        self.ctx.bus.publish(
            self.keys["routing.scene"], SceneAnnouncement(scene=scene, route_id=start.route_id)
        )
        outcome, reason, cause = "routed", "", None
        try:
            await self._route(r)
        except Abort as abort:
            outcome, reason, cause = "aborted", str(abort), abort.reason
        except asyncio.CancelledError:
            pending = self.take_pending_abort()
            if pending is None:
                raise
            outcome, reason, cause = "aborted", str(pending), pending.reason
        finally:
            self.tracing = False
        if outcome == "aborted":
            self.halt(reason)
            r.state = S.ABORTED
            self.ctx.bus.publish(
                self.keys["routing.event"],
                RoutingEvent(kind="abort", to_state=S.ABORTED.value, step=r.step, detail=reason),
            )
            log.warning("route aborted", extra={"reason": reason})
        self.publish_status(outcome, reason)
        trace = np.array(self.trace_p[::5]) if self.trace_p else np.zeros((0, 3))
        summary = RouteSummary(
            route_id=start.route_id,
            outcome="routed" if outcome == "routed" else "aborted",
            cause=cause,
            reason=reason,
            clips_inserted=tuple(i + 1 for i in sorted(r.clipped) if 0 < i < len(scene.clips) - 1),
            collisions=r.collisions,
            max_bending_strain=r.max_strain,
            steps=r.step,
            compute_s=r.compute_s,
            motion_s=r.motion_s,
            executed_path_m=trace,
            planned_paths_m=tuple(r.planned),
        )
        self.ctx.bus.publish(self.keys["routing.summary"], summary)
        return summary

    async def _route(self, r: Route) -> None:
        touch = TouchParams(cable_radius_m=r.scene.cable.outer_diameter_m / 2)
        await self._wait(r)
        await self._approach(r)
        await self._close(r, touch)
        while r.next_clip < len(r.scene.clips) - 1:
            await self._step(r, touch)
        # Done: let go of the cable and lift clear.
        await self.gripper(self.s.approach_opening_m, self.s.slide_force_n)
        state = await self.fresh(self.robot, "robot state")
        up = TcpPose(state.tcp.position_m + 0.05 * _UP, state.tcp.orientation_wxyz)
        await self.move([up], self.s.approach_speed_m_s, "lift clear")
        self.goto(S.ROUTED)

    async def _wait(self, r: Route) -> None:
        """Every service present, fresh robot state and tactile frames."""
        self.goto(S.WAITING)
        try:
            await asyncio.wait_for(self.presence.wait_for(self.needed_services()), 30.0)
        except TimeoutError:
            missing = self.needed_services() - self.presence.alive
            raise Abort(
                AbortReason.SERVICE_MISSING,
                ", ".join(keys.service_of_alive_key(k) for k in sorted(missing)),
            ) from None
        await self.fresh(self.robot, "robot state")
        await self.fresh(self.tactile, "tactile frames")

    async def _approach(self, r: Route) -> None:
        """To the cable just past c_1, gripper open."""
        self.goto(S.APPROACHING)
        c1 = r.scene.clips[0]
        r.sbar_m = self.s.start_arc_m
        if r.start.strategy == "field":
            curve = await self.estimate(r, None)
            arc0 = curve.closest_arc(np.asarray(c1.position_m)) + r.sbar_m
            point, tangent = curve.point(arc0), _horizontal(curve.tangent(arc0))
        else:
            tangent = np.array(c1.axis)
            point = np.asarray(c1.position_m) + r.sbar_m * tangent
        grip_pose = TcpPose.from_axes(point, tangent, _UP)
        above = TcpPose(point + 0.05 * _UP, grip_pose.quat_wxyz)
        await self.gripper(self.s.approach_opening_m, self.s.slide_force_n)
        await self.move([above, grip_pose], self.s.approach_speed_m_s, "approach")

    async def _close(self, r: Route, touch: TouchParams) -> None:
        """Close in small steps until the pads feel the cable: that opening is D."""
        self.goto(S.CLOSING)
        await self.gripper(self.s.closing_start_m, self.s.slide_force_n)
        params = ClosingParams(max_opening_m=r.scene.planner.gripper.max_opening_m, touch=touch)
        opening = self.s.closing_start_m
        while True:
            frame = await self.new_frames(3)
            decision = closing_step(opening, frame.forces_n, params)
            if decision.outcome is ClosingOutcome.DONE:
                r.opening_d_m = decision.opening_m
                break
            if decision.outcome is ClosingOutcome.FAILED:
                raise Abort(AbortReason.CLOSING_FAILED, decision.reason)
            opening = decision.opening_m
            await self.gripper(opening, self.s.slide_force_n)
        log.info("found D", extra={"opening_m": r.opening_d_m})

    def _felt(self, r: Route, touch: TouchParams) -> TouchParams:
        """The touch limits for a reading now: with the fingers kept at D past a solid, a
        pad pressed by the cable pulled aside, up to the holding force, is not a pinch."""
        if not r.near_solid:
            return touch
        force = self.s.past_solid_force_n
        return dataclasses.replace(touch, max_pad_force_n=force, max_taxel_force_n=0.5 * force)

    @staticmethod
    def _check_touch(local: LocalShape) -> None:
        if local.status is TouchStatus.LOST:
            raise Abort(AbortReason.CABLE_LOST, "no pad pressed")
        if local.status is TouchStatus.PINCHED:
            raise Abort(
                AbortReason.CABLE_PINCHED,
                f"pad forces {local.pad_force_n[0]:.2f}, {local.pad_force_n[1]:.2f} N",
            )

    def _grasp_before_m(self, r: Route) -> float:
        """Arc from the grasp point to the next clip (`clipping.grasp_before_m`)."""
        clip = r.scene.clips[r.next_clip]
        return grasp_before_m(clip, r.scene.planner.gripper, self.s.grasp_clearance_m)

    async def _align(
        self, r: Route, tcp: TcpPose, local: LocalShape, touch: TouchParams
    ) -> tuple[TcpPose, LocalShape]:
        """Compensate q, then α and γ; the aligned pose and the reading to plan from."""
        speed = r.scene.planner.motion.speed_limit_m_s
        self.goto(
            S.ALIGNING,
            f"α {np.degrees(local.alpha_rad):.1f}°, "
            f"q {local.q_m * 1000:.1f} mm, γ {np.degrees(local.gamma_rad):.1f}°",
        )
        sensed = local
        if abs(local.q_m) > _Q_RESENSE_M:
            # q first (a translation); α and γ are read again with the cable centred,
            # since the pads see the cable's direction poorly near their edge.
            await self.at_d(r, keep=r.near_solid)
            await self.move([compensate_q(tcp, local.q_m)], speed, "align q")
            frame = await self.new_frames(2)
            self.sensed = frame
            local = await asyncio.to_thread(
                estimate_local_shape, frame.forces_n, r.opening_d_m, self._felt(r, touch)
            )
            self._check_touch(local)
            state = await self.fresh(self.robot, "robot state")
            tcp = _pose(state)
        tcp = align(tcp, _trusted(local, touch, kept=r.near_solid))
        await self.at_d(r, keep=r.near_solid)
        await self.move([tcp], speed, "align")
        return tcp, (sensed if abs(sensed.q_m) > abs(local.q_m) else local)

    async def _step(self, r: Route, touch: TouchParams) -> None:
        """Sense, align, estimate, plan, move; or clip once the grasp point is near."""
        scene = r.scene
        speed = scene.planner.motion.speed_limit_m_s
        # Past a solid the pads sense with the fingers still kept at D: eased to the sliding
        # force there, the gripper opened under the cable pulled aside, a finger into the
        # solid or the cable out from between the fingers.
        kept = r.near_solid
        self.goto(S.SENSING, "fingers kept at D" if kept else "")
        await self.at_d(r, keep=kept)
        frame = await self.new_frames(2)
        self.sensed = frame
        local = await asyncio.to_thread(
            estimate_local_shape, frame.forces_n, r.opening_d_m, self._felt(r, touch)
        )
        self._check_touch(local)
        clip = scene.clips[r.next_clip - 1]
        # The grasp point, before the next clip.
        remaining = (clip.arc_to_next_m or 0.0) - self._grasp_before_m(r) - r.sbar_m
        state = await self.fresh(self.robot, "robot state")
        tcp = _pose(state)
        if not aligned(local):
            tcp, local = await self._align(r, tcp, local, touch)
        if remaining <= self.s.final_slide_m:
            await self._clip(r, tcp, remaining)
            return
        # A saturated γ, not trusted to turn the fingers by, still says the cable bends hard
        # here: Δχ takes it as large as one turn (as 0, it gave 8 cm steps off a bent cable).
        trusted = _trusted(local, touch, kept=kept)
        gamma = float(np.clip(local.gamma_rad, -_MAX_GAMMA_TURN_RAD, _MAX_GAMMA_TURN_RAD))
        if kept:
            gamma = _MAX_GAMMA_TURN_RAD  # not known: counted as one turn, as a saturated γ
        la = lookahead(trusted.alpha_rad, trusted.q_m, gamma, remaining, scene.planner.lookahead)
        r.lookahead_m = la.delta_chi_m
        r.step += 1
        if r.step > scene.planner.motion.max_steps:
            raise Abort(AbortReason.STEP_BUDGET, f"{r.step - 1} steps")
        if r.start.strategy == "field":
            self.goto(S.ESTIMATING)
            state = await self.fresh(self.robot, "robot state")
            tcp = _pose(state)
            await self.estimate(r, tcp)
            self.goto(S.PLANNING, f"Δχ {la.delta_chi_m * 1000:.1f} mm")
            local_msg = LocalShapeEstimate(
                alpha_rad=local.alpha_rad, q_m=local.q_m, gamma_rad=local.gamma_rad
            )
            goals, clearance = await self.plan(r, tcp, la.delta_chi_m, local_msg)
            # A step past a solid pulls the cable aside: the fingers are kept at D for it,
            # the sensing and aligning after it, and the step after (off the solid), or the
            # cable pushes the gripper open and the nearer finger into the solid.
            past = clearance is not None and clearance < self.s.past_solid_within_m
            keep = past or r.near_solid
            r.near_solid = past
        else:
            self.goto(S.PLANNING, f"Δχ {la.delta_chi_m * 1000:.1f} mm, local only")
            goals = [TcpPose(tcp.position_m + la.delta_chi_m * tcp.x_axis, tcp.quat_wxyz)]
            r.planned.append(np.array([tcp.position_m, goals[0].position_m]))
            keep = False
        self.goto(S.MOVING, "past a solid: fingers kept at D" if keep else "")
        await self.at_d(r, keep=keep)
        r.sbar_m += _slid_m(*await self.move(goals, speed, f"step {r.step}"))

    async def _clip(self, r: Route, tcp: TcpPose, remaining_m: float) -> None:
        """Slide the last `remaining_m` to the grasp point, grasp, insert the stretch ahead
        into the next clip with the scripted skill, reopen to D past the clip."""
        clip_index = r.next_clip
        clip = r.scene.clips[clip_index]
        if remaining_m > _REACHED_TOLERANCE_M:
            # The sensed cable's direction, no field: the clip's repulsion would keep the
            # TCP out of the last centimetres (the fingers stop short of the clip's jaws).
            self.goto(S.FINAL_SLIDE, f"{remaining_m * 1000:.1f} mm to the grasp point")
            to = TcpPose(tcp.position_m + remaining_m * tcp.x_axis, tcp.quat_wxyz)
            speed = r.scene.planner.motion.speed_limit_m_s
            r.sbar_m += _slid_m(*await self.move([to], speed, "final slide"))
        self.goto(S.GRASPING, f"ΔS {r.sbar_m * 1000:.0f} mm at clip {clip_index + 1}")
        await self.gripper(0.0, self.s.grasp_force_n)  # close fully: the force limit grips
        self.goto(S.CLIPPING, f"clip {clip_index + 1}")
        r.expected_contact = f"clip {clip_index + 1}"
        state = await self.fresh(self.robot, "robot state")
        tcp = _pose(state)
        x_axis = clipping_x_axis(clip, tcp)
        steps = clipping_poses(
            clip,
            tcp,
            ClippingParams(
                approach_height_m=self.s.approach_height_m,
                press_depth_m=self.s.press_depth_m,
                grasp_before_m=self._grasp_before_m(r),
                sweep_m=self.s.sweep_m,
                sweep_passes=self.s.sweep_passes,
                sweep_bias_m=self.s.sweep_bias_m,
            ),
        )
        loose = False
        for step in steps:
            if step.loose != loose:
                loose = step.loose
                if loose:
                    await self.gripper(r.opening_d_m, self.s.press_force_n)
                else:
                    await self.gripper(0.0, self.s.grasp_force_n)
            await self.move([step.pose], self.s.clipping_speed_m_s, f"clipping: {step.name}")
        await self._reopen(r, clip_index, x_axis)

    async def _reopen(self, r: Route, clip_index: int, x_axis: F64Array) -> None:
        """Let go of the cable just pressed into `clip_index`, close on it again past the
        clip (x_axis: the clipping heading) and feel that it is there."""
        clip = r.scene.clips[clip_index]
        self.goto(S.REOPENING)
        # Let go as wide as the gripper opens and lift clear, so nothing pulls on the clip
        # just filled and the pads clear its jaws; then on above the cable, down on it and
        # close to D again.
        await self.gripper(r.scene.planner.gripper.max_opening_m, self.s.slide_force_n)
        state = await self.fresh(self.robot, "robot state")
        tcp = _pose(state)
        # Over the clip (the open fingers straddle its jaws) to past it, where the cable
        # runs on: along the clip's axis for the baseline; for the field, where S_F, now
        # estimated with the clip holding the cable, puts it (the cable leaving the last
        # clip before clip N bows out of that axis by a centimetre within 5 cm).
        clip_point = np.asarray(clip.position_m)
        over = clip_point[2] + _OVER_CLIP_M
        lift = TcpPose(np.array([*tcp.position_m[:2], over]), tcp.quat_wxyz)
        regrasp = TcpPose(clip_point + self.s.clear_after_clip_m * x_axis, tcp.quat_wxyz)
        if r.start.strategy == "field":
            r.nodes_m = None  # held differently now: a warm start found a buckled shape
            curve = await self.estimate(r, None, also_clipped=(clip_index,))
            arc = curve.closest_arc(clip_point) + self.s.clear_after_clip_m
            heading = _horizontal(curve.tangent(arc))
            heading = heading if float(heading @ x_axis) >= 0.0 else -heading
            regrasp = TcpPose.from_axes(curve.point(arc), heading, _UP)
        above = TcpPose(np.array([*regrasp.position_m[:2], over]), regrasp.quat_wxyz)
        await self.move([lift, above, regrasp], self.s.clipping_speed_m_s, "clear of the clip")
        await self.gripper(r.opening_d_m, self.s.slide_force_n)
        r.expected_contact = None
        # The clip holds the cable only if it is still where it was pressed in: feel for it
        # where the cable now runs out of the clip.
        frame = await self.new_frames(2)
        felt = await asyncio.to_thread(
            estimate_local_shape,
            frame.forces_n,
            r.opening_d_m,
            TouchParams(cable_radius_m=r.scene.cable.outer_diameter_m / 2),
        )
        if felt.status is TouchStatus.LOST:
            raise Abort(
                AbortReason.CABLE_LOST,
                f"no cable beside clip {clip_index + 1} after inserting it: the clip did not "
                "take it",
            )
        r.clipped.append(clip_index)
        r.next_clip += 1
        r.sbar_m = self.s.clear_after_clip_m
        r.near_solid = False

    async def serve(self) -> None:
        """Run routes as they are asked for, one at a time."""
        while True:
            start = await self.starts.recv()
            if self.task is not None and not self.task.done():
                log.warning("route already running: ignored", extra={"route_id": start.route_id})
                continue
            self.task = asyncio.create_task(self.run_route(start))
            summary = await self.task
            log.info("route finished", extra={"outcome": summary.outcome, "reason": summary.reason})
            if self.route is not None:
                self.route.state = S.IDLE


async def run(ctx: ServiceContext) -> None:
    """Entry of the service runtime."""
    settings = ctx.settings
    if not isinstance(settings, Settings):
        raise TypeError("routing_supervisor needs its own Settings")
    sup = Supervisor(ctx, settings)
    ctx.ready()
    async with asyncio.TaskGroup() as tg:
        tg.create_task(sup.trace())
        tg.create_task(sup.watch_collisions())
        tg.create_task(sup.watch_stops())
        tg.create_task(sup.serve())


def main(argv: list[str] | None = None) -> None:
    """Entry point of `python -m services.routing_supervisor`."""
    service_main(Settings, run, argv)
