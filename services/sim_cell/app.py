"""The simulated cell service: owns the MuJoCo world and steps it in real time.

Every cycle (1/robot_rate_hz, 4 ms by default) it applies the commands that arrived on
`sim/cmd`, steps the physics by the cycle's worth of 1 ms steps (in a worker thread),
applies those that arrived meanwhile (both at the same simulated instant, the cycle's
end: a halt that comes during the step is in this cycle's state), and publishes
`sim/robot` (like EGM feedback); at tactile_rate_hz it publishes `sim/pads` (pad
forces averaged over the frame); at truth_rate_hz the ground truth `sim/truth`; events
(capture, release, collision) on `sim/event` as they happen. A clip captures the hose when
the gripper brings the right stretch of hose into it (`SimWorld.try_capture`), tried only
while the TCP is within `capture_reach_m` of an uncaptured intermediate clip. If the
physics falls behind real time the cycle is not made up (no bursts); overruns are counted.

Like a robot controller's EGM link, the robot halts with a fault when the driver sends no
command for `link_timeout_s` while it moves; the next command clears that fault. Faults
for tests (`services/sim_cell/faults.py`: dropped, delayed, duplicated, reordered or frozen
`sim/robot` and `sim/pads` messages, a controller fault) come from the settings at start
and from `sim/fault` while running; a `sim/disturb` pushes the hose between the pads once
(`SimWorld.disturb`), and `clip_offsets_m` builds clips away from the scene's positions
(docs/faults.md).
"""

from __future__ import annotations

import asyncio
import logging
import math
from dataclasses import dataclass

import numpy as np

from services.sim_cell.clip_offsets import offset_clips
from services.sim_cell.events import CableCaptured, CableLeftClip, HoseDisturbed
from services.sim_cell.faults import FaultyStream
from services.sim_cell.settings import Settings
from services.sim_cell.world import SimWorld
from shared import keys
from shared.bus_endpoints import Subscription
from shared.bus_protocol import Bus
from shared.cell_config import gripper_of
from shared.errors import DriverError
from shared.messages import (
    Pose,
    SimCommand,
    SimContact,
    SimDisturbance,
    SimEvent,
    SimFaults,
    SimPadForces,
    SimRobotState,
    SimTruth,
)
from shared.runtime import ServiceContext, service_main
from shared.scene import Scene, load_scene

log = logging.getLogger("cableroute.sim_cell")


@dataclass(frozen=True)
class Inputs:
    """What the cell takes from the bus each cycle: commands, fault settings, disturbances."""

    commands: Subscription[SimCommand]
    faults: Subscription[SimFaults]
    disturbances: Subscription[SimDisturbance]

    @classmethod
    def subscribe(cls, bus: Bus, cell: str) -> Inputs:
        """Subscribe to `sim/cmd`, `sim/fault` and `sim/disturb` of ``cell``, every sample."""
        return cls(
            bus.subscribe(keys.topic("sim.cmd").key(cell), SimCommand, latest_only=False),
            bus.subscribe(keys.topic("sim.fault").key(cell), SimFaults, latest_only=False),
            bus.subscribe(keys.topic("sim.disturb").key(cell), SimDisturbance, latest_only=False),
        )


