"""The cell on two hosts joined only through Zenoh: a route across, and the link cut.

Two Linux network namespaces are the two hosts, joined by a veth pair on private
addresses. The planning host runs the cell's router (listening on its veth address) and
the recorder, estimator, planner and supervisor; the robot host runs its own router,
linked to the cell's router across the veth, and the sim cell and both gateways as its
clients. The robot side needs a router of its own: with the gateways talking to the sim
cell (or the robot controller) through a router on the other host, a cut link would also
cut the gateway from the robot it has to stop. Both routers run the deployed configuration
for two hosts (`cableroute deploy zenoh --two-hosts`: authentication, each host's access
control, and the link's): every service logs in with its host's password, the robot
host's router logs in to the cell PC's as the link user, and the cell PC's router is known
to the robot host's by the veth it is reached over. Each launcher runs its children under
`ip netns exec HOST`; the test's own sessions reach each host's router over a Unix socket
(a file, not in any network namespace), logged in as the operator of that host. The cut is one
SIOCSIFFLAGS call on a socket of the planning host, stamped just before it (no datagram
crossed after the stamp). Running `ip` for it stamped the cut before a fork, an exec and
a netns switch: a heartbeat crossed 20 ms after that stamp on a loaded machine.

Without root, without `ip` or where `ip netns add` fails, the tests skip with the reason.
"""

from __future__ import annotations

import asyncio
import contextlib
import ctypes
import fcntl
import os
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import AsyncIterator, Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import zenoh

from services.commands.packaged import default_graph
from services.routing_supervisor.machine import WORLD_REASONS
from shared import keys
from shared.bus import ZenohBus
from shared.bus_endpoints import Subscription
from shared.deployment.launcher import running_cell
from shared.deployment.router_process import RouterProcess
from shared.deployment.zenoh_credentials import user_env
from shared.deployment.zenoh_link import (
    HOSTS,
    LINK_USER,
    Host,
    dictionary_of,
    render_link_router_json5,
    write_two_host_credentials,
)
from shared.messages import (
    CommandStatus,
    Health,
    MotionOutcome,
    MotionRequest,
    OutcomeCause,
    RouteStart,
    RouteSummary,
    RoutingStatus,
    SimCommand,
    SimRobotState,
    SimTruth,
)
from shared.scene import Scene, load_scene
from shared.zenoh_config import client_config

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "deploy" / "scenarios" / "default.yaml"
ROBOT_SIDE = ("sim_cell", "tactile_gateway", "robot_gateway")
PLANNING_SIDE = ("recorder", "shape_estimator", "field_planner", "routing_supervisor")
PLANNING_IP = "10.77.0.1"
ROBOT_IP = "10.77.0.2"
PORT = 7447
# The robot stops within STOP_BOUND_S of the cut: the gateway halts it the moment the newest
# heartbeat or motion keep-alive (which crossed before the cut) turns DEADMAN_S old; the
# simulated controller applies a halt at the end of the cycle it comes in and reports it in
# that cycle's state; the robot host adds its own delays (the deadman's wake-up, the halt's
# hop through its router), allowed one cycle. Their period is no term: the last of each
# crosses 0 to 20 ms before the cut, which only makes the stop come earlier.
DEADMAN_S = 0.1  # the robot gateway's deadman_s (its default, set here explicitly)
CYCLE_S = 0.004  # the simulated controller's cycle (sim/robot at 250 Hz, its default)
HOST_LATENCY_S = CYCLE_S
STOP_BOUND_S = DEADMAN_S + CYCLE_S + HOST_LATENCY_S
ROUTE_TIMEOUT_S = 300.0
LONG_MOTION_S = 2 * STOP_BOUND_S  # cut as such a motion starts: its stop lands inside it
_CLONE_NEWNET = 0x40000000
_SIOCGIFFLAGS, _SIOCSIFFLAGS, _IFF_UP = 0x8913, 0x8914, 0x1


@dataclass(frozen=True)
class Hosts:
    """Two network namespaces joined by a veth pair."""

    planning: str
    robot: str
    planning_dev: str
    robot_dev: str

    @staticmethod
    def exec_in(namespace: str) -> tuple[str, ...]:
        """The command prefix that runs a program on that host."""
        return ("ip", "netns", "exec", namespace)


