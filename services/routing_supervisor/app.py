"""The routing supervisor service: runs the paper's Figure 6 loop (`procedure.py`) for each
`RouteStart` on `routing_supervisor/cmd/start`, one route at a time.

Every transition is published as a `RoutingEvent`, the state as a `RoutingStatus`, and each
route ends in exactly one of ROUTED or ABORTED, published as a `RouteSummary`. Watchers
abort the route at once on a collision it does not expect or an operator stop.
"""

from __future__ import annotations

import asyncio
import logging

from services.routing_supervisor.inputs import Inputs
from services.routing_supervisor.procedure import Procedure
from services.routing_supervisor.requests import Requests
from services.routing_supervisor.robot_link import RobotLink
from services.routing_supervisor.route import Abort
from services.routing_supervisor.settings import Settings
from services.routing_supervisor.transitions import Transitions
from shared import keys
from shared.abort_reasons import AbortReason
from shared.messages import CollisionEvent, RouteStart, StopCommand
from shared.runtime import ServiceContext, service_main

log = logging.getLogger("cableroute.routing_supervisor")


class Supervisor:
    """The supervisor's parts wired together, its watchers and its route server."""

    def __init__(self, ctx: ServiceContext, settings: Settings) -> None:
        cell = settings.cell
        bus = ctx.bus
        self.machine = Transitions(ctx, cell)
        self.inputs = Inputs(ctx, settings, self.machine)
        self.link = RobotLink(ctx, settings, self.inputs)
        self.requests = Requests(ctx, settings, self.inputs)
        self.procedure = Procedure(
            ctx, settings, self.machine, self.inputs, self.link, self.requests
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

    async def watch_collisions(self) -> None:
        """Abort on any touch the skill does not expect."""
        while True:
            event = await self.collision_sub.recv()
            abort = self.procedure.collided(event)
            if abort is not None:
                self.link.abort_now(abort)

    async def watch_stops(self) -> None:
        """An operator stop aborts the route."""
        while True:
            cmd = await self.stop_sub.recv()
            if cmd.source == keys.ROUTING_SUPERVISOR:
                continue
            self.link.abort_now(Abort(AbortReason.OPERATOR_STOP, f"{cmd.source}: {cmd.reason}"))

    async def serve(self) -> None:
        """Run routes as they are asked for, one at a time."""
        while True:
            start = await self.starts.recv()
            task = self.link.task
            if task is not None and not task.done():
                log.warning("route already running: ignored", extra={"route_id": start.route_id})
                continue
            self.link.task = asyncio.create_task(self.procedure.run_route(start))
            summary = await self.link.task
            log.info("route finished", extra={"outcome": summary.outcome, "reason": summary.reason})
            self.machine.idle()


async def run(ctx: ServiceContext) -> None:
    """Entry of the service runtime."""
    settings = ctx.settings
    if not isinstance(settings, Settings):
        raise TypeError("routing_supervisor needs its own Settings")
    sup = Supervisor(ctx, settings)
    ctx.ready()
    async with asyncio.TaskGroup() as tg:
        tg.create_task(sup.link.trace())
        tg.create_task(sup.watch_collisions())
        tg.create_task(sup.watch_stops())
        tg.create_task(sup.serve())


def main(argv: list[str] | None = None) -> None:
    """Entry point of `python -m services.routing_supervisor`."""
    service_main(Settings, run, argv)
