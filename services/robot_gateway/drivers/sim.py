"""The simulated robot: commands go to the `sim_cell` service, its state comes back.

Production code behind the same Protocol as the hardware driver: the gateway's logic
cannot tell the two apart. Links: `sim/cmd` (SimCommand) out, `sim/robot` (SimRobotState,
250 Hz) in. Like an EGM link, the simulated robot halts when the driver falls silent while
it moves, so the driver sends a keepalive every `keepalive_s` while the robot moves; a
sample that is not newer than the last one (duplicated or overtaken in transit) is
dropped, unless the simulation clock went back by more than a second (the cell restarted).
"""

from __future__ import annotations

import asyncio
import logging
import time

from services.robot_gateway.drivers.base import Contact, PathCommand, RobotSample
from shared import keys
from shared.bus_endpoints import Subscription
from shared.bus_protocol import Bus
from shared.errors import BusError, DriverError
from shared.messages import SimCommand, SimRobotState
from shared.ordering import NewerOnly

log = logging.getLogger("cableroute.robot_gateway.sim")


class SimRobotDriver:
    """RobotDriver over the bus to the simulated cell."""

    def __init__(
        self,
        bus: Bus,
        cell: str,
        *,
        connect_timeout_s: float = 15.0,
        keepalive_s: float = 0.02,
    ) -> None:
        self._bus = bus
        self._cmd_key = keys.topic("sim.cmd").key(cell)
        self._state_key = keys.topic("sim.robot").key(cell)
        self._timeout_s = connect_timeout_s
        self._keepalive_s = keepalive_s
        self._sub: Subscription[SimRobotState] | None = None
        self._order = NewerOnly()  # duplicated or overtaken samples are dropped
        self._restarts_seen = 0
        self._sent_s = 0.0

    async def open(self) -> None:
        """Wait for the simulated robot, then take over its command link (a halt clears the
        fault a previous driver's silence left)."""
        self._sub = self._bus.subscribe(self._state_key, SimRobotState, latest_only=True)
        try:
            await asyncio.wait_for(self._sub.wait_received(1), self._timeout_s)
            await self._bus.wait_for_subscribers(
                self._cmd_key, SimCommand, timeout_s=self._timeout_s
            )
            await self.halt()
            await asyncio.wait_for(self._link_clear(), self._timeout_s)
        except (TimeoutError, BusError) as exc:
            raise DriverError(f"simulated cell not reachable: {exc}") from None

    async def _link_clear(self) -> None:
        if self._sub is None:
            raise DriverError("driver not open")
        while True:
            state = await self._sub.recv()
            if not state.link_lost:
                return

    async def close(self) -> None:
        """Halt, then stop listening."""
        await self.halt()
        if self._sub is not None:
            self._sub.close()

    async def next_sample(self) -> RobotSample:
        """The next simulated state."""
        if self._sub is None:
            raise DriverError("driver not open")
        state = await self._sub.recv()
        while not self._order.accept(state.sim_time_s):
            state = await self._sub.recv()
        if self._order.restarts > self._restarts_seen:
            self._restarts_seen = self._order.restarts
            log.warning("the simulated cell restarted", extra={"sim_time_s": state.sim_time_s})
        if state.moving and time.monotonic() - self._sent_s >= self._keepalive_s:
            self._send(SimCommand(kind="keepalive"))
        return RobotSample(
            stamp_ns=state.stamp_ns,
            tcp_position_m=state.tcp.position_m,
            tcp_orientation_wxyz=state.tcp.orientation_wxyz,
            gripper_opening_m=state.gripper_opening_m,
            moving=state.moving,
            fault=state.fault,
            link_lost=state.link_lost,
            contacts=tuple(
                Contact(c.body, c.solid, c.solid_index, c.position_m, c.depth_m, c.force_n)
                for c in state.contacts
            ),
        )

    def _send(self, cmd: SimCommand) -> None:
        self._bus.publish(self._cmd_key, cmd)
        self._sent_s = time.monotonic()

    async def follow(self, path: PathCommand) -> None:
        """Send the path to the simulated robot."""
        self._send(
            SimCommand(
                kind="follow",
                motion_id=path.motion_id,
                positions_m=path.positions_m,
                orientations_wxyz=path.orientations_wxyz,
                speed_m_s=path.speed_m_s,
            )
        )

    async def halt(self) -> None:
        """Stop the simulated robot now."""
        self._send(SimCommand(kind="halt"))

    async def set_gripper(self, opening_m: float, max_force_n: float) -> None:
        """Move the simulated fingers."""
        self._send(SimCommand(kind="gripper", opening_m=opening_m, max_force_n=max_force_n))