def _ip(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["ip", *args], capture_output=True, text=True, timeout=10, check=False)


def _why_no_namespaces() -> str | None:
    if not sys.platform.startswith("linux"):
        return "network namespaces are Linux only"
    if shutil.which("ip") is None:
        return "no `ip` command (iproute2)"
    if os.geteuid() != 0:
        return "creating network namespaces needs root"
    return None


def _make(hosts: Hosts) -> None:
    """Both namespaces, the veth pair between them, addresses, links up; raise on failure."""
    steps = [
        ("netns", "add", hosts.planning),
        ("netns", "add", hosts.robot),
        ("link", "add", hosts.planning_dev, "type", "veth", "peer", "name", hosts.robot_dev),
        ("link", "set", hosts.planning_dev, "netns", hosts.planning),
        ("link", "set", hosts.robot_dev, "netns", hosts.robot),
        ("-n", hosts.planning, "addr", "add", f"{PLANNING_IP}/24", "dev", hosts.planning_dev),
        ("-n", hosts.robot, "addr", "add", f"{ROBOT_IP}/24", "dev", hosts.robot_dev),
        ("-n", hosts.planning, "link", "set", "lo", "up"),
        ("-n", hosts.robot, "link", "set", "lo", "up"),
        ("-n", hosts.planning, "link", "set", hosts.planning_dev, "up"),
        ("-n", hosts.robot, "link", "set", hosts.robot_dev, "up"),
    ]
    for step in steps:
        done = _ip(*step)
        if done.returncode != 0:
            raise OSError(f"ip {' '.join(step)}: {done.stderr.strip()}")


def _socket_on(namespace: str) -> socket.socket:
    """A datagram socket of that host's network stack, made on a thread that enters it."""
    made: list[socket.socket] = []
    errors: list[OSError] = []

    def enter() -> None:  # setns moves only this thread, which ends right after
        libc = ctypes.CDLL(None, use_errno=True)
        with open(f"/run/netns/{namespace}", "rb") as ns:
            if libc.setns(ns.fileno(), _CLONE_NEWNET) != 0:
                errors.append(OSError(ctypes.get_errno(), f"setns into {namespace} failed"))
                return
        made.append(socket.socket(socket.AF_INET, socket.SOCK_DGRAM))

    thread = threading.Thread(target=enter)
    thread.start()
    thread.join()
    if errors:
        raise errors[0]
    return made[0]


def _ifreq(dev: str, flags: int) -> bytes:
    """A struct ifreq with a name and interface flags (40 bytes on Linux)."""
    return struct.pack("16sH", dev.encode(), flags).ljust(40, b"\0")


def _link_down(sock: socket.socket, dev: str) -> None:
    """Clear IFF_UP on `dev` of the socket's host (what `ip link set DEV down` does)."""
    flags = struct.unpack_from("16sH", fcntl.ioctl(sock, _SIOCGIFFLAGS, _ifreq(dev, 0)))[1]
    fcntl.ioctl(sock, _SIOCSIFFLAGS, _ifreq(dev, flags & ~_IFF_UP))


@pytest.fixture
def hosts() -> Iterator[Hosts]:
    """Two test hosts for the test; deleted (with the veth pair) whatever happens."""
    reason = _why_no_namespaces()
    if reason is not None:
        pytest.skip(reason)
    tag = str(os.getpid())
    made = Hosts(f"cr-plan-{tag}", f"cr-robot-{tag}", f"crp{tag}", f"crr{tag}")
    try:
        try:
            _make(made)
        except (OSError, subprocess.SubprocessError) as exc:
            pytest.skip(f"cannot make test hosts: {exc}")
        yield made
    finally:
        _ip("link", "del", made.planning_dev)  # if it never moved into its namespace
        for namespace in (made.planning, made.robot):
            _ip("netns", "del", namespace)


@dataclass(frozen=True)
class Deployed:
    """Each host's router configuration file and its users' passwords."""

    configs: dict[Host, Path]
    passwords: dict[Host, dict[str, str]]

    def env(self, host: Host, user: str) -> dict[str, str]:
        """What `user` logs in to `host`'s router with."""
        return user_env(user, self.passwords[host][user])