class SimCell:
    """The world plus the bookkeeping of commands and publications."""

    def __init__(self, ctx: ServiceContext, settings: Settings, scene: Scene, world: SimWorld):
        self.ctx = ctx
        self.settings = settings
        self.scene = scene
        self.world = world
        cell = settings.cell
        self.robot_key = keys.topic("sim.robot").key(cell)
        self.pads_key = keys.topic("sim.pads").key(cell)
        self.truth_key = keys.topic("sim.truth").key(cell)
        self.event_key = keys.topic("sim.event").key(cell)
        self.motion_id = 0
        self._near_logged: dict[int, float] = {}
        self.robot_out: FaultyStream[SimRobotState] = FaultyStream(
            np.random.default_rng([settings.seed, 1])
        )
        self.pads_out: FaultyStream[SimPadForces] = FaultyStream(
            np.random.default_rng([settings.seed, 2])
        )
        self.robot_fault: str | None = None
        self.link_fault: str | None = None
        self.last_command_s = ctx.clock.monotonic()
        # Frames are due on the simulation clock, so 100 Hz stays 100 Hz whatever the ratio
        # to the robot rate (250 / 100 is not a whole number of cycles).
        self.next_pads_s = self.next_truth_s = world.time_s
        self.set_faults(settings.faults)

    def set_faults(self, faults: SimFaults) -> None:
        """Inject these faults from now on."""
        self.robot_out.set_faults(faults.robot)
        self.pads_out.set_faults(faults.pads)
        self.robot_fault = faults.robot_fault
        if faults.robot_fault is not None:
            self.world.stop()  # a controller fault stops the robot
        injected = faults.model_dump(mode="json", exclude={"seq", "stamp_ns"})
        level = (
            logging.INFO
            if injected == SimFaults().model_dump(mode="json", exclude={"seq", "stamp_ns"})
            else logging.WARNING
        )
        log.log(level, "faults set", extra={"faults": injected})

    def check_link(self, now_s: float) -> None:
        """Halt with a fault when the driver fell silent while the robot moves."""
        silent_s = now_s - self.last_command_s
        if not self.world.motion_done and silent_s > self.settings.link_timeout_s:
            self.world.stop()
            self.link_fault = f"command link lost: no command for {silent_s * 1000:.0f} ms"
            self.ctx.counters["link_timeouts"] = self.ctx.counters.get("link_timeouts", 0) + 1
            log.warning("robot halted", extra={"reason": self.link_fault})

    def apply(self, cmd: SimCommand) -> None:
        """Apply one command to the world; a bad command is logged and refused."""
        w = self.world
        self.last_command_s = self.ctx.clock.monotonic()
        self.link_fault = None  # the driver is back: like restarting EGM
        try:
            if cmd.kind == "keepalive":
                return
            if self.robot_fault is not None and cmd.kind == "follow":
                raise ValueError(f"robot fault: {self.robot_fault}")
            if cmd.kind == "halt":
                w.stop()
            elif cmd.kind == "follow":
                if cmd.positions_m is None or cmd.orientations_wxyz is None or not cmd.speed_m_s:
                    raise ValueError("follow needs positions, orientations and a speed")
                w.stop()
                for p, q in zip(cmd.positions_m, cmd.orientations_wxyz, strict=True):
                    w.move_linear(p, q, cmd.speed_m_s)
                self.motion_id = cmd.motion_id
            elif cmd.kind == "gripper":
                if cmd.opening_m == 0.0 and cmd.max_force_n is not None:
                    w.set_gripper(pinch_force_n=cmd.max_force_n)  # close on it with that force
                else:
                    w.set_gripper(cmd.opening_m, cmd.max_force_n)
        except (ValueError, DriverError) as exc:
            self.ctx.counters["bad_commands"] = self.ctx.counters.get("bad_commands", 0) + 1
            log.warning("command refused", extra={"kind": cmd.kind, "error": str(exc)})

    def disturb(self, push: SimDisturbance) -> None:
        """Push the hose between the pads once; a push the world cannot do is logged."""
        w = self.world
        try:
            given = push.displace_cable_m  # None: out_of_fingers (the message has one of two)
            done = w.disturb(w.out_of_fingers_m() if given is None else given, push.hold_s)
        except (ValueError, DriverError) as exc:
            self.ctx.counters["bad_disturbances"] = self.ctx.counters.get("bad_disturbances", 0) + 1
            log.warning("disturbance refused", extra={"seq": push.seq, "error": str(exc)})
            return
        self.ctx.counters["disturbances"] = self.ctx.counters.get("disturbances", 0) + 1
        log.warning(
            "disturbance applied",
            extra={
                "seq": push.seq,
                "displacement_e_mm": np.round(done.displacement_e_m * 1000, 2).tolist(),
                "arc_m": round(done.arc_m, 4),
                "moved_vertices": done.moved,
                "reach_m": [round(r, 3) for r in done.reach_m],
            },
        )

    def take_commands(self, inputs: Inputs) -> None:
        """Apply every command, fault setting and disturbance that has arrived, in order."""
        while (cmd := inputs.commands.try_recv()) is not None:
            self.apply(cmd)
        while (injected := inputs.faults.try_recv()) is not None:
            self.set_faults(injected)
        while (push := inputs.disturbances.try_recv()) is not None:
            self.disturb(push)

    async def cycle(self, inputs: Inputs, steps: int) -> None:
        """One control cycle: commands, `steps` physics steps, the commands that came during
        them, then the publications due."""
        w = self.world
        self.take_commands(inputs)
        self.check_link(self.ctx.clock.monotonic())
        await asyncio.to_thread(w.step, steps)
        self.take_commands(inputs)
        self.try_captures()
        self.publish_robot()
        if w.time_s >= self.next_pads_s - 1e-9:
            self.publish_pads()
            self.next_pads_s += 1.0 / self.settings.tactile_rate_hz
        if w.time_s >= self.next_truth_s - 1e-9:
            self.publish_truth()
            self.next_truth_s += 1.0 / self.settings.truth_rate_hz
        self.send_due()
        self.publish_events()

    def try_captures(self) -> None:
        """Let a clip take the hose when the gripper has brought it there."""
        tcp, _ = self.world.tcp_pose()
        captured = self.world.captured()
        for i in range(1, len(self.scene.clips) - 1):
            if i in captured:
                continue
            clip = np.asarray(self.scene.clips[i].position_m)
            near = float(np.linalg.norm(tcp[:2] - clip[:2])) < self.settings.capture_reach_m
            if near and not self.world.try_capture(i):
                self._log_miss(i, clip)

    def _log_miss(self, i: int, clip: np.ndarray) -> None:
        """Say where the hose is while the gripper is near a clip that has not taken it."""
        if self._near_logged.get(i, -1e9) + 0.5 > self.world.time_s:
            return
        self._near_logged[i] = self.world.time_s
        site = next(c for c in self.world.cell.capture_sites if c.clip_index == i)
        point, tangent = self.world.hose_point(site.arc_m)
        log.info(
            "gripper near a clip, hose not in it",
            extra={
                "clip": i + 1,
                "miss_m": np.round(point - clip, 4).tolist(),
                "tangent": np.round(tangent, 3).tolist(),
            },
        )

    def publish_robot(self) -> None:
        """The simulated EGM feedback."""
        w = self.world
        pos, quat = w.tcp_pose()
        contacts = tuple(
            SimContact(
                body=c.gripper_part,
                solid=c.solid,
                solid_index=c.solid_index,
                position_m=c.position_m,
                depth_m=max(c.depth_m, 0.0),
                force_n=max(c.force_n, 0.0),
            )
            for c in w.collisions()
        )
        now = self.ctx.clock.monotonic()
        self.robot_out.offer(
            now,
            SimRobotState(
                sim_time_s=w.time_s,
                tcp=Pose.of(pos, quat / np.linalg.norm(quat)),
                gripper_opening_m=max(w.gripper_opening_m(), 0.0),
                moving=not w.motion_done,
                motion_id=self.motion_id,
                contacts=contacts,
                fault=self.robot_fault or self.link_fault,
                link_lost=self.robot_fault is None and self.link_fault is not None,
            ),
        )

    def publish_pads(self) -> None:
        """Pad forces averaged since the last frame."""
        forces = self.world.pad_forces(reset=True)
        self.pads_out.offer(
            self.ctx.clock.monotonic(),
            SimPadForces(sim_time_s=self.world.time_s, forces_n=np.maximum(forces, 0.0)),
        )

    def send_due(self) -> None:
        """Publish what the fault stages release now (everything, without faults)."""
        now = self.ctx.clock.monotonic()
        for state in self.robot_out.due(now):
            self.ctx.bus.publish(self.robot_key, state, reliable=False)
        for frame in self.pads_out.due(now):
            self.ctx.bus.publish(self.pads_key, frame, reliable=False)
        for name, stream in (("robot", self.robot_out), ("pads", self.pads_out)):
            c = stream.counts
            self.ctx.counters.update(
                {
                    f"{name}_dropped": c.dropped,
                    f"{name}_duplicated": c.duplicated,
                    f"{name}_reordered": c.reordered,
                    f"{name}_frozen": c.frozen,
                }
            )

    def publish_truth(self) -> None:
        """The hose centreline and the clips holding it."""
        w = self.world
        captured = w.captured()
        n = len(self.scene.clips)
        flags = tuple(i in (0, n - 1) or i in captured for i in range(n))
        self.ctx.bus.publish(
            self.truth_key,
            SimTruth(
                sim_time_s=w.time_s,
                centreline_m=w.hose_centreline(),
                captured=flags,
                clip_forces_n=np.asarray(w.clip_forces(), dtype=np.float64)[1:-1].reshape(-1, 3),
            ),
            reliable=False,
        )

    def publish_events(self) -> None:
        """Capture, release, collision and disturbance events since the last cycle."""
        for e in self.world.events():
            if isinstance(e, CableCaptured):
                msg = SimEvent(
                    sim_time_s=e.time_s,
                    kind="captured",
                    clip=e.clip_index,
                    detail=f"{e.error_m * 1000:.1f} mm from the clip point, "
                    f"{e.arc_offset_m * 1000:+.1f} mm of arc from s_i",
                )
            elif isinstance(e, CableLeftClip):
                msg = SimEvent(
                    sim_time_s=e.time_s,
                    kind="left_clip",
                    clip=e.clip_index,
                    detail=f"pulled out with {e.force_n:.2f} N",
                )
            elif isinstance(e, HoseDisturbed):
                x, y, z = (1000.0 * e.displacement_e_m).tolist()
                before, after = e.reach_m
                msg = SimEvent(
                    sim_time_s=e.time_s,
                    kind="disturbed",
                    detail=f"hose between the pads (arc {e.arc_m:.3f} m) pushed by "
                    f"({x:.1f}, {y:.1f}, {z:.1f}) mm in the TCP frame; {e.moved} vertices, "
                    f"fading over {before:.3f} m before and {after:.3f} m after",
                )
            else:
                msg = SimEvent(
                    sim_time_s=e.time_s,
                    kind="collision",
                    detail=f"{e.gripper_part} touched {e.solid} {e.solid_index + 1} "
                    f"({e.depth_m * 1000:.2f} mm, {e.force_n:.2f} N)",
                )
            log.info("sim event", extra={"kind": msg.kind, "clip": msg.clip, "detail": msg.detail})
            self.ctx.bus.publish(self.event_key, msg)


