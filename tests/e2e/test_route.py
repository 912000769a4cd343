"""Routes on the simulated cell through the real services over Zenoh (the whole graph)."""

from __future__ import annotations

import asyncio
import contextlib
import os
import signal
from pathlib import Path

import pytest

from services.commands.route import route_once
from services.recorder.drivers.mcap_read import iter_recorded
from services.routing_supervisor.settings import Settings as SupervisorSettings
from shared import keys
from shared.abort_reasons import AbortReason, RecoveryKind
from shared.bus import ZenohBus
from shared.messages import (
    Empty,
    GripperCommand,
    Health,
    RoutingEvent,
    RoutingStatus,
    StopCommand,
)
from shared.scene import load_scene

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.timeout(420)
async def test_the_default_scenario_is_routed(tmp_path: Path) -> None:
    """The default route, checked against the simulated truth: routed, clip 2 inserted and
    holding the tube at the end, no collision, a finished recording.

    (Before the insertion came down beside the clip's axis this test also let the route
    abort for a reason of the cable and the world; 16 of 16 `cableroute route` runs of the
    default scenario at 3278615 were routed with the clip holding.)
    """
    scene = load_scene(REPO / "deploy" / "scenarios" / "default.yaml")
    summary, truth = await route_once(
        scene, "field", timeout_s=300, cell="e2e", env={"RECORDER_OUTPUT_DIR": str(tmp_path)}
    )
    assert summary.outcome == "routed", summary.reason
    assert summary.clips_inserted == (2,)
    assert summary.collisions == 0
    assert summary.steps >= 1
    assert summary.max_bending_strain > 0
    assert truth is not None
    assert truth.captured == (True, True, True)  # the clip holds the hose at the end
    recordings = await asyncio.to_thread(lambda: sorted(tmp_path.glob("*.mcap")))
    assert recordings


@pytest.mark.timeout(420)
async def test_an_operator_stop_aborts_the_route(tmp_path: Path) -> None:
    scene = load_scene(REPO / "deploy" / "scenarios" / "default.yaml")
    sent: list[str] = []

    def stop_when_moving(bus: ZenohBus, status: RoutingStatus) -> None:
        if status.state == "moving" and not sent:
            bus.publish(
                keys.topic("robot.cmd.stop").key("e2e-stop"),
                StopCommand(reason="test", source="operator"),
            )
            sent.append(status.state)

    summary, _ = await route_once(
        scene,
        "field",
        timeout_s=300,
        cell="e2e-stop",
        env={"RECORDER_OUTPUT_DIR": str(tmp_path)},
        on_status=stop_when_moving,
    )
    assert sent
    assert summary.outcome == "aborted"
    assert summary.cause is AbortReason.OPERATOR_STOP, summary.reason
    assert summary.clips_inserted == ()


@pytest.mark.timeout(420)
async def test_past_the_post_in_configuration_iii_the_fingers_are_kept_at_d(
    tmp_path: Path,
) -> None:
    """The field pulls the cable aside past the post: those steps, the sensing after them
    and the step off the post keep the fingers at D with the stronger force, every other
    step and sensing has the sliding force, and no finger touches the post (at the sliding
    force the cable pushed the gripper open and a finger into the post)."""
    scene = load_scene(REPO / "deploy" / "scenarios" / "config-3.yaml")
    cell = "e2e-past"
    summary, _ = await route_once(
        scene, "field", timeout_s=300, cell=cell, env={"RECORDER_OUTPUT_DIR": str(tmp_path)}
    )
    assert summary.collisions == 0, summary.reason
    fields = SupervisorSettings.model_fields
    past, slide = fields["past_solid_force_n"].default, fields["slide_force_n"].default
    (recording,) = await asyncio.to_thread(lambda: sorted(tmp_path.glob("*.mcap")))
    wanted = [keys.topic("routing.event").key(cell), keys.topic("robot.cmd.gripper").key(cell)]
    seen: list[str | float] = []  # the states entered ("… kept": fingers kept at D), forces
    for sample in iter_recorded(recording, wanted):
        msg = sample.decode()
        if isinstance(msg, GripperCommand):
            seen.append(msg.max_force_n)
        elif isinstance(msg, RoutingEvent) and msg.kind == "transition":
            kept = "kept at D" in msg.detail
            seen.append(f"{msg.to_state} kept" if kept else msg.to_state)
    assert "moving kept" in seen, "no step passed close to a solid"
    assert "sensing kept" in seen
    for i, item in enumerate(seen):
        if item in ("moving kept", "sensing kept"):
            assert _force_on_entering(seen, i) == past, (i, seen)
        elif item in ("moving", "sensing"):
            assert _force_on_entering(seen, i) == slide, (i, seen)