def _deploy(
    work: Path, name: str, listen: dict[Host, list[str]], link: str, link_interface: str
) -> Deployed:
    """Fresh passwords per host, and both routers' configurations for them."""
    credentials = work / "credentials"
    passwords = write_two_host_credentials(credentials, robot_side=ROBOT_SIDE)
    configs: dict[Host, Path] = {}
    for host in HOSTS:
        text = render_link_router_json5(
            name,
            host,
            listen[host],
            dictionary_of(credentials, host),
            link,
            link_interface=link_interface,
            robot_side=ROBOT_SIDE,
        )
        configs[host] = work / f"{host}-router.json5"
        configs[host].write_text(text, encoding="utf-8")
    return Deployed(configs, passwords)


@dataclass
class Cell:
    """The cell across both hosts: a console session on each host's router."""

    name: str
    planning: ZenohBus
    robot: ZenohBus
    cut: Callable[[], tuple[int, float]]


def _console(endpoint: str, deployed: Deployed, host: Host) -> zenoh.Config:
    """The test's session on a host's router: the operator of that host."""
    password = deployed.passwords[host][keys.OPERATOR]
    return client_config([endpoint], user=keys.OPERATOR, password=password)


@contextlib.asynccontextmanager
async def two_host_cell(hosts: Hosts, work: Path, name: str) -> AsyncIterator[Cell]:
    """Routers, then the robot side, then the planning side; all stopped after the block."""
    sockets = Path(tempfile.mkdtemp(prefix="cr-"))  # short: a Unix socket path is <108 B
    link = f"tcp/{PLANNING_IP}:{PORT}"
    listen: dict[Host, list[str]] = {
        "cell_pc": [link, f"unixsock-stream/{sockets}/planning.sock"],
        "robot": [f"tcp/127.0.0.1:{PORT}", f"unixsock-stream/{sockets}/robot.sock"],
    }
    deployed = _deploy(work, name, listen, link, hosts.robot_dev)
    cell_router = RouterProcess(
        deployed.configs["cell_pc"],
        work,
        listen=listen["cell_pc"],
        prefix=Hosts.exec_in(hosts.planning),
        name="planning-router",
    )
    robot_router = RouterProcess(
        deployed.configs["robot"],
        work,
        listen=listen["robot"],
        connect=[link],
        prefix=Hosts.exec_in(hosts.robot),
        name="robot-router",
        environment=deployed.env("cell_pc", LINK_USER),
    )
    env = {
        "CABLEROUTE_SCENE_FILE": str(SCENARIO),
        "RECORDER_OUTPUT_DIR": str(work / "recordings"),
        "ROBOT_GATEWAY_DEADMAN_S": str(DEADMAN_S),
    }
    by_name = {spec.name: spec for spec in default_graph().services}
    assert set(ROBOT_SIDE) | set(PLANNING_SIDE) == set(by_name), "a service on neither host"

    planning_socket = _socket_on(hosts.planning)

    def cut() -> tuple[int, float]:
        """Take the planning host's end of the veth down; wall (ns) and monotonic (s) times
        just before."""
        started = time.time_ns(), time.monotonic()
        _link_down(planning_socket, hosts.planning_dev)
        return started

    try:
        await cell_router.start()
        await robot_router.start()
        async with (
            running_cell(
                [by_name[n] for n in ROBOT_SIDE],
                cell=name,
                extra_env=env,
                external_router=f"tcp/127.0.0.1:{PORT}",
                command_prefix=Hosts.exec_in(hosts.robot),
                child_env={n: deployed.env("robot", n) for n in ROBOT_SIDE},
            ),
            running_cell(
                [by_name[n] for n in PLANNING_SIDE],
                cell=name,
                extra_env=env,
                external_router=link,
                command_prefix=Hosts.exec_in(hosts.planning),
                child_env={n: deployed.env("cell_pc", n) for n in PLANNING_SIDE},
            ),
            await ZenohBus.open(_console(listen["cell_pc"][1], deployed, "cell_pc")) as planning,
            await ZenohBus.open(_console(listen["robot"][1], deployed, "robot")) as robot,
        ):
            yield Cell(name, planning, robot, cut)
    finally:
        planning_socket.close()
        await robot_router.stop()
        await cell_router.stop()
        shutil.rmtree(sockets, ignore_errors=True)


