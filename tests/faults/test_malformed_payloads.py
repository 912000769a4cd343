"""Malformed and schema-invalid payloads on every key a service listens to.

The whole cell runs (every service its own process, real Zenoh). Property-based payloads
(hypothesis, derandomised so the run is repeatable) go to every subscribed key and every
queryable: raw garbage and msgpack maps that can never validate (they always carry a
field no message has). Afterwards every service still answers its health query, counts
at least as many bad payloads as it was sent, and the requests got an ErrorReply. The
second test sends them while the default scenario is being routed: the route ends as an
undisturbed one can, no service restarts, every payload is counted.
"""

from __future__ import annotations

import asyncio
import time
from dataclasses import dataclass, field
from pathlib import Path

import msgpack
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from services.commands.packaged import default_graph
from services.commands.route import route_once
from services.routing_supervisor.machine import WORLD_REASONS
from shared import keys
from shared.bus import ZenohBus
from shared.codec import encoding_for
from shared.deployment.launcher import Launcher, running_cell
from shared.errors import RequestError
from shared.messages import CableShape, Empty, ErrorCode, Health, PlanResult
from shared.scene import load_scene
from shared.zenoh_config import client_config

pytestmark = [pytest.mark.integration, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
CELL = "fuzz"
CELL_ROUTE = "fuzz-route"
PER_KEY = 1000

# Who listens to what (topic table name → subscribing services).
LISTENERS: dict[str, tuple[str, ...]] = {
    "robot.cmd.motion": (keys.ROBOT_GATEWAY,),
    "robot.cmd.gripper": (keys.ROBOT_GATEWAY,),
    "robot.cmd.stop": (keys.ROBOT_GATEWAY, keys.ROUTING_SUPERVISOR),
    "routing_supervisor.heartbeat": (keys.ROBOT_GATEWAY,),
    "routing.keepalive": (keys.ROBOT_GATEWAY,),
    "sim.robot": (keys.ROBOT_GATEWAY,),
    "sim.pads": (keys.TACTILE_GATEWAY,),
    "sim.cmd": (keys.SIM_CELL,),
    "sim.fault": (keys.SIM_CELL,),
    "sim.disturb": (keys.SIM_CELL,),
    "robot.state": (keys.ROUTING_SUPERVISOR,),
    "tactile.frame": (keys.ROUTING_SUPERVISOR,),
    "robot.outcome": (keys.ROUTING_SUPERVISOR,),
    "robot.collision": (keys.ROUTING_SUPERVISOR,),
    "routing.cmd.start": (keys.ROUTING_SUPERVISOR,),
}

_values = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**63), 2**64 - 1),
    st.floats(allow_nan=True),
    st.text(max_size=12),
    st.binary(max_size=24),
    st.lists(st.integers(-(2**31), 2**31), max_size=4),
)


