"""A route on the simulated physics through the hardware drivers: the whole production path.

The robot gateway runs its ABB driver (EGM over UDP, RWS 2.0 over HTTP) and the tactile
gateway its pads driver (pad wire frames over UDP), both against services/sim_devices,
whose fake controller and fake pads the simulated cell feeds; every service is its own
process over real Zenoh. The test asks what the default route's test asks (no collision,
a definite outcome with an allowed reason, claims matching the simulated truth, a
recording), judging collisions from the simulated truth because the ABB driver, like the
real arm, reports none, and checks that the hardware drivers really carried the route.
"""

from __future__ import annotations

import asyncio
import contextlib
import datetime as dt
import secrets
import socket
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeVar

import numpy as np
import pytest
import yaml

from services.commands.packaged import HARDWARE_SIM_GRAPH, default_graph
from services.commands.route import route_once
from services.routing_supervisor.machine import WORLD_REASONS
from services.tactile_gateway.calibration import Calibration, simulated_calibration
from services.tactile_gateway.drivers.calibration_file import (
    calibration_to_data,
    save_calibration,
)
from services.tactile_gateway.drivers.fake_pads import FakePads
from shared import keys
from shared.bus import ZenohBus
from shared.bus_endpoints import Subscription
from shared.deployment.launcher import Launcher, free_port
from shared.messages import (
    Message,
    RobotState,
    RoutingEvent,
    SimCommand,
    SimEvent,
    TactileRaw,
)
from shared.scene import load_scene

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
CELL = "e2e-hw"
CLIP = "clip 2"  # the one clip the skill inserts into: its jaws are touched on purpose
REPORT_DELAY_S = 0.1  # the simulation reports a touch up to 20 ms after it, plus the bus
M = TypeVar("M", bound=Message)


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def _cell_file(tmp_path: Path) -> tuple[Path, Calibration]:
    """deploy/cells/sim-devices.yaml on free ports, with pads calibrated unlike the sim's."""
    calibration = FakePads(send=lambda _: None, seed=5).truth  # offsets near 600 counts
    cal_file = tmp_path / "pads-calibration.yaml"
    save_calibration(
        cal_file,
        calibration_to_data(
            calibration,
            device="e2e fake pads",
            load_n_per_pad=2.0,
            n_unloaded=0,
            n_loaded=0,
            created=dt.datetime.now(dt.UTC),
        ),
    )
    cell = yaml.safe_load((REPO / "deploy" / "cells" / "sim-devices.yaml").read_text())
    cell["robot"]["rws"]["base_url"] = f"http://127.0.0.1:{free_port()}"
    cell["robot"]["egm"]["bind_port"] = _free_udp_port()
    cell["tactile"]["udp"] = f"127.0.0.1:{_free_udp_port()}"
    cell["tactile"]["calibration_file"] = str(cal_file)
    path = tmp_path / "cell.yaml"
    path.write_text(yaml.safe_dump(cell))
    return path, calibration


@dataclass
class _Watch:
    """What the test sees on the bus while the cell runs."""

    follows: int = 0  # one-pose follows with no motion id: the EGM bridge's
    other_commands: list[SimCommand] = field(default_factory=list)
    first_follow_s: float | None = None
    last_follow_s: float | None = None
    first_raw: TactileRaw | None = None
    robot: Subscription[RobotState] | None = None
    events: Subscription[SimEvent] | None = None
    routing: Subscription[RoutingEvent] | None = None
    task: asyncio.Task[None] | None = None

    async def start(self, _: Launcher, bus: ZenohBus) -> None:
        """Subscribe once the cell is up, before the route starts."""
        commands = bus.subscribe(keys.topic("sim.cmd").key(CELL), SimCommand, latest_only=False)
        raw = bus.subscribe(keys.topic("tactile.raw").key(CELL), TactileRaw, latest_only=True)
        self.robot = bus.subscribe(
            keys.topic("robot.state").key(CELL), RobotState, latest_only=True
        )
        self.events = bus.subscribe(keys.topic("sim.event").key(CELL), SimEvent, latest_only=False)
        self.routing = bus.subscribe(
            keys.topic("routing.event").key(CELL), RoutingEvent, latest_only=False
        )
        self.first_raw = await asyncio.wait_for(raw.recv(), 10)  # at rest: nothing touched
        await asyncio.wait_for(self.robot.wait_received(1), 10)
        self.task = asyncio.create_task(self._count(commands))

    async def _count(self, commands: Subscription[SimCommand]) -> None:
        loop = asyncio.get_running_loop()
        while True:
            cmd = await commands.recv()
            bridged = (
                cmd.kind == "follow"
                and cmd.motion_id == 0
                and cmd.positions_m is not None
                and cmd.positions_m.shape == (1, 3)
            )
            if bridged:
                self.follows += 1
                self.last_follow_s = loop.time()
                self.first_follow_s = self.first_follow_s or self.last_follow_s
            elif cmd.kind != "gripper":
                self.other_commands.append(cmd)

    async def stop(self) -> None:
        """Stop counting."""
        if self.task is not None:
            self.task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self.task


