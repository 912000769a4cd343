"""Routes through lossy, jittery device streams, and through the other faults of the
simulated cell: a frozen pad stream (a device that stops answering) and a robot fault.

10 % of the `sim/robot` (250 Hz) and `sim/pads` (100 Hz) messages are lost and the rest
delayed by a uniform 0–50 ms (so they also arrive out of order) for the whole route: every
run routes or aborts with a reason, with no collision, and the faults really were applied
(the simulated cell counts what it dropped). `pytest -s` prints the outcomes.
"""

from __future__ import annotations

import asyncio
import json
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from services.commands.route import route_once
from services.routing_supervisor.machine import WORLD_REASONS
from shared import keys
from shared.bus import ZenohBus
from shared.bus_endpoints import Subscription
from shared.deployment.launcher import Launcher
from shared.messages import Health, RoutingStatus, SimFaults, StreamFaults
from shared.scene import load_scene

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
LOSSY = StreamFaults(drop=0.1, jitter_s=0.05)


@dataclass
class _SimCounters:
    """The simulated cell's heartbeat, for what its fault stages did."""

    cell: str
    beats: Subscription[Health] | None = None

    async def watch(self, launcher: Launcher, bus: ZenohBus) -> None:
        del launcher
        self.beats = bus.subscribe(
            keys.heartbeat(keys.SIM_CELL).key(self.cell), Health, latest_only=True
        )

    def counters(self) -> dict[str, int]:
        last = None if self.beats is None else self.beats.last
        return {} if last is None else last.counters


@pytest.mark.timeout(420)
@pytest.mark.parametrize("seed", [1, 2])
async def test_ten_percent_loss_and_50_ms_jitter_route_or_abort_safely(
    seed: int, tmp_path: Path
) -> None:
    cell = f"lossy-{seed}"
    faults = SimFaults(robot=LOSSY, pads=LOSSY)
    sim = _SimCounters(cell)

    summary, truth = await route_once(
        load_scene(REPO / "deploy" / "scenarios" / "default.yaml"),
        "field",
        timeout_s=300,
        cell=cell,
        env={
            "RECORDER_OUTPUT_DIR": str(tmp_path),
            "SIM_CELL_SEED": str(seed),
            "SIM_CELL_FAULTS": json.dumps(
                faults.model_dump(mode="json", exclude={"seq", "stamp_ns"})
            ),
        },
        on_up=sim.watch,
    )
    counts = sim.counters()
    print(
        f"\n10 % loss, 50 ms jitter, seed {seed}: {summary.outcome} "
        f"({summary.reason or 'all clips in'}); sim dropped {counts.get('robot_dropped')} robot "
        f"states and {counts.get('pads_dropped')} pad frames"
    )
    assert counts.get("robot_dropped", 0) > 100
    assert counts.get("pads_dropped", 0) > 20
    assert summary.collisions == 0
    assert summary.reason or summary.outcome == "routed"
    assert truth is not None
    if summary.outcome == "routed":
        assert truth.captured == (True, True, True)


@dataclass
class _FreezePads:
    """Freezes the pad stream once the robot slides along the cable; thaws it 1 s later."""

    cell: str = ""
    states_after: list[str] = field(default_factory=list)
    frozen: bool = False
    _task: asyncio.Task[None] | None = None

    def on_status(self, bus: ZenohBus, status: RoutingStatus) -> None:
        if self.frozen:
            self.states_after.append(status.state)
        elif status.state == "moving" and status.step >= 1:
            self.frozen = True
            self._task = asyncio.get_running_loop().create_task(self._freeze_then_thaw(bus))

    async def _freeze_then_thaw(self, bus: ZenohBus) -> None:
        key = keys.topic("sim.fault").key(self.cell)
        bus.publish(key, SimFaults(pads=StreamFaults(frozen=True)))
        await asyncio.sleep(1.0)  # the fault's duration, not a wait for readiness
        bus.publish(key, SimFaults())


@pytest.mark.timeout(420)
async def test_a_pad_stream_frozen_for_a_second_holds_then_resumes(tmp_path: Path) -> None:
    probe = _FreezePads(cell="frozen-pads")
    summary, truth = await route_once(
        load_scene(REPO / "deploy" / "scenarios" / "default.yaml"),
        "field",
        timeout_s=300,
        cell=probe.cell,
        env={"RECORDER_OUTPUT_DIR": str(tmp_path)},
        on_status=probe.on_status,
    )
    print(f"\npads frozen 1 s: {summary.outcome} ({summary.reason or 'all clips in'})")
    assert probe.frozen
    assert "holding" in probe.states_after
    assert summary.collisions == 0
    if summary.outcome == "aborted":  # not for the freeze: it held and went on
        assert summary.cause in WORLD_REASONS, summary.reason
    else:
        assert truth is not None
        assert truth.captured == (True, True, True)


@pytest.mark.timeout(420)
async def test_a_robot_fault_mid_route_aborts_it(tmp_path: Path) -> None:
    cell = "robot-fault"
    sent: list[bool] = []

    def on_status(bus: ZenohBus, status: RoutingStatus) -> None:
        if status.state == "moving" and status.step >= 1 and not sent:
            sent.append(True)
            bus.publish(
                keys.topic("sim.fault").key(cell), SimFaults(robot_fault="joint 3 overheated")
            )

    summary, _ = await route_once(
        load_scene(REPO / "deploy" / "scenarios" / "default.yaml"),
        "field",
        timeout_s=300,
        cell=cell,
        env={"RECORDER_OUTPUT_DIR": str(tmp_path)},
        on_status=on_status,
    )
    assert sent
    assert summary.outcome == "aborted"
    assert "joint 3 overheated" in summary.reason
    assert summary.collisions == 0