async def _route(
    cell: Cell, scene: Scene, on_status: Callable[[RoutingStatus], None] | None = None
) -> tuple[RouteSummary, SimTruth | None]:
    """Start a route from the planning host's console; its summary and the last truth."""
    bus = cell.planning
    summaries = bus.subscribe(
        keys.topic("routing.summary").key(cell.name), RouteSummary, latest_only=False
    )
    statuses = bus.subscribe(
        keys.topic("routing.status").key(cell.name), RoutingStatus, latest_only=False
    )
    truth = bus.subscribe(keys.topic("sim.truth").key(cell.name), SimTruth, latest_only=True)
    start_key = keys.topic("routing.cmd.start").key(cell.name)
    await bus.wait_for_subscribers(start_key, RouteStart, timeout_s=30)
    route_id = f"two-hosts-{time.time_ns()}"
    bus.publish(start_key, RouteStart(route_id=route_id, scene=scene, strategy="field"))

    async def watch() -> None:
        async for status in statuses:
            if on_status is not None:
                on_status(status)

    watcher = asyncio.create_task(watch())
    try:
        async with asyncio.timeout(ROUTE_TIMEOUT_S):
            async for summary in summaries:
                if summary.route_id == route_id:
                    break
            if truth.received:  # a truth frame from after the summary
                await asyncio.wait_for(truth.wait_received(truth.received + 1), 5)
    finally:
        watcher.cancel()
    return summary, truth.last


@pytest.mark.timeout(480)
async def test_the_default_scenario_routes_across_the_link(hosts: Hosts, tmp_path: Path) -> None:
    """What holds on every run (as tests/e2e/test_route.py), with the cell on two hosts."""
    scene = load_scene(SCENARIO)
    async with two_host_cell(hosts, tmp_path, "hosts") as cell:
        summary, truth = await _route(cell, scene)
    print(
        f"\nacross the link: {summary.outcome}"
        + (f" ({summary.reason})" if summary.reason else "")
        + f", clips {list(summary.clips_inserted)}, collisions {summary.collisions},"
        f" steps {summary.steps}, motion {summary.motion_s:.1f} s"
    )
    assert summary.collisions == 0
    assert summary.steps >= 1
    assert truth is not None
    if summary.outcome == "routed":
        assert summary.clips_inserted == (2,)
        assert truth.captured == (True, True, True)
    else:
        assert summary.cause in WORLD_REASONS, summary.reason
        assert set(summary.clips_inserted) <= {2}


async def _first_still(
    sub: Subscription[SimRobotState], after_ns: int
) -> tuple[SimRobotState, float]:
    """The first simulated robot state stamped after `after_ns` that is not moving, and
    the longest gap between the states from `after_ns` to it (s): the cycle the simulated
    controller kept."""
    last_ns = after_ns
    gap_ns = 0
    while True:
        state = await sub.recv()
        if state.stamp_ns <= after_ns:
            continue
        gap_ns, last_ns = max(gap_ns, state.stamp_ns - last_ns), state.stamp_ns
        if not state.moving:
            return state, gap_ns / 1e9


def _planned_s(req: MotionRequest) -> float:
    """How long a motion takes at its speed limit, from its first goal pose on (s)."""
    steps_m = np.linalg.norm(np.diff(req.positions_m, axis=0), axis=1)
    return float(steps_m.sum()) / req.speed_limit_m_s


async def _a_long_motion_starting(
    robot: Subscription[SimRobotState], motions: Subscription[MotionRequest], after_ns: int
) -> None:
    """Return as the simulated robot starts a motion sent after `after_ns` and planned to
    last at least LONG_MOTION_S (seen in a fresh state of it, not a backlog sample)."""
    while True:
        req = await motions.recv()
        if req.stamp_ns < after_ns or _planned_s(req) < LONG_MOTION_S:
            continue
        while (state := await robot.recv()).motion_id <= req.motion_id:
            fresh = time.time_ns() - state.stamp_ns < 30_000_000
            if state.motion_id == req.motion_id and state.moving and fresh:
                return
        # a later motion runs: that one was refused, or ran before its states reached here


