"""The simulated cell's devices: a fake OmniCore and fake pads, fed by `sim_cell`.

Where each device listens and sends comes from the gateways' own cell file
(`drivers/cell_devices.py`), so the two sides cannot disagree:
- the fake OmniCore (services/robot_gateway/drivers/fake_omnicore.py) serves RWS 2.0 at
  the cell's `robot.rws.base_url` (plain HTTP, the cell's user and password) and, while
  RAPID "runs", sends EGM packets to the driver's `robot.egm` address at `egm_rate_hz`; its
  arm and gripper are the simulated robot (`drivers/sim_robot.py`): every EGM target
  becomes a `sim/cmd` follow, gripper I/O writes a `sim/cmd` gripper command, the measured
  pose and the gripper's feedback input are the newest `sim/robot` state;
- the fake pads (services/tactile_gateway/drivers/fake_pads.py) send one pad wire frame to
  `tactile.udp` per `sim/pads` frame: counts = offset + force / gain + noise with the
  offsets and gains of the cell's calibration file, the inverse of what the tactile
  gateway applies.
A fault the simulated robot reports (e.g. halted because the driver stopped answering)
becomes an error in the fake controller's event log, which the ABB driver treats as a
controller fault. The service is ready once the simulated cell streams and both fakes run.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import Callable
from typing import TypeVar

from services.robot_gateway.drivers.fake_omnicore import FakeOmniCore
from services.robot_gateway.drivers.rws import ELOG_ERROR
from services.sim_devices.drivers.cell_devices import Devices, devices_from_cell
from services.sim_devices.drivers.sim_robot import LatestState, SimArm, SimFingers
from services.sim_devices.settings import Settings
from services.tactile_gateway.drivers.calibration_file import load_calibration
from services.tactile_gateway.drivers.fake_pads import FakePads
from shared import keys
from shared.bus_endpoints import Subscription
from shared.cell_config import load_cell
from shared.errors import BusError, DriverError
from shared.messages import Message, SimCommand, SimPadForces, SimRobotState
from shared.runtime import ServiceContext, service_main

log = logging.getLogger("cableroute.sim_devices")
M = TypeVar("M", bound=Message)

SIM_FAULT_CODE = 90001
"""Event-log code of a fault of the simulated robot (not an ABB code: ABB's start at 10000
and name real controller events; this one names the simulation)."""


class _Staleness:
    """Health from the two input streams: degraded while either is silent."""

    def __init__(self, ctx: ServiceContext) -> None:
        self._ctx = ctx
        self._stale: dict[str, bool] = {"sim/robot": False, "sim/pads": False}

    def mark(self, stream: str, stale: bool) -> None:
        self._stale[stream] = stale
        silent = [name for name, is_stale in self._stale.items() if is_stale]
        self._ctx.set_health(not silent, f"no {', '.join(silent)}" if silent else "")


def _omnicore(
    devices: Devices, settings: Settings, arm: SimArm, fingers: SimFingers
) -> FakeOmniCore:
    try:
        return FakeOmniCore(
            devices.egm_target,
            rate_hz=settings.egm_rate_hz,
            username=devices.username,
            password=devices.password,
            host=devices.rws_host,
            rws_port=devices.rws_port,
            arm=arm,
            fingers=fingers,
        )
    except OSError as exc:
        raise DriverError(
            f"fake controller: cannot listen on {devices.rws_host}:{devices.rws_port}: "
            f"{exc.strerror}"
        ) from None


async def _each_fresh(
    sub: Subscription[M],
    stream: str,
    health: _Staleness,
    stale_s: float,
    handle: Callable[[M], None],
) -> None:
    """Hand every message of `sub` to `handle`; mark `stream` stale while it is silent."""
    while True:
        try:
            msg = await asyncio.wait_for(sub.recv(), stale_s)
        except TimeoutError:
            health.mark(stream, True)
            continue
        health.mark(stream, False)
        handle(msg)


class _RobotFeed:
    """Every `sim/robot` state to the fake controller; the simulated robot's faults to its
    event log."""

    def __init__(self, ctx: ServiceContext, latest: LatestState, omnicore: FakeOmniCore) -> None:
        self._ctx = ctx
        self._latest = latest
        self._omnicore = omnicore
        self._fault: str | None = None

    def __call__(self, state: SimRobotState) -> None:
        self._latest.set(state)
        if state.fault != self._fault:
            self._fault = state.fault
            if state.fault is not None:
                self._omnicore.add_event(
                    ELOG_ERROR, SIM_FAULT_CODE, f"simulated robot: {state.fault}"
                )
                self._ctx.counters["robot_faults"] += 1
                log.warning("simulated robot fault", extra={"fault": state.fault, "seq": state.seq})
        self._ctx.counters["egm_packets"] = self._omnicore.packets_sent
        self._ctx.counters["egm_targets"] = self._omnicore.targets_received


async def run(ctx: ServiceContext) -> None:
    """Wait for the simulated cell, start both fakes, feed them until stopped."""
    settings = ctx.settings
    if not isinstance(settings, Settings):
        raise TypeError("sim_devices needs its own Settings")
    devices = devices_from_cell(load_cell(settings.cell_file))
    calibration = load_calibration(devices.calibration_file)
    bus, cell = ctx.bus, settings.cell
    robot = bus.subscribe(keys.topic("sim.robot").key(cell), SimRobotState, latest_only=True)
    pad_forces = bus.subscribe(keys.topic("sim.pads").key(cell), SimPadForces, latest_only=True)
    cmd_key = keys.topic("sim.cmd").key(cell)
    try:
        first = await asyncio.wait_for(robot.recv(), settings.connect_timeout_s)
        await bus.wait_for_subscribers(cmd_key, SimCommand, timeout_s=settings.connect_timeout_s)
    except (TimeoutError, BusError) as exc:
        raise DriverError(f"simulated cell not reachable: {exc}") from None
    loop = asyncio.get_running_loop()

    def publish(cmd: SimCommand) -> None:
        bus.publish(cmd_key, cmd)
        ctx.counters["sim_commands"] += 1

    def send(cmd: SimCommand) -> None:  # from the fake's threads: the bus stays on the loop
        with contextlib.suppress(RuntimeError):  # the loop is closing: nothing to command
            loop.call_soon_threadsafe(publish, cmd)

    latest = LatestState(first)
    arm = SimArm(latest, send, 1.0 / settings.egm_rate_hz, settings.max_speed_m_s)
    fingers = SimFingers(latest, send)
    omnicore = _omnicore(devices, settings, arm, fingers)
    pads = FakePads(
        devices.pads_target,
        seed=settings.pads_seed,
        noise_counts=settings.pads_noise_counts,
        calibration=calibration,
    )
    ctx.counters.update(egm_packets=0, egm_targets=0, sim_commands=0, pad_frames=0, robot_faults=0)
    health = _Staleness(ctx)
    omnicore.start()
    try:
        log.info(
            "devices up",
            extra={
                "rws": omnicore.rws_url,
                "egm_to": list(devices.egm_target),
                "pads_to": list(devices.pads_target),
            },
        )
        ctx.ready()

        def pad_frame(frame: SimPadForces) -> None:  # one wire frame per simulated frame
            pads.push(frame.forces_n)
            ctx.counters["pad_frames"] = pads.sent

        feed_robot = _RobotFeed(ctx, latest, omnicore)
        async with asyncio.TaskGroup() as tg:
            tg.create_task(_each_fresh(robot, "sim/robot", health, settings.stale_s, feed_robot))
            tg.create_task(_each_fresh(pad_forces, "sim/pads", health, settings.stale_s, pad_frame))
    finally:
        omnicore.close()
        pads.close()
        log.info("devices down", extra=dict(ctx.counters))


def main(argv: list[str] | None = None) -> None:
    """Entry point of `python -m services.sim_devices`."""
    service_main(Settings, run, argv)
