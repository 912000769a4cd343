"""The service runtime: settings, logging, the bus, health, signals, sd_notify, exit codes.

`service_main(Settings, run)` is the whole `main()` of a service:
- loads settings (file + environment); a bad configuration exits with EX_CONFIG (78),
  which the systemd units list in RestartPreventExitStatus so it is not retried in a loop;
- opens the Zenoh bus as a client of the cell's router;
- serves `<service>/health`, publishes a heartbeat every `heartbeat_period_s` and feeds
  the systemd watchdog from the event loop, only while the service says it is healthy;
- runs `run(ctx)` in one TaskGroup; `ctx.ready()` declares the liveliness token and sends
  READY=1;
- SIGTERM/SIGINT cancel everything in order and exit 0; a failure exits 1, so systemd
  (Restart=on-failure) or the local launcher restarts the service.
"""

from __future__ import annotations

import argparse
import asyncio
import logging
import os
import signal
import sys
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from typing import NoReturn, TypeVar, cast

from pydantic import ValidationError

from shared import keys
from shared.bus import ZenohBus
from shared.bus_endpoints import Server
from shared.bus_protocol import Bus
from shared.clock import Clock, SystemClock
from shared.errors import BusError, ConfigError
from shared.logs import setup_logging
from shared.messages import Empty, Health, Message
from shared.sdnotify import notify, watchdog_period_s
from shared.settings import SETTINGS_FILE_ENV, ServiceSettings
from shared.zenoh_config import client_config

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_CONFIG = 78  # EX_CONFIG: do not restart, fix the configuration

S = TypeVar("S", bound=ServiceSettings)
Q = TypeVar("Q", bound=Message)

log = logging.getLogger("cableroute.runtime")


@dataclass
class ServiceContext:
    """Everything a service's `run` gets: settings, bus, clock, health state."""

    name: str
    settings: ServiceSettings
    bus: Bus
    clock: Clock
    started_monotonic: float
    state: str = "starting"
    healthy: bool = True
    detail: str = ""
    counters: dict[str, int] = field(default_factory=dict)

    def ready(self) -> None:
        """The service is up: declare presence, tell systemd."""
        self.state = "ready"
        self.bus.declare_alive(keys.alive(self.settings.cell, self.name))
        notify("READY=1\nSTATUS=ready")
        log.info("ready", extra={"service": self.name})

    def set_health(self, healthy: bool, detail: str = "") -> None:
        """Mark the service healthy or degraded (the watchdog stops while degraded)."""
        if healthy != self.healthy or detail != self.detail:
            log.log(
                logging.INFO if healthy else logging.WARNING,
                "health changed",
                extra={"healthy": healthy, "detail": detail},
            )
        self.healthy = healthy
        self.detail = detail
        if self.state in ("ready", "degraded"):
            self.state = "ready" if healthy else "degraded"

    def health(self) -> Health:
        """The health message now."""
        return Health(
            service=self.name,
            pid=os.getpid(),
            state=self.state,
            healthy=self.healthy,
            uptime_s=max(self.clock.monotonic() - self.started_monotonic, 0.0),
            counters={**self.bus.counters.as_dict(), **self.counters},
            detail=self.detail,
        )


class _Stop(Exception):  # noqa: N818 (a control-flow signal, not an error)
    """Raised inside the TaskGroup to end it on a signal."""


async def _heartbeat(ctx: ServiceContext) -> None:
    spec = keys.heartbeat(ctx.name)
    key = spec.key(ctx.settings.cell)
    period = ctx.settings.heartbeat_period_s
    deadline = ctx.clock.monotonic()
    while True:
        if ctx.state != "starting":
            ctx.bus.publish(key, ctx.health(), reliable=False)
        deadline += period
        await ctx.clock.sleep_until(deadline)


async def _watchdog(ctx: ServiceContext, period_s: float) -> None:
    deadline = ctx.clock.monotonic()
    while True:
        if ctx.healthy:
            notify("WATCHDOG=1")
        deadline += period_s
        await ctx.clock.sleep_until(deadline)


def _health_server(ctx: ServiceContext) -> Server[Empty]:
    async def answer(_: Empty) -> Health:
        return ctx.health()

    return ctx.bus.serve(keys.health(ctx.name).key(ctx.settings.cell), Empty, answer)


