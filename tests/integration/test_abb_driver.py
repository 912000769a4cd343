"""The ABB driver against the fake OmniCore on 127.0.0.1: EGM at 250 Hz, RWS 2.0 faults.

Tolerances (first-order lag τ = 10 ms in the fake, 0.05 m/s): the measured TCP stays within
1 mm of the planned polyline (cross-track; the lag cuts corners by about v·τ = 0.5 mm),
within 3 mm of the interpolated target at the packet's time (along-track lag ≈
v·(τ + one 4 ms cycle) = 0.7 mm, the rest is slack for a loaded test machine stalling the
fake's thread), and ends within 0.5 mm of the goal. Every packet the fake sends (250 Hz)
is answered; samples right after a stall of the test machine are left out of the
tolerance checks (see the test).

The path tests run with a 0.25 s stream timeout so that a stalled test machine does not
trip it; the loss test uses the production 40 ms.
"""

from __future__ import annotations

import asyncio
import itertools
import socket
import time
from collections.abc import AsyncIterator

import numpy as np
import pytest

from services.robot_gateway.drivers.abb import AbbDriver, AbbOptions
from services.robot_gateway.drivers.base import PathCommand
from services.robot_gateway.drivers.egm import EgmStream
from services.robot_gateway.drivers.fake_omnicore import FakeOmniCore
from services.robot_gateway.drivers.gripper import RwsIoGripper
from services.robot_gateway.drivers.interpolation import plan_trajectory, pose_at
from services.robot_gateway.drivers.rws import RwsClient
from shared.errors import DriverError

pytestmark = pytest.mark.integration

USER, PASSWORD = "cableroute", "test-only"
DOWN = np.array([0.0, 1.0, 0.0, 0.0])
CROSS_TRACK_TOL_M = 0.001
ALONG_TRACK_TOL_M = 0.003
GOAL_TOL_M = 0.0005


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


class Cell:
    """A fake controller and a driver pointed at it."""

    def __init__(self, fake: FakeOmniCore, driver: AbbDriver, egm: EgmStream) -> None:
        self.fake = fake
        self.driver = driver
        self.egm = egm


def _make(
    port: int,
    fake: FakeOmniCore,
    *,
    password: str = PASSWORD,
    rws_timeout_s: float = 0.5,
    stream_timeout_s: float = 0.04,
) -> Cell:
    rws = RwsClient(fake.rws_url, USER, password, timeout_s=rws_timeout_s)
    egm = EgmStream("127.0.0.1", port, stream_timeout_s=stream_timeout_s)
    driver = AbbDriver(
        rws, egm, RwsIoGripper(rws), AbbOptions(connect_timeout_s=2.0, health_poll_s=0.05)
    )
    return Cell(fake, driver, egm)


async def _running(stream_timeout_s: float) -> AsyncIterator[Cell]:
    port = _free_udp_port()
    with FakeOmniCore(("127.0.0.1", port), lag_s=0.01) as fake:
        c = _make(port, fake, stream_timeout_s=stream_timeout_s)
        await c.driver.open()
        try:
            yield c
        finally:
            await c.driver.close()


@pytest.fixture
async def cell() -> AsyncIterator[Cell]:
    """Production stream timeout (40 ms)."""
    async for c in _running(0.04):
        yield c


@pytest.fixture
async def lenient_cell() -> AsyncIterator[Cell]:
    """Stream timeout 0.25 s, for tests about tracking rather than loss."""
    async for c in _running(0.25):
        yield c


async def _first_error(driver: AbbDriver, within_s: float) -> DriverError:
    """Read samples until the driver raises; fail if it does not within `within_s`."""
    async with asyncio.timeout(within_s):
        while True:
            try:
                await driver.next_sample()
            except DriverError as exc:
                return exc


def _cross_track(points: np.ndarray, knots: np.ndarray) -> np.ndarray:
    """Distance of each point (m, 3) to the polyline through knots (k, 3)."""
    best = np.full(points.shape[0], np.inf)
    for a, b in itertools.pairwise(knots):
        ab = b - a
        u = np.clip(((points - a) @ ab) / max(float(ab @ ab), 1e-18), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(points - (a + u[:, None] * ab), axis=1))
    return best