def bad_payloads(count: int) -> list[bytes]:
    """`count` payloads, each malformed bytes or a map no message accepts."""
    found: list[bytes] = []

    @settings(
        max_examples=count,
        derandomize=True,
        database=None,
        deadline=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(
        st.one_of(
            st.binary(max_size=200),
            st.dictionaries(st.text(max_size=10), _values, max_size=6).map(
                lambda d: msgpack.packb({**d, "zz_not_a_field": 1}, use_bin_type=True)
            ),
        )
    )
    def collect(payload: bytes) -> None:
        found.append(payload)

    collect()
    return found


@pytest.mark.timeout(300)
async def test_no_service_dies_and_every_bad_payload_is_counted() -> None:
    payloads = bad_payloads(PER_KEY)
    assert len(payloads) >= PER_KEY
    env = {"CABLEROUTE_SCENE_FILE": str(REPO / "deploy" / "scenarios" / "default.yaml")}
    async with running_cell(default_graph().services, cell=CELL, extra_env=env) as launcher:
        await _flood(launcher, payloads)


async def _flood(launcher: Launcher, payloads: list[bytes]) -> None:
    bus = await ZenohBus.open(client_config([launcher.endpoint]))
    try:
        before = {s.name: await _health(bus, s.name) for s in default_graph().services}
        sent: dict[str, int] = {}
        for name, services in LISTENERS.items():
            spec = keys.topic(name)
            key, encoding = spec.key(CELL), encoding_for(spec.message)
            for k, payload in enumerate(payloads):
                bus.put_raw(key, payload, encoding)
                if k % 100 == 99:
                    await asyncio.sleep(0)  # let replies and heartbeats through
            for service in services:
                sent[service] = sent.get(service, 0) + len(payloads)
        for query, reply in (("shape.request", CableShape), ("plan.request", PlanResult)):
            spec_q = keys.query(query)
            for payload in payloads[:50]:
                with pytest.raises(RequestError) as info:
                    await bus.request_raw(
                        spec_q.key(CELL),
                        payload,
                        encoding_for(spec_q.request),
                        reply,
                        timeout_s=10,
                    )
                assert info.value.code is ErrorCode.INVALID_REQUEST
        for service, count in sent.items():
            want = before[service].counters.get("decode_errors", 0) + count
            for _ in range(300):  # the flood is still being worked off: poll the counter
                health = await _health(bus, service)
                if health.counters.get("decode_errors", 0) >= want:
                    break
                await asyncio.sleep(0.2)
            got = health.counters.get("decode_errors", 0)
            assert got >= want, f"{service} counted {got} bad payloads, {want} expected"
            assert health.pid == before[service].pid, f"{service} restarted"
        for row in default_graph().services:  # everyone is still there, same process
            assert (await _health(bus, row.name)).pid == before[row.name].pid
    finally:
        bus.close()


async def _health(bus: ZenohBus, service: str, cell: str = CELL) -> Health:
    return await bus.request(keys.health(service).key(cell), Empty(), Health, timeout_s=10)


@pytest.mark.e2e
@pytest.mark.timeout(420)
async def test_a_route_runs_through_a_flood_of_bad_payloads(tmp_path: Path) -> None:
    """The same payloads on every listened key while the default scenario is routed."""
    payloads = bad_payloads(PER_KEY)
    flood = _RouteFlood(payloads)
    summary, truth = await route_once(
        load_scene(REPO / "deploy" / "scenarios" / "default.yaml"),
        "field",
        timeout_s=300,
        cell=CELL_ROUTE,
        env={"RECORDER_OUTPUT_DIR": str(tmp_path)},
        on_up=flood.start,
    )
    flood.close()
    print(
        f"\nflood during a route: {flood.sent} bad payloads on {len(LISTENERS)} keys in "
        f"{flood.flood_s:.1f} s; route {summary.outcome} ({summary.reason or 'all clips in'})"
    )
    assert flood.sent == PER_KEY * len(LISTENERS)
    assert flood.counted, "the flood was not worked off before the route ended"
    for service, (got, want) in flood.counted.items():
        assert got >= want, f"{service} counted {got} bad payloads, {want} expected"
    assert not flood.restarted, f"restarted: {flood.restarted}"
    assert summary.collisions == 0
    assert truth is not None
    if summary.outcome == "routed":
        assert truth.captured == (True, True, True)
    else:  # what the undisturbed default route also ends with, on a bad run
        assert summary.cause in WORLD_REASONS, summary.reason


@dataclass
class _RouteFlood:
    """Sends the payloads (paced: 2,000 a second) once the cell is up, then checks that
    every service counted them and none restarted, while the route goes on."""

    payloads: list[bytes]
    sent: int = 0
    flood_s: float = 0.0
    counted: dict[str, tuple[int, int]] = field(default_factory=dict)
    restarted: list[str] = field(default_factory=list)
    _task: asyncio.Task[None] | None = None

    async def start(self, launcher: Launcher, bus: ZenohBus) -> None:
        del launcher
        self._task = asyncio.create_task(self._run(bus))

    async def _run(self, bus: ZenohBus) -> None:
        cell = CELL_ROUTE
        names = {s.name for s in default_graph().services}
        before = {n: await _health(bus, n, cell) for n in names}
        t0 = time.monotonic()
        sent: dict[str, int] = {}
        for name, services in LISTENERS.items():
            spec = keys.topic(name)
            key, encoding = spec.key(cell), encoding_for(spec.message)
            for k, payload in enumerate(self.payloads):
                bus.put_raw(key, payload, encoding)
                self.sent += 1
                if k % 20 == 19:
                    await asyncio.sleep(0.01)
            for service in services:
                sent[service] = sent.get(service, 0) + len(self.payloads)
        self.flood_s = time.monotonic() - t0
        for service, count in sent.items():
            want = before[service].counters.get("decode_errors", 0) + count
            got = 0
            for _ in range(150):  # worked off in the background of the route: poll
                got = (await _health(bus, service, cell)).counters.get("decode_errors", 0)
                if got >= want:
                    break
                await asyncio.sleep(0.2)
            self.counted[service] = (got, want)
        self.restarted = [n for n in names if (await _health(bus, n, cell)).pid != before[n].pid]

    def close(self) -> None:
        if self._task is not None:
            self._task.cancel()