async def _wait_signal() -> None:
    loop = asyncio.get_running_loop()
    stop = asyncio.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        loop.add_signal_handler(sig, stop.set)
    await stop.wait()
    raise _Stop


async def run_service(
    name: str,
    settings: S,
    run: Callable[[ServiceContext], Awaitable[None]],
    clock: Clock | None = None,
) -> int:
    """Open the bus, run the service until a signal or its end; return the exit code."""
    clock = clock or SystemClock()
    conf = client_config(
        settings.zenoh_connect,
        base_file=settings.zenoh_config_file,
        user=settings.zenoh_user,
        password=settings.zenoh_password,
    )
    try:
        bus = await ZenohBus.open(conf)
    except BusError as exc:
        log.error("cannot join the cell", extra={"error": str(exc)})
        return EXIT_FAILURE
    ctx = ServiceContext(name, settings, bus, clock, clock.monotonic())
    watchdog = watchdog_period_s()
    code = EXIT_OK
    # Declared before the service can call ready(): presence implies a health answer.
    health = _health_server(ctx)
    try:
        async with asyncio.TaskGroup() as tg:
            tg.create_task(_wait_signal())
            tg.create_task(health.run())
            tg.create_task(_heartbeat(ctx))
            if watchdog is not None:
                tg.create_task(_watchdog(ctx, watchdog))
            await run(ctx)
            raise _Stop  # the service finished on its own
    except* _Stop:
        log.info("stopping", extra={"service": name})
    except* Exception as group:  # a failure: log every cause, exit non-zero for a restart
        for cause in group.exceptions:
            log.error("service failed", exc_info=cause, extra={"service": name})
        code = EXIT_FAILURE
    finally:
        ctx.state = "stopping"
        notify("STOPPING=1")
        bus.close()
    return code


async def serve_computed(
    ctx: ServiceContext,
    query: str,
    compute: Callable[[Q], Message],
    *,
    replies_topic: str,
    requests_topic: str | None = None,
) -> None:
    """Answer the queryable `query` with `compute` until stopped; declare ready first.

    `compute` is numerics (pure, maybe slow): it runs in a worker thread. Each reply is also
    published on `replies_topic`, and each request on `requests_topic` if given, so a
    recording holds both sides.
    """
    cell = ctx.settings.cell
    spec = keys.query(query)
    out_key = keys.topic(replies_topic).key(cell)
    in_key = None if requests_topic is None else keys.topic(requests_topic).key(cell)

    async def answer(req: Q) -> Message:
        if in_key is not None:
            ctx.bus.publish(in_key, req)
        reply = await asyncio.to_thread(compute, req)
        ctx.bus.publish(out_key, reply, reliable=False)
        return reply

    server = ctx.bus.serve(spec.key(cell), cast(type[Q], spec.request), answer)
    ctx.ready()
    await server.run()


def _parse_args(name: str, argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog=f"cableroute {name}", description=f"the {name} service")
    parser.add_argument("--config", help=f"settings file (or ${SETTINGS_FILE_ENV})")
    return parser.parse_args(argv)


def load_settings(settings_cls: type[S]) -> S:
    """Build settings from file + environment, as a ConfigError naming what is wrong."""
    try:
        return settings_cls()
    except ValidationError as exc:
        lines = [f"{'.'.join(map(str, e['loc'])) or '?'}: {e['msg']}" for e in exc.errors()]
        raise ConfigError(f"{settings_cls.service} settings invalid: " + "; ".join(lines)) from None


def service_main(
    settings_cls: type[S],
    run: Callable[[ServiceContext], Awaitable[None]],
    argv: list[str] | None = None,
) -> NoReturn:
    """The `main()` of a service process: never returns, exits with a systemd-aware code."""
    name = settings_cls.service
    args = _parse_args(name, argv)
    if args.config:
        os.environ[SETTINGS_FILE_ENV] = args.config
    try:
        settings = load_settings(settings_cls)
    except ConfigError as exc:
        setup_logging(name, "INFO", "json")
        log.error("bad configuration", extra={"error": str(exc)})
        sys.exit(EXIT_CONFIG)
    setup_logging(name, settings.log_level, settings.log_format)
    log.info("starting", extra={"pid": os.getpid(), "cell": settings.cell})
    started = time.monotonic()
    code = asyncio.run(run_service(name, settings, run))
    log.info("exited", extra={"code": code, "ran_s": round(time.monotonic() - started, 3)})
    sys.exit(code)
