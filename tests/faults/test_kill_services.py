"""SIGKILL of each service in turn, mid-route, on the simulated cell (the whole graph).

For each victim, while the robot slides along the cable: the robot is stopped within
100 ms plus the time it takes to notice (stated per victim below), no motion is sent from
then until the victim is back, the supervisor resumes once the launcher restarted the
victim (or, for itself and the simulated cell, the route ends aborted with the reason),
and the recording holds the run up to the fault. `pytest -s` prints the measured figures.

How each loss is noticed (the detection time):
- recorder, tactile gateway, shape estimator, field planner: their liveliness token goes
  at once (the router sees the connection close); the supervisor's motion guard looks
  every 20 ms and stops the robot: ≤ 50 ms;
- routing supervisor: the robot gateway's deadmen (heartbeat or keep-alive older than 100 ms);
- robot gateway: the simulated controller's command-link timeout, 250 ms (EGM's);
- sim cell: the simulated robot dies with it (stopped at once); the robot gateway reports
  a running motion stopped once its driver has been silent for 150 ms, and the supervisor
  holds on the stale robot state (0.3 s) and then aborts: the restarted cell is a new world.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import signal
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from mcap.records import Channel
from mcap.records import Message as McapMessage

from services.commands.route import route_once
from services.recorder.drivers.mcap_recover import intact_records
from services.routing_supervisor.machine import WORLD_REASONS
from shared import keys
from shared.bus import ZenohBus
from shared.bus_endpoints import Presence, Subscription
from shared.codec import decode
from shared.deployment.launcher import Launcher
from shared.messages import (
    CommandStatus,
    Empty,
    Health,
    MotionOutcome,
    MotionRequest,
    RoutingStatus,
    SimRobotState,
)
from shared.scene import load_scene
from shared.zenoh_config import client_config

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
STOP_S = 0.1
DETECTION_S = {
    keys.RECORDER: 0.05,
    keys.TACTILE_GATEWAY: 0.05,
    keys.SHAPE_ESTIMATOR: 0.05,
    keys.FIELD_PLANNER: 0.05,
    # the deadmen count from the newest heartbeat and keep-alive, which came before the kill
    keys.ROUTING_SUPERVISOR: 0.1,
    keys.ROBOT_GATEWAY: 0.25,
    keys.SIM_CELL: 0.0,
}
# Kill this far into a slide planned to last at least MIN_MOTION_S: the slowest detection
# (the link timeout, 250 ms) and the stop then fall inside the motion.
INTO_MOTION_S = 0.05
MIN_MOTION_S = 0.45
# The supervisor notices a dead simulated cell by its robot state going stale (0.3 s).
NOTICED_S = {keys.SIM_CELL: 0.3}
# The supervisor may see the victim's token back a little before this probe does.
SEEN_LATER_NS = 100_000_000
# A SIGKILLed recorder loses what it had not flushed: up to its flush period (0.5 s) and
# what it received since, which a loaded machine delays by up to a few hundred ms.
FLUSH_S = 1.0
RESUMING = (
    keys.RECORDER,
    keys.TACTILE_GATEWAY,
    keys.SHAPE_ESTIMATOR,
    keys.FIELD_PLANNER,
    keys.ROBOT_GATEWAY,
)


@dataclass
class KillProbe:
    """Kill `victim` once, mid-motion, and time what follows.

    Rides on `route_once` (`on_up` arms it, `on_status` sees the supervisor's states):
    once the supervisor slides along the cable (state "moving", step ≥ 1) and the
    simulated robot reports that it moves, it SIGKILLs the victim (its pid from its
    health reply) and records, as the publishers' own wall-clock stamps: the first
    `sim/robot` state after the kill that is not moving (the simulated controller's
    clock, so the probe's own latency does not count), the robot gateway's stopped
    motion outcome, the victim's return (its liveliness token again), every motion
    request sent (its stamp and its data's), and the supervisor's states after the kill.
    """

    victim: str
    cell: str
    pid: int | None = None
    killed_ns: int | None = None
    stopped_ns: int | None = None
    gateway_stopped_ns: int | None = None
    gateway_stop_reason: str = ""
    back_ns: int | None = None
    held_ns: int | None = None  # the supervisor's first HOLDING after the kill
    robot_stamps: list[int] = field(default_factory=list)  # every sim/robot state seen
    motions: list[tuple[int, int]] = field(default_factory=list)  # (sent, data) stamps
    states_after: list[str] = field(default_factory=list)
    _moving: asyncio.Event = field(default_factory=asyncio.Event)
    _armed: bool = False
    _long_motion: asyncio.Event = field(default_factory=asyncio.Event)
    _armed_ns: int = 0
    _presence: Presence | None = None
    _sim: Subscription[SimRobotState] | None = None
    _own_bus: ZenohBus | None = None
    _tasks: list[asyncio.Task[None]] = field(default_factory=list)

    async def arm(self, launcher: Launcher, bus: ZenohBus) -> None:
        """`on_up` hook: subscribe, and learn the victim's pid. The simulated robot's states
        come on a session of the probe's own: `route_once` closes its session as soon as
        the robot gateway reports the robot still, which can be before the simulated
        robot's first still state has reached the probe (the stop was then missed)."""
        cell = self.cell
        self._own_bus = await ZenohBus.open(client_config([launcher.endpoint]))
        sim = self._own_bus.subscribe(
            keys.topic("sim.robot").key(cell), SimRobotState, latest_only=False, depth=100_000
        )
        motions = bus.subscribe(
            keys.topic("robot.cmd.motion").key(cell), MotionRequest, latest_only=False
        )
        outcomes = bus.subscribe(
            keys.topic("robot.outcome").key(cell), MotionOutcome, latest_only=False
        )
        presence = bus.watch_alive(keys.alive(cell, self.victim))
        health = await bus.request(
            keys.health(self.victim).key(cell), Empty(), Health, timeout_s=10
        )
        self.pid = health.pid
        self._sim = sim
        self._tasks += [
            asyncio.create_task(self._watch_robot(sim)),
            asyncio.create_task(self._watch_motions(motions)),
            asyncio.create_task(self._watch_outcomes(outcomes)),
        ]
        self._presence = presence

    def on_status(self, bus: ZenohBus, status: RoutingStatus) -> None:
        """`on_status` hook: kill once the supervisor slides along the cable."""
        del bus
        if self.killed_ns is not None:
            self.states_after.append(status.state)
            if status.state == "holding" and self.held_ns is None:
                self.held_ns = status.stamp_ns
        elif status.state == "moving" and status.step >= 1 and not self._armed:
            self._armed = True
            self._armed_ns = status.stamp_ns
            self._moving.clear()
            self._tasks.append(asyncio.create_task(self._kill_when_moving()))

    async def _kill_when_moving(self) -> None:
        """Kill a little way into a slide long enough that the stop, not its end, halts
        the robot."""
        await self._long_motion.wait()
        self._moving.clear()
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(self._moving.wait(), 2.0)
        await asyncio.sleep(INTO_MOTION_S)  # the fault's timing, not a wait for readiness
        if self.pid is None:
            raise RuntimeError("probe not armed")
        self.killed_ns = time.time_ns()
        os.kill(self.pid, signal.SIGKILL)
        if self._presence is not None:
            self._tasks.append(asyncio.create_task(self._watch_back(self._presence)))

    async def _watch_robot(self, sim: Subscription[SimRobotState]) -> None:
        while True:
            self._see_robot(await sim.recv())

    def _see_robot(self, state: SimRobotState) -> None:
        self.robot_stamps.append(state.stamp_ns)
        if state.moving and self.killed_ns is None and state.stamp_ns > self._armed_ns:
            self._moving.set()  # moving on the slide, not on an earlier motion
        elif (
            not state.moving
            and self.killed_ns is not None
            and self.stopped_ns is None
            and state.stamp_ns > self.killed_ns
        ):
            self.stopped_ns = state.stamp_ns

    async def _watch_motions(self, motions: Subscription[MotionRequest]) -> None:
        while True:
            req = await motions.recv()
            self.motions.append((req.stamp_ns, req.data_stamp_ns))
            steps = np.linalg.norm(np.diff(req.positions_m, axis=0), axis=1)
            duration_s = float(steps.sum()) / req.speed_limit_m_s
            if self._armed and duration_s >= MIN_MOTION_S and not self._long_motion.is_set():
                self._armed_ns = req.stamp_ns  # the robot's states of this motion from here
                self._long_motion.set()

    async def _watch_outcomes(self, outcomes: Subscription[MotionOutcome]) -> None:
        while True:
            out = await outcomes.recv()
            if (
                self.killed_ns is not None
                and self.gateway_stopped_ns is None
                and out.kind == "motion"
                and out.status in (CommandStatus.STOPPED, CommandStatus.FAULT)
                and out.stamp_ns > self.killed_ns
            ):
                self.gateway_stopped_ns = out.stamp_ns
                self.gateway_stop_reason = out.reason

    async def _watch_back(self, presence: Presence) -> None:
        """From the kill: the victim's token gone, then back (the launcher restarted it)."""
        token = keys.alive(self.cell, self.victim)
        await presence.wait_gone(token)
        await presence.wait_for({token})
        self.back_ns = time.time_ns()

    def close(self) -> None:
        """Take the robot states already received (`route_once` can return on the robot
        gateway's "still" before this probe's watcher has run on the simulated robot's, in
        its queue: the stop was then missed on a loaded machine), then stop the watchers."""
        while self._sim is not None and (state := self._sim.try_recv()) is not None:
            self._see_robot(state)
        for task in self._tasks:
            task.cancel()
        if self._own_bus is not None:
            self._own_bus.close()

    def motions_between(self, start_ns: int, end_ns: int | None) -> list[tuple[int, int]]:
        """Motion requests sent in [start, end) (end None: to the end)."""
        return [m for m in self.motions if m[0] >= start_ns and (end_ns is None or m[0] < end_ns)]


@pytest.mark.timeout(420)
@pytest.mark.parametrize("victim", list(DETECTION_S))
async def test_sigkill_mid_route(victim: str, tmp_path: Path) -> None:
    scene = load_scene(REPO / "deploy" / "scenarios" / "default.yaml")
    cell = f"kill-{victim.replace('_', '-')}"
    probe = KillProbe(victim, cell)
    try:
        summary, _ = await route_once(
            scene,
            "field",
            timeout_s=300,
            cell=cell,
            env={
                "RECORDER_OUTPUT_DIR": str(tmp_path),
                "ROUTING_SUPERVISOR_HOLD_TIMEOUT_S": "30",
            },
            on_up=probe.arm,
            on_status=probe.on_status,
        )
    finally:
        probe.close()
    killed = probe.killed_ns
    assert killed is not None, "the route ended before the victim could be killed"

    # The robot stopped in time (the simulated robot stops with the simulated cell).
    stopped = killed if victim == keys.SIM_CELL else probe.stopped_ns
    assert stopped is not None, "no stop seen after the kill"
    stop_s = (stopped - killed) / 1e9
    back_s = None if probe.back_ns is None else (probe.back_ns - killed) / 1e9
    phases = ", ".join(
        f"{what} +{(t - killed) / 1e6:.0f} ms"
        for what, t in (
            ("supervisor holding", probe.held_ns),
            ("gateway stopped the motion", probe.gateway_stopped_ns),
            ("robot still", probe.stopped_ns),
        )
        if t is not None
    )
    print(
        f"\nSIGKILL {victim}: {phases}\n  robot stopped {stop_s * 1000:.0f} ms after the kill "
        f"(bound {(DETECTION_S[victim] + STOP_S) * 1000:.0f} ms); back after "
        f"{'-' if back_s is None else f'{back_s:.2f} s'}; "
        f"route {summary.outcome} ({summary.reason or 'all clips in'})"
    )
    assert stop_s <= DETECTION_S[victim] + STOP_S

    # No motion from the moment the loss can be noticed until the victim is back (one sent
    # in the instant before reached no one or was stopped with the rest); none on stale
    # data, ever.
    noticed = killed + int(NOTICED_S.get(victim, DETECTION_S[victim]) * 1e9)
    back = None if probe.back_ns is None else probe.back_ns - SEEN_LATER_NS
    assert not probe.motions_between(noticed, back)
    assert all(sent - data <= 0.3e9 for sent, data in probe.motions)

    assert summary.collisions == 0
    if victim in RESUMING:
        assert "holding" in probe.states_after  # it held ...
        assert probe.back_ns is not None  # ... until the launcher had the victim back ...
        if summary.outcome == "aborted":  # ... and went on: no stale or missing abort
            assert summary.cause in WORLD_REASONS, summary.reason
        else:
            assert summary.clips_inserted == (2,)
    elif victim == keys.ROUTING_SUPERVISOR:
        assert summary.outcome == "aborted"
        assert "routing supervisor went away" in summary.reason
        assert not probe.motions_between(killed, None)  # the new one does not go on alone
    else:  # the simulated cell restarted: a new world, nothing to resume
        assert summary.outcome == "aborted"
        assert summary.reason

    _assert_recorded_up_to(probe, tmp_path, cell, FLUSH_S if victim == keys.RECORDER else 0.0)


def _assert_recorded_up_to(probe: KillProbe, folder: Path, cell: str, lost_s: float) -> None:
    """Every robot state the probe received, stamped up to `lost_s` before the kill, is in
    the recording (the recorder's own death leaves a first file unfinished: it is read up
    to its last intact record)."""
    files = sorted(folder.glob("*.mcap"))
    assert files, "no recording"
    robot_key = keys.topic("sim.robot").key(cell)
    recorded: set[int] = set()
    for path in files:
        channels: set[int] = set()
        problems: list[str] = []
        with path.open("rb") as f:
            for record in intact_records(f, problems):
                if isinstance(record, Channel) and record.topic == robot_key:
                    channels.add(record.id)
                elif isinstance(record, McapMessage) and record.channel_id in channels:
                    recorded.add(decode(robot_key, record.data, SimRobotState).stamp_ns)
    assert probe.killed_ns is not None
    until = probe.killed_ns - int(lost_s * 1e9)
    wanted = {t for t in probe.robot_stamps if probe.killed_ns - 2_000_000_000 < t <= until}
    assert len(wanted) > 100, f"the probe saw only {len(wanted)} robot states before the kill"
    missing = wanted - recorded
    assert not missing, (
        f"{len(missing)} of {len(wanted)} robot states before the fault not recorded"
    )