async def test_follows_a_planned_path_at_250_hz(lenient_cell: Cell) -> None:
    cell = lenient_cell
    start = await cell.driver.next_sample()
    np.testing.assert_allclose(start.tcp_position_m, [0.4, 0.0, 0.3], atol=1e-9)
    goals = np.array([[0.45, 0.02, 0.30], [0.45, 0.05, 0.28]])
    path = PathCommand(
        motion_id=1, positions_m=goals, orientations_wxyz=np.tile(DOWN, (2, 1)), speed_m_s=0.05
    )
    sent0, answered0, packets0 = (
        cell.fake.packets_sent,
        cell.fake.targets_received,
        cell.egm.packets,
    )
    t0 = time.monotonic()
    t0_ns = time.time_ns()
    await cell.driver.follow(path)
    traj = plan_trajectory(start.tcp_position_m, DOWN, goals, np.tile(DOWN, (2, 1)), 0.05, 0.5)
    stamps, measured, along = [], [], []
    while True:
        s = await cell.driver.next_sample()
        stamps.append(s.stamp_ns)
        measured.append(s.tcp_position_m)
        target, _ = pose_at(traj, (s.stamp_ns - t0_ns) / 1e9)
        along.append(float(np.linalg.norm(target - s.tcp_position_m)))
        assert s.fault is None
        if not s.moving:
            break
        assert time.monotonic() - t0 < traj.duration_s + 2.0, "path did not finish"
    elapsed = time.monotonic() - t0
    sent = cell.fake.packets_sent - sent0
    rate_hz = sent / elapsed
    # Every packet the fake sent was received and answered, none lost.
    assert abs((cell.egm.packets - packets0) - sent) <= 2
    assert abs((cell.fake.targets_received - answered0) - sent) <= 2
    assert cell.egm.lost_packets == 0
    # At rate: samples less than 50 ms (5 τ) after a stall (a gap of more than two periods,
    # the test machine's doing) are left out of the tolerance checks; the rest must hold.
    t_ns = np.array(stamps, dtype=np.int64)
    gaps = np.diff(t_ns) > 8_000_000
    stall_ends = t_ns[1:][gaps]
    since = t_ns[:, None] - stall_ends[None, :]
    at_rate = ~np.any((since >= 0) & (since < 50_000_000), axis=1)
    points = np.array(measured)
    assert at_rate.sum() >= 25, f"the test machine stalled too often ({rate_hz:.0f} Hz)"
    assert float(_cross_track(points[at_rate], traj.knots_m).max()) <= CROSS_TRACK_TOL_M
    assert float(np.max(np.array(along)[at_rate])) <= ALONG_TRACK_TOL_M
    assert float(np.linalg.norm(points[-1] - goals[-1])) <= GOAL_TOL_M
    assert elapsed >= traj.duration_s
    if not gaps.any():  # an unloaded machine: the controller's rate end to end
        assert 240.0 <= rate_hz <= 260.0


async def test_halt_holds_the_measured_pose(lenient_cell: Cell) -> None:
    cell = lenient_cell
    await cell.driver.next_sample()
    goal = np.array([[0.5, 0.0, 0.3]])
    await cell.driver.follow(PathCommand(2, goal, DOWN[None, :], 0.05))
    for _ in range(50):  # 0.2 s of motion
        await cell.driver.next_sample()
    await cell.driver.halt()
    for _ in range(50):  # let the lag settle
        s = await cell.driver.next_sample()
    held = s.tcp_position_m
    for _ in range(25):
        s = await cell.driver.next_sample()
    assert not s.moving
    assert float(np.linalg.norm(s.tcp_position_m - held)) < 1e-4
    assert 0.405 < float(held[0]) < 0.45


async def test_dropped_stream_raises_within_100_ms(cell: Cell) -> None:
    await cell.driver.next_sample()
    await cell.driver.follow(PathCommand(3, np.array([[0.5, 0.0, 0.3]]), DOWN[None, :], 0.05))
    await cell.driver.next_sample()
    cell.fake.drop_stream()
    t0 = time.monotonic()
    exc = await _first_error(cell.driver, 1.0)
    assert time.monotonic() - t0 < 0.1
    assert "EGM: no packet from the controller for 40 ms" in str(exc)
    cell.fake.drop_stream(False)
    s = await cell.driver.next_sample()  # the stream is back and the path was dropped
    assert not s.moving


async def test_rapid_stopped_ends_the_session(cell: Cell) -> None:
    await cell.driver.next_sample()
    await cell.driver.rws.stop_rapid()
    t0 = time.monotonic()
    exc = await _first_error(cell.driver, 1.0)
    assert time.monotonic() - t0 < 0.1
    assert "EGM" in str(exc)


async def test_controller_error_event_becomes_a_fault(lenient_cell: Cell) -> None:
    cell = lenient_cell
    await cell.driver.next_sample()
    cell.fake.add_event(3, 50204, "Motion supervision triggered")
    exc = await _first_error(cell.driver, 1.0)
    assert "controller reports an error: controller error 50204 'Motion supervision" in str(exc)


async def test_guard_stop_becomes_a_fault(cell: Cell) -> None:
    await cell.driver.next_sample()
    cell.fake.set_controller_state("guardstop")
    exc = await _first_error(cell.driver, 1.0)
    # Whichever is noticed first: the RWS poll or RAPID's stop ending the EGM stream.
    assert "controller state guardstop" in str(exc) or "EGM" in str(exc)


async def test_gripper_goes_through_rws_io(lenient_cell: Cell) -> None:
    cell = lenient_cell
    await cell.driver.set_gripper(0.012, 5.0)
    assert cell.fake.state.signals["AO_GripOpening_mm"] == pytest.approx(12.0)
    assert cell.fake.state.signals["AO_GripForce_N"] == pytest.approx(5.0)
    async with asyncio.timeout(1.0):
        while (await cell.driver.next_sample()).gripper_opening_m != pytest.approx(0.012):
            pass
    with pytest.raises(DriverError, match="outside"):
        await cell.driver.set_gripper(0.2, 5.0)


