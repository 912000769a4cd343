"""A supervisor alive but stuck mid-motion: the robot gateway's motion deadman stops the robot.

The supervisor is a double (`hung_supervisor.py`, a process of its own in the service
runtime) whose motion loop hangs once the robot moves, while its heartbeat goes on; the
simulated cell and the robot gateway are the real services, over real Zenoh on 127.0.0.1
(the launcher's router, scouting off). Each trial is one "route": one motion, then the
hang. Times are the publishers' own wall-clock stamps on this host, from the last
keep-alive the double sent to the simulated controller's first state that is not moving.
`pytest -s` prints them.
"""

from __future__ import annotations

import asyncio
import itertools
import time
from pathlib import Path

import pytest

from services.commands.packaged import default_graph
from shared import keys
from shared.bus import ZenohBus
from shared.bus_endpoints import Subscription
from shared.deployment.launcher import running_cell
from shared.deployment.service_table import ServiceSpec
from shared.messages import (
    CommandStatus,
    Health,
    MotionKeepAlive,
    MotionOutcome,
    OutcomeCause,
    RouteStart,
    SimCommand,
    SimRobotState,
)
from shared.scene import load_scene
from shared.zenoh_config import client_config

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "deploy" / "scenarios" / "default.yaml"
CELL = "hung"
TRIALS = 3
# The robot stops within STOP_BOUND_S of the last keep-alive, derived as for the link cut
# (test_two_hosts.py): the gateway halts it the moment that keep-alive turns DEADMAN_S old;
# the simulated controller applies a halt at the end of the cycle it comes in and reports
# it in that cycle's state; the host adds the deadman timer's wake-up and the halt's hop
# through the router, allowed one cycle. Counted from the keep-alive's sending, not its
# arrival (a cut comes after the last heartbeat's arrival), the keep-alive's own hop to the
# gateway is one more, allowed one cycle too.
DEADMAN_S = 0.1  # deadman_s of both services (the default, set here explicitly)
CYCLE_S = 0.004  # the simulated controller's cycle (sim/robot at 250 Hz, its default)
HOST_LATENCY_S = CYCLE_S
HOPS = 2  # the keep-alive's to the gateway; the halt's to the controller, with the wake-up
STOP_BOUND_S = DEADMAN_S + CYCLE_S + HOPS * HOST_LATENCY_S


async def _first_still(sub: Subscription[SimRobotState], after_ns: int) -> tuple[bool, int, float]:
    """Whether the robot still moved in its first state stamped after `after_ns`; the stamp
    of its first state after that which is not moving; and the longest gap between the
    states from `after_ns` to it (s): the cycle the simulated controller kept."""
    first: bool | None = None
    last_ns, gap_ns = after_ns, 0
    while True:
        state = await sub.recv()
        if state.stamp_ns <= after_ns:
            continue
        first = state.moving if first is None else first
        gap_ns, last_ns = max(gap_ns, state.stamp_ns - last_ns), state.stamp_ns
        if not state.moving:
            return first, state.stamp_ns, gap_ns / 1e9


async def _halt_after(sub: Subscription[SimCommand], after_ns: int) -> int:
    """The stamp of the first halt the robot gateway sent the simulated robot after
    `after_ns`."""
    while True:
        command = await sub.recv()
        if command.kind == "halt" and command.stamp_ns > after_ns:
            return command.stamp_ns


async def _beats_until(sub: Subscription[Health], until_ns: int) -> list[int]:
    """The stamps of the heartbeats not yet taken, up to the first one after `until_ns`
    (awaited)."""
    stamps: list[int] = []
    while not stamps or stamps[-1] <= until_ns:
        stamps.append((await sub.recv()).stamp_ns)
    return stamps


async def _outcome(sub: Subscription[MotionOutcome], motion_id: int) -> MotionOutcome:
    """How motion `motion_id` ended."""
    while True:
        out = await sub.recv()
        mine = out.kind == "motion" and out.command_id == motion_id
        if mine and out.status is not CommandStatus.ACCEPTED:
            return out


