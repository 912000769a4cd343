"""The supervisor's side of the robot gateway's command protocol.

Motion and gripper commands, each awaited to its final `MotionOutcome`; the guard that
stops a motion the moment an input goes stale; the keep-alive of the running motion;
resuming a held motion; halting; and the abort a watcher asks for, which ends the route's
task and lets no further command out.
"""

from __future__ import annotations

import asyncio
import logging

import numpy as np

from services.routing_supervisor.inputs import Inputs
from services.routing_supervisor.pose import TcpPose
from services.routing_supervisor.route import Abort, ahead_of
from services.routing_supervisor.settings import Settings
from services.routing_supervisor.waypoints import densify
from shared import keys
from shared.abort_reasons import AbortReason
from shared.arrays import F64Array
from shared.bus_protocol import Bus
from shared.messages import (
    CommandStatus,
    GripperCommand,
    MotionKeepAlive,
    MotionOutcome,
    MotionRequest,
    OutcomeCause,
    PhaseStart,
    RobotState,
    RouteSummary,
    StopCommand,
    TactileFrame,
)
from shared.polyline import distance_to_polyline_m
from shared.route_phases import RoutePhase, phase_starts
from shared.runtime import ServiceContext

log = logging.getLogger("cableroute.routing_supervisor")
_FINAL_COMMAND = {
    CommandStatus.COMPLETED,
    CommandStatus.REJECTED,
    CommandStatus.STOPPED,
    CommandStatus.FAULT,
}
RESUMABLE = frozenset(
    {
        OutcomeCause.DEADMAN,
        OutcomeCause.STALE_STATE,
        OutcomeCause.DEVICE_LOST,
        OutcomeCause.LINK_LOST,
    }
)
"""A motion that ended for one of these is held and resumed, not a failed route."""
_GRIPPER_TIMEOUT_S = 5.0
_MOTION_TIMEOUT_S = 2.0
"""Added to a motion's length over its speed before its outcome is given up on."""
_TRACE_EVERY = 5
"""Every this many robot states of the executed path go into the summary."""


class KeepAlive:
    """The keep-alive of one motion: a `MotionKeepAlive` naming it every `period_s`.

    Sent by the coroutine that awaits the motion (`RobotLink.command`, between its waits),
    never by a task of its own: a task beside it would go on while that coroutine hangs,
    as the heartbeat does (docs/robot-gateway.md).
    """

    def __init__(self, bus: Bus, key: str, motion_id: int, period_s: float, now_s: float) -> None:
        self._bus = bus
        self._key = key
        self.motion_id = motion_id
        self.period_s = period_s
        self._due_s = now_s

    def beat(self, now_s: float) -> float:
        """Send the keep-alive if it is due at `now_s` (monotonic s); the seconds until the
        next one is due."""
        if now_s >= self._due_s:
            self._bus.publish(self._key, MotionKeepAlive(motion_id=self.motion_id), reliable=False)
            self._due_s += self.period_s
            if self._due_s <= now_s:  # woken late: the next one a period on, not a burst
                self._due_s = now_s + self.period_s
        return self._due_s - now_s