def tcp_start(scene: Scene, height_m: float) -> tuple[float, float, float]:
    """Where the gripper waits at the start: above the hose just past clip 1."""
    c = scene.clips[0]
    ux, uy = math.cos(c.heading_rad), math.sin(c.heading_rad)
    d = 0.06
    x, y, z = c.position_m
    return (x + d * ux, y + d * uy, z + height_m)


async def run(ctx: ServiceContext) -> None:
    """Build the world, then step it in real time until stopped."""
    settings = ctx.settings
    if not isinstance(settings, Settings):
        raise TypeError("sim_cell needs its own Settings")
    scene = offset_clips(load_scene(settings.scene_file), settings.clip_offsets_m)
    if settings.clip_offsets_m:
        log.warning(
            "clips built away from the scene",
            extra={"offsets_m": {str(i): list(o) for i, o in settings.clip_offsets_m.items()}},
        )
    world = await asyncio.to_thread(
        SimWorld,
        scene,
        gripper_of(settings.cell_file),
        rng=np.random.default_rng(settings.seed),
        n_edges=settings.n_edges,
        settle_s=settings.settle_s,
        tcp_start_m=tcp_start(scene, settings.tcp_start_height_m),
    )
    cell = SimCell(ctx, settings, scene, world)
    inputs = Inputs.subscribe(ctx.bus, settings.cell)
    period = 1.0 / settings.robot_rate_hz
    steps = max(round(period / world.timestep_s), 1)
    ctx.counters.update(cycles=0, overruns=0)
    ctx.ready()
    deadline = ctx.clock.monotonic()
    cycle = 0
    while True:
        await cell.cycle(inputs, steps)
        cycle += 1
        ctx.counters["cycles"] = cycle
        deadline += period
        now = ctx.clock.monotonic()
        if now > deadline + period:  # behind real time: do not burst to catch up
            ctx.counters["overruns"] += 1
            deadline = now
        await ctx.clock.sleep_until(deadline)


def main(argv: list[str] | None = None) -> None:
    """Entry point of `python -m services.sim_cell`."""
    service_main(Settings, run, argv)
