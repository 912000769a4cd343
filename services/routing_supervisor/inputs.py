"""The supervisor's inputs: robot state, tactile frames and the services a route needs.

Nothing moves on data older than `max_data_age_s`: while an input is stale or a needed
service is missing the route HOLDs, and resumes on fresh data or aborts after
`hold_timeout_s`.
"""

from __future__ import annotations

import asyncio
from typing import TypeVar

from services.routing_supervisor.pose import TcpPose
from services.routing_supervisor.route import Abort
from services.routing_supervisor.settings import Settings
from services.routing_supervisor.transitions import Transitions
from shared import keys
from shared.abort_reasons import AbortReason
from shared.bus_endpoints import Subscription
from shared.messages import Message, RobotState, TactileFrame
from shared.runtime import ServiceContext

M = TypeVar("M", bound=Message)
_RECHECK_S = 0.05
"""While holding, inputs and services are looked at again at least this often."""


def _names(alive_keys: set[str]) -> str:
    return ", ".join(sorted(keys.service_of_alive_key(k) for k in alive_keys))


class Inputs:
    """Fresh samples of the robot state and the tactile frames, or HOLD until there are."""

    def __init__(self, ctx: ServiceContext, settings: Settings, machine: Transitions) -> None:
        self.ctx = ctx
        self.s = settings
        self.machine = machine
        cell = settings.cell
        bus = ctx.bus
        self.robot = bus.subscribe(
            keys.topic("robot.state").key(cell), RobotState, latest_only=True
        )
        self.tactile = bus.subscribe(
            keys.topic("tactile.frame").key(cell), TactileFrame, latest_only=True
        )
        self.presence = bus.watch_alive(keys.alive_all(cell))
        self.uses_field = False  # the route running estimates and plans: two more services

    def now(self) -> float:
        """Monotonic seconds."""
        return self.ctx.clock.monotonic()

    def needed_services(self) -> set[str]:
        """The liveliness keys a route needs."""
        names = [keys.ROBOT_GATEWAY, keys.TACTILE_GATEWAY]
        if self.s.require_recorder:
            names.append(keys.RECORDER)
        if self.uses_field:
            names += [keys.SHAPE_ESTIMATOR, keys.FIELD_PLANNER]
        return {keys.alive(self.s.cell, n) for n in names}

    def missing(self) -> set[str]:
        """The liveliness keys of needed services that are not alive."""
        return self.needed_services() - self.presence.alive

    async def wait_present(self, timeout_s: float) -> None:
        """Until every needed service is present; abort after `timeout_s`."""
        try:
            async with asyncio.timeout(timeout_s):
                await self.presence.wait_for(self.needed_services())
        except TimeoutError:
            raise Abort(AbortReason.SERVICE_MISSING, _names(self.missing())) from None

    async def fresh(self, sub: Subscription[M], what: str) -> M:
        """The newest sample of `sub` if fresh; else HOLD until it is, or abort."""
        msg = sub.fresh(self.now(), self.s.max_data_age_s)
        if msg is not None and self.needed_services() <= self.presence.alive:
            return msg
        resume = self.machine.hold(f"waiting for fresh {what}")
        deadline = self.now() + self.s.hold_timeout_s
        while True:
            missing = self.missing()
            msg = sub.fresh(self.now(), self.s.max_data_age_s)
            if msg is not None and not missing:
                self.machine.goto(resume, f"fresh {what} again")
                return msg
            if self.now() > deadline:
                raise Abort(
                    AbortReason.SERVICE_MISSING,
                    f"missing: {_names(missing)}" if missing else f"{what} stale",
                )
            wait = asyncio.ensure_future(sub.wait_received(sub.received + 1))
            try:
                await asyncio.wait({wait}, timeout=_RECHECK_S)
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
                resume = self.machine.hold(f"waiting for new {what}")
                done, _ = await asyncio.wait({wait}, timeout=self.s.hold_timeout_s)
                if not done:
                    raise Abort(AbortReason.SERVICE_MISSING, f"no new {what}")
                self.machine.goto(resume, f"new {what} again")
        finally:
            wait.cancel()
        return await self.fresh(sub, what)

    async def new_frames(self, count: int) -> TactileFrame:
        """Wait for `count` tactile frames newer than now; the newest (fresh) one."""
        return await self.newer(self.tactile, "tactile frames", count)

    async def tcp(self) -> TcpPose:
        """The TCP pose of the freshest robot state (HOLD until there is one)."""
        state = await self.fresh(self.robot, "robot state")
        return TcpPose(state.tcp.position_m, state.tcp.orientation_wxyz)

    def stale(self) -> str | None:
        """Why a motion may not go on now (a service gone, an input too old), or None."""
        now = self.now()
        missing = self.missing()
        if missing:
            return f"{_names(missing)} went away"
        if self.robot.age_s(now) > self.s.max_data_age_s:
            return f"robot state {self.robot.age_s(now):.2f} s old"
        if self.tactile.age_s(now) > self.s.max_data_age_s:
            return f"tactile frames {self.tactile.age_s(now):.2f} s old"
        return None