@pytest.mark.timeout(300)
async def test_a_supervisor_stuck_mid_motion_has_its_robot_stopped() -> None:
    graph = default_graph()
    double = ServiceSpec(
        name=keys.ROUTING_SUPERVISOR,
        module="tests.faults.hung_supervisor",
        environment={"PYTHONPATH": str(REPO)},
    )
    specs = [graph.service(keys.SIM_CELL), graph.service(keys.ROBOT_GATEWAY), double]
    env = {"CABLEROUTE_SCENE_FILE": str(SCENARIO), "CABLEROUTE_DEADMAN_S": str(DEADMAN_S)}
    scene = load_scene(SCENARIO)
    async with (
        running_cell(specs, cell=CELL, extra_env=env) as launcher,
        await ZenohBus.open(client_config([launcher.endpoint])) as bus,
    ):
        outcomes = bus.subscribe(
            keys.topic("robot.outcome").key(CELL), MotionOutcome, latest_only=False
        )
        alive = bus.subscribe(
            keys.topic("routing.keepalive").key(CELL),
            MotionKeepAlive,
            latest_only=False,
            depth=10_000,
        )
        beats = bus.subscribe(
            keys.heartbeat(keys.ROUTING_SUPERVISOR).key(CELL),
            Health,
            latest_only=False,
            depth=10_000,
        )
        robot = bus.subscribe(
            keys.topic("sim.robot").key(CELL), SimRobotState, latest_only=False, depth=100_000
        )
        commands = bus.subscribe(
            keys.topic("sim.cmd").key(CELL), SimCommand, latest_only=False, depth=100_000
        )
        start_key = keys.topic("routing.cmd.start").key(CELL)
        await bus.wait_for_subscribers(start_key, RouteStart, timeout_s=30)
        await asyncio.wait_for(beats.wait_received(1), 10)
        await asyncio.wait_for(robot.wait_received(1), 10)
        for trial in range(1, TRIALS + 1):  # the double numbers its motions 1, 2, ...
            bus.publish(start_key, RouteStart(route_id=f"hang-{time.time_ns()}", scene=scene))
            out = await asyncio.wait_for(_outcome(outcomes, trial), 30)
            assert out.status is CommandStatus.STOPPED, out.reason
            assert out.cause is OutcomeCause.DEADMAN, out.reason
            sent = [m.stamp_ns for m in iter(alive.try_recv, None) if m.motion_id == trial]
            assert len(sent) >= 2, "the double sent no keep-alive while the robot moved"
            last_ns = sent[-1]
            moving, still_ns, cycle_s = await asyncio.wait_for(_first_still(robot, last_ns), 5)
            halt_ns = await asyncio.wait_for(_halt_after(commands, last_ns), 5)
            stamps = await asyncio.wait_for(_beats_until(beats, still_ns), 5)
            assert len(stamps) >= 2
            gap_s = max(b - a for a, b in itertools.pairwise(stamps)) / 1e9
            stop_s = (still_ns - last_ns) / 1e9
            print(
                f"\nhung supervisor, trial {trial}: robot still {stop_s * 1000:.1f} ms after"
                f" the last keep-alive (gateway: {out.reason!r}); heartbeats at most"
                f" {gap_s * 1000:.1f} ms apart meanwhile; the gateway sent its halt"
                f" {(halt_ns - last_ns) / 1e6:.1f} ms after the last keep-alive; sim/robot states"
                f" at most {cycle_s * 1000:.1f} ms apart (nominal {CYCLE_S * 1000:.0f} ms)"
            )
            assert moving, "the robot stood still already when the keep-alives stopped"
            assert gap_s < DEADMAN_S, (
                f"the double's heartbeat stalled {gap_s * 1000:.0f} ms too: the host starved it"
            )
            assert out.reason.startswith(f"deadman: no keep-alive for motion {trial} for ")
            assert stop_s < STOP_BOUND_S, f"bound {STOP_BOUND_S * 1000:.0f} ms"