async def _halt_after(sub: Subscription[SimCommand], after_ns: int) -> SimCommand:
    """The first halt the robot gateway sent the simulated robot after `after_ns`."""
    while True:
        command = await sub.recv()
        if command.kind == "halt" and command.stamp_ns > after_ns:
            return command


@pytest.mark.timeout(480)
async def test_cutting_the_link_mid_route_stops_the_robot(hosts: Hosts, tmp_path: Path) -> None:
    """Cut as a long motion starts: the gateway's deadman stops the robot, seen on its host.

    A motion planned to last LONG_MOTION_S, so that it is the deadman, not the motion's
    end, that stops the robot (cuts near a motion's end, or in a short one, saw it complete
    9 and 29 ms later, and an 8 ms slide complete 1 ms after the cut).
    """
    scene = load_scene(SCENARIO)
    async with two_host_cell(hosts, tmp_path, "hosts-cut") as cell:
        outcomes = cell.robot.subscribe(
            keys.topic("robot.outcome").key(cell.name), MotionOutcome, latest_only=False
        )
        motions = cell.robot.subscribe(
            keys.topic("robot.cmd.motion").key(cell.name), MotionRequest, latest_only=False
        )
        moved_ns: list[int] = []
        seen: list[str] = []
        moving_status = asyncio.Event()

        def on_status(status: RoutingStatus) -> None:
            if not seen or seen[-1] != status.state:
                seen.append(status.state)
            if status.state == "moving" and not moved_ns:
                moved_ns.append(status.stamp_ns)
                moving_status.set()

        route = asyncio.create_task(_route(cell, scene, on_status))
        try:
            try:
                await asyncio.wait_for(moving_status.wait(), 120)
            except TimeoutError:
                pytest.fail(f"the supervisor never moved; its states: {seen}")
            robot = cell.robot.subscribe(
                keys.topic("sim.robot").key(cell.name),
                SimRobotState,
                latest_only=False,
                depth=100_000,
            )
            beats = cell.robot.subscribe(
                keys.heartbeat(keys.ROUTING_SUPERVISOR).key(cell.name), Health, latest_only=True
            )
            commands = cell.robot.subscribe(
                keys.topic("sim.cmd").key(cell.name),
                SimCommand,
                latest_only=False,
                depth=100_000,
            )
            await asyncio.wait_for(_a_long_motion_starting(robot, motions, moved_ns[0]), 120)
            while commands.try_recv() is not None:  # keepalives sent before the cut
                pass
            cut_ns, cut_s = cell.cut()
            stopped, cycle_s = await asyncio.wait_for(_first_still(robot, cut_ns), 5)
            stop_s = (stopped.stamp_ns - cut_ns) / 1e9
            beat_age_s = beats.age_s(cut_s)
            async with asyncio.timeout(5):
                async for outcome in outcomes:
                    if (
                        outcome.kind == "motion"
                        and outcome.stamp_ns > cut_ns
                        and outcome.status != CommandStatus.ACCEPTED
                    ):
                        break
            assert outcome.cause is OutcomeCause.DEADMAN, outcome.reason
            halt = await asyncio.wait_for(_halt_after(commands, cut_ns), 5)
            halt_s = (halt.stamp_ns - cut_ns) / 1e9
        finally:
            route.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await route
    print(
        f"\nlink cut while moving: the robot stopped {stop_s * 1000:.1f} ms later"
        f" (gateway: {outcome.status.value}, {outcome.reason!r}); the last heartbeat"
        f" reached the console on the robot host {beat_age_s * 1000:.1f} ms before the"
        f" cut, the gateway sent its halt {halt_s * 1000:.1f} ms after it; sim/robot states"
        f" at most"
        f" {cycle_s * 1000:.1f} ms apart meanwhile (nominal {CYCLE_S * 1000:.0f} ms)"
    )
    assert stop_s < STOP_BOUND_S, f"{stop_s * 1000:.1f} ms; states {cycle_s * 1000:.1f} ms apart"