async def test_http_500_on_a_signal_is_a_clear_error(lenient_cell: Cell) -> None:
    cell = lenient_cell
    cell.fake.fail_next("/rw/iosystem/signals/", 500, "I/O bus down")
    with pytest.raises(
        DriverError,
        match=r"POST /rw/iosystem/signals/DO_GripGo/set-value: "
        r"HTTP 500 .*I/O bus down",
    ):
        await cell.driver.set_gripper(0.01, 5.0)


async def test_rapid_variable_write_takes_and_releases_mastership(lenient_cell: Cell) -> None:
    cell = lenient_cell
    await cell.driver.rws.set_rapid_variable("T_ROB1", "CableEgm", "egm_go", "TRUE")
    assert cell.fake.state.rapid_data["T_ROB1/CableEgm/egm_go"] == "TRUE"
    assert not cell.fake.state.edit_master
    cell.fake.fail_next("/rw/rapid/symbol/", 400, "semantic error")
    with pytest.raises(DriverError, match="HTTP 400"):
        await cell.driver.rws.set_rapid_variable("T_ROB1", "CableEgm", "egm_go", "maybe")
    assert not cell.fake.state.edit_master


async def test_open_fails_clearly_when_start_is_refused() -> None:
    port = _free_udp_port()
    with FakeOmniCore(("127.0.0.1", port)) as fake:
        fake.fail_next("/rw/rapid/execution/start", 403, "user lacks the Remote Start grant")
        c = _make(port, fake)
        with pytest.raises(DriverError, match=r"HTTP 403 .*Remote Start grant"):
            await c.driver.open()
        await c.driver.rws.close()


async def test_open_fails_clearly_with_motors_off() -> None:
    port = _free_udp_port()
    with FakeOmniCore(("127.0.0.1", port)) as fake:
        fake.set_controller_state("motoroff")
        c = _make(port, fake)
        with pytest.raises(DriverError, match="motoroff"):
            await c.driver.open()
        await c.driver.rws.close()


async def test_open_reports_the_event_when_rapid_does_not_run() -> None:
    port = _free_udp_port()
    with FakeOmniCore(("127.0.0.1", port)) as fake:
        c = _make(port, fake)
        # Motors go off between the state check and the start: the start is "accepted".
        orig = fake.controller.route

        def motors_off_at_start(method: str, path: str, form: dict[str, str]):  # type: ignore[no-untyped-def]
            if path == "/rw/rapid/execution/start":
                fake.state.ctrl_state = "motoroff"
            return orig(method, path, form)

        fake.controller.route = motors_off_at_start  # type: ignore[method-assign]
        with pytest.raises(DriverError, match=r"RAPID did not start: controller error 20055"):
            await c.driver.open()
        await c.driver.rws.close()


async def test_wrong_password_is_http_401() -> None:
    port = _free_udp_port()
    with FakeOmniCore(("127.0.0.1", port)) as fake:
        c = _make(port, fake, password="wrong")
        with pytest.raises(DriverError, match=r"GET /rw/system: HTTP 401"):
            await c.driver.open()
        await c.driver.rws.close()


async def test_slow_controller_times_out() -> None:
    port = _free_udp_port()
    with FakeOmniCore(("127.0.0.1", port)) as fake:
        fake.set_delay(0.5)
        c = _make(port, fake, rws_timeout_s=0.1)
        t0 = time.monotonic()
        with pytest.raises(DriverError, match=r"GET /rw/system: no answer within 0.1 s"):
            await c.driver.open()
        assert time.monotonic() - t0 < 0.4
        fake.set_delay(0.0)
        await c.driver.rws.close()


async def test_unreachable_controller() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # bound, not listening: connections are refused
        rws = RwsClient(f"http://127.0.0.1:{port}", USER, PASSWORD, timeout_s=0.5)
        with pytest.raises(DriverError, match=r"GET /rw/system: ConnectError"):
            await rws.system()
        await rws.close()


async def test_no_egm_packets_is_a_clear_open_error() -> None:
    port = _free_udp_port()
    with FakeOmniCore(("127.0.0.1", port)) as fake:
        fake.drop_stream()
        rws = RwsClient(fake.rws_url, USER, PASSWORD, timeout_s=0.5)
        egm = EgmStream("127.0.0.1", port, stream_timeout_s=0.04)
        driver = AbbDriver(rws, egm, RwsIoGripper(rws), AbbOptions(connect_timeout_s=0.2))
        with pytest.raises(DriverError, match=r"EGM: no packet from the controller on 127.0.0.1"):
            await driver.open()
        await rws.close()


def test_http_base_url_must_name_a_scheme() -> None:
    with pytest.raises(DriverError, match="https://"):
        RwsClient("192.168.125.1", USER, PASSWORD)


async def test_egm_binds_only_the_configured_address(lenient_cell: Cell) -> None:
    host, port = lenient_cell.egm.address
    assert host == "127.0.0.1"
    # Bound to 0.0.0.0, the port would be taken on every address; bound to 127.0.0.1 only,
    # another loopback address can still have it.
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as other:
        other.bind(("127.0.0.2", port))