def _force_on_entering(seen: list[str | float], i: int) -> float | None:
    """The force limit in effect once the state entered at `seen[i]` has sent its gripper
    commands (those before the next transition)."""
    force = next((f for f in reversed(seen[:i]) if isinstance(f, float)), None)
    for item in seen[i + 1 :]:
        if not isinstance(item, float):
            break
        force = item
    return force


@pytest.mark.timeout(420)
@pytest.mark.parametrize("recovery", [True, False], ids=["recovering", "no-recovery"])
async def test_opening_the_fingers_mid_route_loses_the_cable(
    tmp_path: Path, recovery: bool
) -> None:
    """The fingers opened wide during the first step: the next sensing finds no cable. With
    recovery the cable is found again where S_F puts it and the route ends routed, with the
    clip holding and no collision; without, the route ends as a lost cable."""
    scene = load_scene(REPO / "deploy" / "scenarios" / "default.yaml")
    sent: list[int] = []
    cell = f"e2e-lost-{int(recovery)}"

    def open_when_moving(bus: ZenohBus, status: RoutingStatus) -> None:
        if status.state == "moving" and status.step >= 1 and not sent:
            bus.publish(
                keys.topic("robot.cmd.gripper").key(cell),
                GripperCommand(command_id=10_000, opening_m=0.04, max_force_n=5.0),
            )
            sent.append(status.step)

    summary, truth = await route_once(
        scene,
        "field",
        timeout_s=300,
        cell=cell,
        env={"RECORDER_OUTPUT_DIR": str(tmp_path)},
        on_status=open_when_moving,
        recovery=recovery,
    )
    assert sent
    tallies = {t.kind: (t.entered, t.recovered) for t in summary.recoveries}
    if not recovery:
        assert summary.outcome == "aborted"
        assert summary.cause is AbortReason.CABLE_LOST, summary.reason
        assert tallies == {}
        return
    assert summary.outcome == "routed", summary.reason
    assert summary.collisions == 0
    assert tallies == {RecoveryKind.CABLE_LOST: (1, 1)}
    assert truth is not None
    assert truth.captured == (True, True, True)


@pytest.mark.timeout(420)
async def test_frozen_tactile_gateway_holds_then_aborts_as_stale(tmp_path: Path) -> None:
    scene = load_scene(REPO / "deploy" / "scenarios" / "default.yaml")
    frozen: list[int] = []

    def freeze_when_moving(bus: ZenohBus, status: RoutingStatus) -> None:
        if status.state == "moving" and not frozen:
            frozen.append(0)
            asyncio.get_running_loop().create_task(_freeze(bus, frozen))
        if status.outcome is not None and len(frozen) == 2:
            _thaw(frozen[1])  # let it stop cleanly with the cell

    summary, _ = await route_once(
        scene,
        "field",
        timeout_s=300,
        cell="e2e-stale",
        env={"RECORDER_OUTPUT_DIR": str(tmp_path), "ROUTING_SUPERVISOR_HOLD_TIMEOUT_S": "2"},
        on_status=freeze_when_moving,
    )
    assert len(frozen) == 2  # it was frozen (the cell is down now; thawing is harmless)
    _thaw(frozen[1])
    assert summary.outcome == "aborted"
    assert summary.cause is AbortReason.SERVICE_MISSING, summary.reason
    assert "tactile" in summary.reason


def _thaw(pid: int) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.kill(pid, signal.SIGCONT)


async def _freeze(bus: ZenohBus, frozen: list[int]) -> None:
    """SIGSTOP the tactile gateway: alive to Zenoh, silent on its streams."""
    health = await bus.request(
        keys.health(keys.TACTILE_GATEWAY).key("e2e-stale"), Empty(), Health, timeout_s=5
    )
    os.kill(health.pid, signal.SIGSTOP)
    frozen.append(health.pid)
