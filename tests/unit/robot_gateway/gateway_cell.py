"""The robot gateway's `Gateway` on an in-memory bus and a fake clock, with a driver that
records its commands: what the gateway's stop tests share."""

from __future__ import annotations

import asyncio

import numpy as np

from services.robot_gateway.drivers.base import PathCommand, RobotSample
from services.robot_gateway.gateway import Gateway
from services.robot_gateway.settings import Settings
from shared import keys
from shared.bus_endpoints import Subscription
from shared.codec import encode, encoding_for
from shared.messages import (
    CommandStatus,
    Health,
    MotionKeepAlive,
    MotionOutcome,
    MotionRequest,
    OutcomeCause,
)
from shared.runtime import ServiceContext
from shared.testing.fake_clock import FakeClock
from shared.testing.memory_bus import InMemoryBus

CELL = "t"
BEAT_KEY = keys.heartbeat(keys.ROUTING_SUPERVISOR).key(CELL)
ALIVE_KEY = keys.topic("routing.keepalive").key(CELL)


class Driver:
    """Records commands; yields the samples the test queues."""

    def __init__(self) -> None:
        self.calls: list[str] = []
        self.samples: asyncio.Queue[RobotSample] = asyncio.Queue()

    async def open(self) -> None:
        self.calls.append("open")

    async def close(self) -> None:
        self.calls.append("close")

    async def next_sample(self) -> RobotSample:
        return await self.samples.get()

    async def follow(self, path: PathCommand) -> None:
        self.calls.append(f"follow {path.motion_id}")

    async def halt(self) -> None:
        self.calls.append("halt")

    async def set_gripper(self, opening_m: float, max_force_n: float) -> None:
        self.calls.append("gripper")


class GatewayCell:
    """The gateway on an in-memory bus and a fake clock, with its outcomes gathered."""

    def __init__(self) -> None:
        self.clock = FakeClock()
        self.bus = InMemoryBus(self.clock)
        self.supervisor = self.bus.peer()
        self.driver = Driver()
        settings = Settings(cell=CELL)
        ctx = ServiceContext("robot_gateway", settings, self.bus, self.clock, 0.0)
        beat = self.bus.subscribe(BEAT_KEY, Health, latest_only=True)
        alive = self.bus.subscribe(ALIVE_KEY, MotionKeepAlive, latest_only=True)
        self.gw = Gateway(ctx, self.driver, settings, beat, alive)
        self._outcomes: Subscription[MotionOutcome] = self.bus.subscribe(
            keys.topic("robot.outcome").key(CELL), MotionOutcome, latest_only=False
        )
        self.sent: list[MotionOutcome] = []

    async def beat(self) -> None:
        """The supervisor's heartbeat, received now."""
        health = Health(
            service="routing_supervisor", pid=1, state="ready", healthy=True, uptime_s=1
        )
        self.supervisor.publish(BEAT_KEY, health)
        await self.bus.settled()

    async def keep_alive(
        self, motion_id: int, seq: int | None = None, stamp_ns: int | None = None
    ) -> None:
        """A keep-alive naming `motion_id`, received now: the supervisor's next `seq` and
        its clock now, unless given."""
        if seq is None and stamp_ns is None:
            self.supervisor.publish(ALIVE_KEY, MotionKeepAlive(motion_id=motion_id))
        else:
            msg = MotionKeepAlive(
                motion_id=motion_id,
                seq=0 if seq is None else seq,
                stamp_ns=self.clock.time_ns() if stamp_ns is None else stamp_ns,
            )
            self.supervisor.put_raw(ALIVE_KEY, encode(msg), encoding_for(MotionKeepAlive))
        await self.bus.settled()

    async def advance_to(self, now_s: float) -> None:
        """Move the clock to `now_s` and let the woken tasks run."""
        self.clock.advance_to(now_s)
        await self.bus.settled()

    async def outcomes(self) -> list[tuple[int, CommandStatus, OutcomeCause]]:
        """(command_id, status, cause) of every outcome published so far."""
        await self.bus.settled()
        while (m := self._outcomes.try_recv()) is not None:
            self.sent.append(m)
        return [(m.command_id, m.status, m.cause) for m in self.sent]


async def gateway() -> tuple[Gateway, GatewayCell, Driver]:
    """A gateway with a fresh heartbeat and a standing robot at (0.4, 0, 0.1) m."""
    cell = GatewayCell()
    gw = cell.gw
    await cell.beat()
    gw.sample = RobotSample(
        stamp_ns=cell.clock.time_ns(),
        tcp_position_m=np.array([0.4, 0.0, 0.1]),
        tcp_orientation_wxyz=np.array([1.0, 0.0, 0.0, 0.0]),
        gripper_opening_m=0.01,
        moving=False,
    )
    gw.sample_s = cell.clock.monotonic()
    return gw, cell, cell.driver


def motion(motion_id: int, cell: GatewayCell) -> MotionRequest:
    """A 1 cm motion from the standing robot, sent now (stamped on the cell's clock)."""
    now_ns = cell.clock.time_ns()
    return MotionRequest(
        motion_id=motion_id,
        positions_m=np.array([[0.405, 0.0, 0.1], [0.41, 0.0, 0.1]]),
        orientations_wxyz=np.array([[1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]]),
        speed_limit_m_s=0.05,
        data_stamp_ns=now_ns,
        stamp_ns=now_ns,
    )
