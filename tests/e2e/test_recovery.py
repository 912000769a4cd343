"""Recovery forced with the simulated cell's fault hooks, on the whole graph over Zenoh.

The fixed sizes of the issue: the hose pushed out of the fingers mid-route (straight down
past the fingertips, `SimDisturbance.out_of_fingers`, and held there for `HOLD_S` as a hand
would: held at rest by the fingers it springs straight back between them) and clip 2 built
1 cm from where the scene says. Each must end routed with the clip holding and no
collision. The sweep beside and beyond them (pushes of 1, 2 and 3 cm down, clips 2 and 3 cm
off) only has to end with a named outcome and no collision; where recovery stops working
is in docs/recovery.md.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from services.commands.route import route_once
from shared import keys
from shared.abort_reasons import AbortReason, RecoveryKind
from shared.bus import ZenohBus
from shared.messages import RouteSummary, RoutingStatus, SimDisturbance, SimTruth
from shared.scene import load_scene, parse_scene

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
SCENE = load_scene(REPO / "deploy" / "scenarios" / "default.yaml")
HOLD_S = 1.0
"""How long the push holds the hose: past the sensing after the step it came in."""


async def _pushed(
    tmp_path: Path, cell: str, push: SimDisturbance
) -> tuple[RouteSummary, SimTruth | None, list[int]]:
    """The default route with `push` sent once, in the first step's motion."""
    sent: list[int] = []

    def push_when_moving(bus: ZenohBus, status: RoutingStatus) -> None:
        if status.state == "moving" and status.step >= 1 and not sent:
            bus.publish(keys.topic("sim.disturb").key(cell), push)
            sent.append(status.step)

    summary, truth = await route_once(
        SCENE,
        "field",
        timeout_s=400,
        cell=cell,
        env={"RECORDER_OUTPUT_DIR": str(tmp_path)},
        on_status=push_when_moving,
    )
    return summary, truth, sent


async def _misplaced(
    tmp_path: Path, cell: str, offset_m: tuple[float, float, float]
) -> tuple[RouteSummary, SimTruth | None]:
    """The default route with clip 2 built `offset_m` (world frame) from the scene's place."""
    return await route_once(
        SCENE,
        "field",
        timeout_s=400,
        cell=cell,
        env={
            "RECORDER_OUTPUT_DIR": str(tmp_path),
            "SIM_CELL_CLIP_OFFSETS_M": json.dumps({"1": list(offset_m)}),
        },
    )


def _tally(summary: RouteSummary) -> dict[RecoveryKind, tuple[int, int]]:
    return {t.kind: (t.entered, t.recovered) for t in summary.recoveries}


@pytest.mark.timeout(500)
async def test_a_hose_pushed_out_of_the_fingers_is_found_again(tmp_path: Path) -> None:
    summary, truth, sent = await _pushed(
        tmp_path, "e2e-push", SimDisturbance(out_of_fingers=True, hold_s=HOLD_S)
    )
    assert sent
    assert summary.outcome == "routed", summary.reason
    assert summary.collisions == 0
    entered, recovered = _tally(summary)[RecoveryKind.CABLE_LOST]
    assert entered >= 1
    assert recovered == entered
    assert truth is not None
    assert truth.captured == (True, True, True)


@pytest.mark.timeout(500)
@pytest.mark.parametrize("drop_m", [0.01, 0.02, 0.03])
async def test_pushed_farther_down_the_route_ends_named_and_without_collision(
    tmp_path: Path, drop_m: float
) -> None:
    push = SimDisturbance(displace_cable_m=np.array([0.0, 0.0, -drop_m]), hold_s=HOLD_S)
    summary, _, sent = await _pushed(tmp_path, f"e2e-push{int(drop_m * 100)}", push)
    assert sent
    assert summary.collisions == 0
    assert summary.outcome == "routed" or summary.cause in (
        AbortReason.CABLE_LOST,
        AbortReason.INSERTION_MISSED,
    ), summary.reason


@pytest.mark.timeout(700)
async def test_a_clip_1_cm_from_where_the_scene_says_is_inserted(tmp_path: Path) -> None:
    summary, truth = await _misplaced(tmp_path, "e2e-moved", (0.0, 0.01, 0.0))
    assert summary.outcome == "routed", summary.reason
    assert summary.collisions == 0
    assert truth is not None
    assert truth.captured == (True, True, True)


@pytest.mark.timeout(700)
@pytest.mark.parametrize("across_m", [0.02, 0.03])
async def test_a_clip_farther_off_ends_named_and_without_collision(
    tmp_path: Path, across_m: float
) -> None:
    summary, _ = await _misplaced(tmp_path, f"e2e-moved{int(across_m * 100)}", (0.0, across_m, 0))
    assert summary.collisions == 0
    assert summary.outcome == "routed" or summary.cause in (
        AbortReason.INSERTION_MISSED,
        AbortReason.CABLE_LOST,
    ), summary.reason


@pytest.mark.timeout(500)
@pytest.mark.parametrize("recovery", [True, False], ids=["escape", "no-recovery"])
async def test_configuration_iii_without_reshaping_is_routed_by_the_escape(
    tmp_path: Path, recovery: bool
) -> None:
    """The paper's failure case: Configuration III as committed, reshaping off. Without
    recovery the planner is stuck, as the paper reports; the vortex escape routes it."""
    data = load_scene(REPO / "deploy" / "scenarios" / "config-3.yaml").model_dump(mode="json")
    data["planner"]["field"]["reshape"] = False
    scene = parse_scene(data)
    summary, truth = await route_once(
        scene,
        "field",
        timeout_s=400,
        cell=f"e2e-c3-{int(recovery)}",
        env={"RECORDER_OUTPUT_DIR": str(tmp_path)},
        recovery=recovery,
    )
    assert summary.collisions == 0
    if not recovery:
        assert summary.cause is AbortReason.PLANNER_STUCK, summary.reason
        return
    assert summary.outcome == "routed", summary.reason
    entered, recovered = _tally(summary)[RecoveryKind.ESCAPE]
    assert entered >= 1
    assert recovered == entered
    assert truth is not None
    assert all(truth.captured)