class RobotLink:
    """Commands to the robot gateway, the executed path, and the abort of the route task."""

    def __init__(self, ctx: ServiceContext, settings: Settings, inputs: Inputs) -> None:
        self.ctx = ctx
        self.s = settings
        self.inputs = inputs
        cell = settings.cell
        bus = ctx.bus
        self.outcomes = bus.subscribe(
            keys.topic("robot.outcome").key(cell), MotionOutcome, latest_only=False
        )
        self.trace_sub = bus.subscribe(
            keys.topic("robot.state").key(cell), RobotState, latest_only=False, depth=4096
        )
        self.keys = {
            name: keys.topic(name).key(cell)
            for name in (
                "robot.cmd.motion",
                "robot.cmd.gripper",
                "robot.cmd.stop",
                "routing.keepalive",
            )
        }
        self.task: asyncio.Task[RouteSummary] | None = None  # the route running
        self.pending_abort: Abort | None = None
        self.command_id = 0
        self.trace_p: list[F64Array] = []
        self.trace_q: list[F64Array] = []
        self.trace_phase: list[RoutePhase] = []  # the route's phase at each traced state
        self.tracing = False
        self.grip: tuple[float, float] | None = None  # the last gripper command (m, N)
        self.motion_s = 0.0  # time spent in motions this route
        self.sensed: TactileFrame | None = None  # a reading no motion has acted on yet

    # ------------------------------------------------------------------ per route
    def begin_route(self) -> None:
        """A new route: no abort pending, an empty path, fingers unknown."""
        self.pending_abort = None
        self.trace_p.clear()
        self.trace_q.clear()
        self.trace_phase.clear()
        self.tracing = True
        self.grip = None
        self.motion_s = 0.0
        self.sensed = None

    def end_route(self) -> None:
        """The route's motions are over: stop recording the path."""
        self.tracing = False

    def executed_path_m(self) -> F64Array:
        """The TCP path of the route, (n, 3) m, thinned to every `_TRACE_EVERY`-th state."""
        if not self.trace_p:
            return np.zeros((0, 3))
        return np.array(self.trace_p[::_TRACE_EVERY])

    def executed_phases(self) -> tuple[PhaseStart, ...]:
        """The phases of `executed_path_m`, each with the index of its first sample."""
        thinned = self.trace_phase[::_TRACE_EVERY]
        return tuple(PhaseStart(phase=p, start=i) for p, i in phase_starts(thinned))

    async def trace(self) -> None:
        """Record the executed TCP path while a route runs."""
        while True:
            state = await self.trace_sub.recv()
            if self.tracing:
                self.trace_p.append(state.tcp.position_m)
                self.trace_q.append(state.tcp.orientation_wxyz)
                self.trace_phase.append(self.inputs.machine.phase)

    # ------------------------------------------------------------------ aborts
    def take_pending_abort(self) -> Abort | None:
        """The abort a watcher asked for, if any (cleared)."""
        pending, self.pending_abort = self.pending_abort, None
        return pending

    def abort_now(self, abort: Abort) -> None:
        """Abort the running route from a watcher: keep the abort, cancel the route's task.

        `command` raises the kept abort before anything is sent, so the abort holds even if
        a library drops the cancellation.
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

    # ------------------------------------------------------------------ commands
    async def command(
        self, kind: str, msg: MotionRequest | GripperCommand, timeout_s: float
    ) -> MotionOutcome:
        """Send a command and wait for its final outcome.

        Nothing is sent once a watcher has aborted the route, and an abort that lands while
        the outcome is awaited ends the command with that abort. While a motion's outcome is
        awaited, this loop guards it and sends its keep-alive once the guard lets it go.
        """
        self.raise_pending_abort()
        key = self.keys["robot.cmd.motion" if kind == "motion" else "robot.cmd.gripper"]
        self.ctx.bus.publish(key, msg)
        command_id = msg.motion_id if isinstance(msg, MotionRequest) else msg.command_id
        deadline = self.inputs.now() + timeout_s
        alive = None
        if kind == "motion":
            alive = KeepAlive(
                self.ctx.bus,
                self.keys["routing.keepalive"],
                command_id,
                self.s.keepalive_period_s,
                self.inputs.now(),
            )
        while True:
            now = self.inputs.now()
            left = deadline - now
            if left <= 0:
                self.halt(f"{kind} {command_id} timed out")
                raise Abort(AbortReason.MOTION_FAILED, f"{kind} {command_id}: no outcome")
            wait_s = min(left, self.s.guard_period_s)
            if alive is not None:
                self.guard_motion(command_id)
                wait_s = min(wait_s, alive.beat(now))
            try:
                # asyncio.timeout, not wait_for: on Python 3.11 wait_for drops a cancellation
                # that arrives in the turn of the loop its result does.
                async with asyncio.timeout(wait_s):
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
                    if (
                        out.cause is OutcomeCause.STOP_COMMAND
                        and out.stopped_by != keys.ROUTING_SUPERVISOR
                    ):
                        raise Abort(AbortReason.OPERATOR_STOP, out.reason)
                    raise Abort(
                        AbortReason.MOTION_FAILED,
                        f"{kind} {command_id} {out.status.value}: {out.reason}",
                        transient=out.cause in RESUMABLE,
                    )
                return out

    def guard_motion(self, command_id: int) -> None:
        """While a motion runs: stop it the moment an input goes stale or a service goes.

        Raised as a transient abort, so `move` holds and resumes the rest of the path once
        everything is back.
        """
        why = self.inputs.stale()
        if why is not None:
            self.halt(f"motion {command_id} held, stale: {why}", command_id)
            raise Abort(AbortReason.SERVICE_MISSING, f"stale while moving: {why}", transient=True)

    async def move(
        self, poses: list[TcpPose] | tuple[TcpPose, ...], speed_m_s: float, what: str
    ) -> tuple[F64Array, F64Array]:
        """Execute linear moves through `poses`; the executed path (positions, quats).

        A motion stopped because the data went stale or a service went away is held until
        everything is fresh again, and the rest of the path is sent (at most `max_resumes`
        times), but only if the TCP is still on the path it was held on.
        """
        inputs = self.inputs
        start = len(self.trace_p)
        t0 = inputs.now()
        remaining = list(poses)
        held_at: F64Array | None = None
        for attempt in range(self.s.max_resumes + 1):
            await inputs.fresh(inputs.tactile, "tactile frames")  # the guard needs them too
            state = await inputs.fresh(inputs.robot, "robot state")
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
            remaining = ahead_of(remaining, state.tcp.position_m)
            try:
                await self._move_once(remaining, speed_m_s, state)
                break
            except Abort as abort:
                if not abort.transient or attempt == self.s.max_resumes:
                    raise
                seen = inputs.robot.last
                held_at = state.tcp.position_m if seen is None else seen.tcp.position_m
                log.warning(
                    "motion interrupted, resuming on fresh data",
                    extra={"what": what, "detail": abort.detail},
                )
                await inputs.newer(inputs.robot, "robot state")  # measured after the stop
        self.motion_s += inputs.now() - t0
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
        timeout = length / speed_m_s + _MOTION_TIMEOUT_S + self.s.motion_timeout_margin_s
        await self.command("motion", req, timeout)

    async def gripper(self, opening_m: float, force_n: float) -> None:
        """Move the fingers and wait until they stop."""
        self.grip = None  # unknown until the command has completed
        self.command_id += 1
        await self.command(
            "gripper",
            GripperCommand(command_id=self.command_id, opening_m=opening_m, max_force_n=force_n),
            timeout_s=_GRIPPER_TIMEOUT_S,
        )
        self.grip = (opening_m, force_n)

    async def grip_at(self, opening_m: float, force_n: float) -> None:
        """The fingers at `opening_m` with `force_n`; no command when they already are."""
        if self.grip != (opening_m, force_n):
            await self.gripper(opening_m, force_n)
