"""The robot gateway's stops: a stop for one motion never stops another one."""

from __future__ import annotations

import logging
from typing import Any, cast

import numpy as np

from services.robot_gateway.app import Gateway
from services.robot_gateway.drivers.base import PathCommand, RobotDriver, RobotSample
from services.robot_gateway.settings import Settings
from shared.bus import BusCounters, RateLimitedLog, Subscription, ZenohBus
from shared.clock import SystemClock
from shared.messages import (
    CommandStatus,
    Health,
    Message,
    MotionOutcome,
    MotionRequest,
    StopCommand,
)
from shared.runtime import ServiceContext


class _Bus:
    """Records what the gateway publishes."""

    def __init__(self) -> None:
        self.sent: list[Message] = []

    def publish(self, key: str, message: Message, *, reliable: bool = True) -> Message:
        del key, reliable
        self.sent.append(message)
        return message


class _Driver:
    """Records commands."""

    def __init__(self) -> None:
        self.calls: list[str] = []

    async def follow(self, path: PathCommand) -> None:
        self.calls.append(f"follow {path.motion_id}")

    async def halt(self) -> None:
        self.calls.append("halt")

    async def set_gripper(self, opening_m: float, max_force_n: float) -> None:
        self.calls.append("gripper")

    def __getattr__(self, name: str) -> Any:
        raise AttributeError(name)


def _gateway() -> tuple[Gateway, _Bus, _Driver]:
    bus, driver, clock = _Bus(), _Driver(), SystemClock()
    ctx = ServiceContext(
        "robot_gateway", Settings(cell="t"), cast(ZenohBus, bus), clock, clock.monotonic()
    )
    beat: Subscription[Health] = Subscription(
        "beat", Health, True, 1, BusCounters(), RateLimitedLog(logging.getLogger(__name__))
    )
    beat.inject(
        Health(service="routing_supervisor", pid=1, state="ready", healthy=True, uptime_s=1),
        clock.monotonic(),
    )
    gw = Gateway(ctx, cast(RobotDriver, driver), Settings(cell="t"), beat)
    gw.sample = RobotSample(
        stamp_ns=clock.time_ns(),
        tcp_position_m=np.array([0.4, 0.0, 0.1]),
        tcp_orientation_wxyz=np.array([1.0, 0.0, 0.0, 0.0]),
        gripper_opening_m=0.01,
        moving=False,
    )
    gw.sample_s = clock.monotonic()
    return gw, bus, driver


def _motion(motion_id: int) -> MotionRequest:
    return MotionRequest(
        motion_id=motion_id,
        positions_m=np.array([[0.405, 0.0, 0.1], [0.41, 0.0, 0.1]]),
        orientations_wxyz=np.array([[1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]]),
        speed_limit_m_s=0.05,
        data_stamp_ns=SystemClock().time_ns(),
    )


def _outcomes(bus: _Bus) -> list[tuple[int, CommandStatus, str]]:
    return [(m.command_id, m.status, m.reason) for m in bus.sent if isinstance(m, MotionOutcome)]


async def test_a_stop_for_the_running_motion_stops_it() -> None:
    gw, bus, driver = _gateway()
    await gw.on_motion(_motion(3))
    await gw.on_stop(StopCommand(reason="held", source="routing_supervisor", motion_id=3))
    assert driver.calls == ["follow 3", "halt"]
    assert _outcomes(bus)[-1][:2] == (3, CommandStatus.STOPPED)


async def test_a_late_stop_for_an_earlier_motion_does_not_stop_the_next() -> None:
    gw, _, driver = _gateway()
    await gw.on_motion(_motion(4))
    await gw.on_stop(StopCommand(reason="held", source="routing_supervisor", motion_id=3))
    assert driver.calls == ["follow 4"]
    assert gw.motion is not None
    assert gw.motion.motion_id == 4


async def test_a_stop_that_overtakes_its_motion_keeps_that_motion_from_starting() -> None:
    gw, bus, driver = _gateway()
    await gw.on_stop(StopCommand(reason="held", source="routing_supervisor", motion_id=5))
    await gw.on_motion(_motion(5))
    assert "follow 5" not in driver.calls
    assert _outcomes(bus)[-1] == (5, CommandStatus.REJECTED, "stopped before it ran")


async def test_an_operator_stop_stops_whatever_runs() -> None:
    gw, bus, driver = _gateway()
    await gw.on_motion(_motion(6))
    await gw.on_stop(StopCommand(reason="button", source="operator"))
    assert driver.calls[-1] == "halt"
    assert _outcomes(bus)[-1][:2] == (6, CommandStatus.STOPPED)