def _clipping_windows(events: list[RoutingEvent]) -> list[tuple[int, int]]:
    """(start, end) wall-clock stamps from entering clipping to leaving reopening."""
    windows: list[tuple[int, int]] = []
    start: int | None = None
    for e in events:
        if e.kind != "transition":
            continue
        if e.to_state == "clipping":
            start = e.stamp_ns
        elif e.from_state == "reopening" and start is not None:
            windows.append((start, e.stamp_ns))
            start = None
    if start is not None:
        windows.append((start, 2**63 - 1))  # the route ended in the skill
    return windows


def _drain(sub: Subscription[M] | None) -> list[M]:
    """What a FIFO subscription still holds."""
    out: list[M] = []
    while sub is not None and (item := sub.try_recv()) is not None:
        out.append(item)
    return out


@pytest.mark.timeout(420)
async def test_the_default_scenario_routes_through_the_hardware_drivers(tmp_path: Path) -> None:
    """The default route with the ABB and pads drivers against the simulated cell's devices."""
    scene = load_scene(REPO / "deploy" / "scenarios" / "default.yaml")
    cell_file, calibration = _cell_file(tmp_path)
    recordings = tmp_path / "recordings"
    recordings.mkdir()
    watch = _Watch()
    try:
        summary, truth = await route_once(
            scene,
            "field",
            timeout_s=300,
            cell=CELL,
            env={
                "CABLEROUTE_RWS_PASSWORD": secrets.token_hex(12),
                "RECORDER_OUTPUT_DIR": str(recordings),
            },
            graph=default_graph(HARDWARE_SIM_GRAPH).model_copy(update={"cell_file": cell_file}),
            on_up=watch.start,
        )
    finally:
        await watch.stop()

    # The hardware drivers carried the route: the robot state has EGM's joint angles (the
    # sim driver has none), every move of the simulated robot came from the EGM bridge (one
    # target a cycle, no motion id; the sim driver sends whole paths with the gateway's
    # motion ids) at a rate only a per-cycle stream has, and the raw counts at rest are the
    # cell file's offsets (the sim driver's factory calibration is near 400 counts).
    assert watch.robot is not None
    assert watch.robot.last is not None
    joints = watch.robot.last.joints_rad
    assert joints is not None
    assert joints.shape == (6,)
    assert watch.other_commands == []
    assert watch.first_follow_s is not None
    assert watch.last_follow_s is not None
    streamed_s = watch.last_follow_s - watch.first_follow_s
    assert streamed_s > 5.0
    # One target per 4 ms EGM cycle, where the sim driver sends one path per motion (a few
    # dozen a route): a tenth of 250 Hz tells the two apart even on a machine ten times
    # slower than real time (3 876 in 26.2 s, 148 Hz, was seen at load ~5 on 2 cores).
    assert watch.follows / streamed_s > 25.0, f"{watch.follows} targets in {streamed_s:.1f} s"
    assert watch.first_raw is not None
    counts = watch.first_raw.counts.astype(np.float64)
    assert float(np.max(np.abs(counts - calibration.offset_counts))) < 15.0
    assert float(np.median(np.abs(counts - simulated_calibration(7).offset_counts))) > 100.0

    # No collision: the only touches in the simulated world are of the clip being
    # inserted, while the skill inserts into it.
    assert summary.collisions == 0
    transitions = [e for e in _drain(watch.routing) if e.kind == "transition"]
    windows = _clipping_windows(transitions)
    for event in _drain(watch.events):
        if event.kind != "collision":
            continue
        before = [e.to_state for e in transitions if e.stamp_ns <= event.stamp_ns]
        where = f"{event.detail} while {before[-1] if before else 'idle'}"
        assert CLIP in event.detail, where
        late_ns = int(REPORT_DELAY_S * 1e9)
        assert any(a <= event.stamp_ns <= b + late_ns for a, b in windows), where

    # A definite outcome, and the supervisor's claims match the simulated world.
    assert summary.steps >= 1
    assert summary.max_bending_strain > 0
    assert truth is not None
    if summary.outcome == "routed":
        assert summary.clips_inserted == (2,)
        assert truth.captured == (True, True, True)
    else:
        assert summary.cause in WORLD_REASONS, summary.reason
        assert set(summary.clips_inserted) <= {2}
    assert await asyncio.to_thread(lambda: sorted(recordings.glob("*.mcap")))
