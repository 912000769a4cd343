"""The router killed and restarted: every service is reachable again within 1 s.

The cell's router runs as its own process (`python -m services.router`) with the
deployed configuration (authentication and the generated access control); every service
of the table is a client of it, logged in as itself. The router is SIGKILLed, started
again on the same port, and from its READY=1 a fresh observer session (the operator)
times, for each service: its liveliness token seen again, its `<service>/health` answered,
its heartbeat flowing again, and for the sim cell and the gateways their data stream.

The heartbeats run at 10 Hz here (1 Hz by default; the supervisor's is 50 Hz anyway), so
"flowing again" is measured to 0.1 s rather than to a whole second. `pytest -s` prints
the figures.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from services.commands.packaged import default_graph
from shared import keys
from shared.bus import ZenohBus
from shared.bus_endpoints import Subscription
from shared.deployment.launcher import free_port, running_cell
from shared.deployment.router_process import RouterProcess
from shared.deployment.zenoh_acl import render_router_json5, users
from shared.deployment.zenoh_credentials import new_passwords, user_env, write_credentials
from shared.errors import BusError, RequestError
from shared.messages import Empty, Health, Message, RobotState, SimRobotState, TactileFrame
from shared.zenoh_config import client_config

pytestmark = [pytest.mark.integration, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
CELL = "restart"
BACK_WITHIN_S = 1.0
GIVE_UP_S = 10.0
HEARTBEAT_PERIOD_S = "0.1"
DATA_STREAMS: dict[str, tuple[str, type[Message]]] = {
    keys.SIM_CELL: ("sim.robot", SimRobotState),
    keys.TACTILE_GATEWAY: ("tactile.frame", TactileFrame),
    keys.ROBOT_GATEWAY: ("robot.state", RobotState),
}


@dataclass
class Back:
    """Seconds from the router's READY=1 until each sign of the service was seen again."""

    token_s: float | None = None
    health_s: float | None = None
    heartbeat_s: float | None = None
    data_s: float | None = None
    problems: list[str] = field(default_factory=list)

    def worst_s(self) -> float:
        """The time until the service was fully back (inf if some sign never came)."""
        seen = (self.token_s, self.health_s, self.heartbeat_s, self.data_s)
        wanted = seen if self.data_s is not None else seen[:3]
        return max(float("inf") if s is None else s for s in wanted)


async def _time_back(
    bus: ZenohBus,
    service: str,
    heartbeat: Subscription[Health],
    data: Subscription[Message] | None,
    ready_s: float,
    back: Back,
) -> None:
    """Fill `back` for one service: token, then health (retried on each heartbeat), streams."""
    presence = bus.watch_alive(keys.alive(CELL, service))

    async def token() -> None:
        await presence.wait_for({keys.alive(CELL, service)})
        back.token_s = time.monotonic() - ready_s

    async def health() -> None:
        key = keys.health(service).key(CELL)
        await presence.wait_for({keys.alive(CELL, service)})
        while True:
            seen = heartbeat.received
            try:
                reply = await bus.request(key, Empty(), Health, timeout_s=0.5)
            except (BusError, RequestError) as exc:
                back.problems.append(f"health: {exc}")
                await heartbeat.wait_received(seen + 1)  # try again once it speaks
                continue
            back.health_s = time.monotonic() - ready_s
            assert reply.service == service
            return

    async def stream(sub: Subscription[Health] | Subscription[Message], name: str) -> None:
        await sub.wait_received(1)
        setattr(back, name, time.monotonic() - ready_s)

    async with asyncio.TaskGroup() as tg:
        tg.create_task(token())
        tg.create_task(health())
        tg.create_task(stream(heartbeat, "heartbeat_s"))
        if data is not None:
            tg.create_task(stream(data, "data_s"))


@pytest.mark.timeout(240)
async def test_every_service_is_back_within_1_s_of_a_router_restart(tmp_path: Path) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    names = [spec.name for spec in default_graph().services]
    passwords = new_passwords(users())
    dictionary = write_credentials(tmp_path / "credentials", passwords)
    config = tmp_path / "router.json5"
    config.write_text(render_router_json5(CELL, [endpoint], dictionary), encoding="utf-8")
    operator = client_config([endpoint], user=keys.OPERATOR, password=passwords[keys.OPERATOR])
    env = {
        "CABLEROUTE_SCENE_FILE": str(REPO / "deploy" / "scenarios" / "default.yaml"),
        "RECORDER_OUTPUT_DIR": str(tmp_path / "recordings"),
        **{
            f"{name.upper()}_HEARTBEAT_PERIOD_S": HEARTBEAT_PERIOD_S
            for name in names
            if name != keys.ROUTING_SUPERVISOR
        },
    }
    router = RouterProcess(config, tmp_path, listen=[endpoint])
    await router.start()
    try:
        async with running_cell(
            default_graph().services,
            cell=CELL,
            extra_env=env,
            external_router=endpoint,
            child_env={name: user_env(name, passwords[name]) for name in names},
        ) as launcher:
            killed_s = time.monotonic()
            await router.kill()
            ready_s = await router.start()
            backs = {name: Back() for name in names}
            async with await ZenohBus.open(operator) as bus:
                opened_s = time.monotonic() - ready_s
                beats = {
                    n: bus.subscribe(keys.heartbeat(n).key(CELL), Health, latest_only=True)
                    for n in names
                }
                data = {
                    n: bus.subscribe(keys.topic(topic).key(CELL), model, latest_only=True)
                    for n, (topic, model) in DATA_STREAMS.items()
                }
                # A service not back by then shows as "-" below and fails the test.
                with contextlib.suppress(TimeoutError):
                    async with asyncio.timeout(GIVE_UP_S), asyncio.TaskGroup() as tg:
                        for name in names:
                            tg.create_task(
                                _time_back(
                                    bus, name, beats[name], data.get(name), ready_s, backs[name]
                                )
                            )
            starts = {name: child.starts for name, child in launcher.children.items()}
    finally:
        await router.stop()

    print(f"\nrouter SIGKILLed, restarted: READY=1 after {ready_s - killed_s:.3f} s")
    print(f"observer session open {opened_s:.3f} s after READY=1")
    print("seconds from the new router's READY=1 until seen again:")
    print(f"{'service':<20} {'token':>7} {'health':>7} {'beat':>7} {'data':>7} {'back':>7}")

    def cell(s: float | None) -> str:
        return "-" if s is None else f"{s:.3f}"

    for name, b in backs.items():
        print(
            f"{name:<20} {cell(b.token_s):>7} {cell(b.health_s):>7} {cell(b.heartbeat_s):>7} "
            f"{cell(b.data_s):>7} {b.worst_s():>7.3f}"
            + (f"  ({len(b.problems)} health retries)" if b.problems else "")
        )
    assert starts == dict.fromkeys(names, 1), "a service restarted during the outage"
    slow = {name: b.worst_s() for name, b in backs.items() if b.worst_s() >= BACK_WITHIN_S}
    assert not slow, f"not back within {BACK_WITHIN_S} s: {slow}"
