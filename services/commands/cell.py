"""`cableroute health`, `cableroute stop`, and one command per service of the shipped graph
(its optional services too)."""

from __future__ import annotations

import argparse
import asyncio
import importlib
import os
from pathlib import Path

import zenoh

from services.commands.cell_args import cell_name
from services.commands.exit_codes import (
    EXIT_CANNOT_RUN,
    EXIT_DONE,
    EXIT_FAILED,
    fail,
    run_service_main,
)
from services.commands.packaged import default_graph
from shared import keys
from shared.bus import ZenohBus
from shared.deployment.service_table import DEFAULT_PORT
from shared.deployment.zenoh_credentials import PASSWORD_ENV, USER_ENV
from shared.errors import BusError, RequestError
from shared.messages import Empty, Health, StopCommand
from shared.zenoh_config import client_config


def _cell_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--cell", type=cell_name, default="cell1", help="cell name (default cell1)")
    parser.add_argument("--port", type=int, default=DEFAULT_PORT, help="router port on 127.0.0.1")
    parser.add_argument("--connect", help="router endpoint (default tcp/127.0.0.1:PORT)")


def _endpoint(args: argparse.Namespace) -> str:
    return str(args.connect or f"tcp/127.0.0.1:{args.port}")


def _client(args: argparse.Namespace) -> zenoh.Config:
    """A client of the router as $CABLEROUTE_ZENOH_USER (TLS: $CABLEROUTE_ZENOH_CONFIG_FILE)."""
    base = os.environ.get("CABLEROUTE_ZENOH_CONFIG_FILE")
    return client_config(
        [_endpoint(args)],
        base_file=Path(base) if base else None,
        user=os.environ.get(USER_ENV),
        password=os.environ.get(PASSWORD_ENV),
    )


async def _health(args: argparse.Namespace) -> int:
    try:
        bus = await ZenohBus.open(_client(args))
    except BusError as exc:
        return fail("health", f"no router reachable at {_endpoint(args)}: {exc}", EXIT_CANNOT_RUN)
    missing = 0
    try:
        for spec in default_graph().services:
            key = keys.health(spec.name).key(args.cell)
            try:
                h = await bus.request(key, Empty(), Health, timeout_s=args.timeout_s)
            except (BusError, RequestError) as exc:
                print(f"{spec.name:20s} MISSING  {exc}")
                missing += 1
                continue
            state = "ok" if h.healthy else "DEGRADED"
            print(
                f"{spec.name:20s} {state:8s} {h.state:9s} pid {h.pid:<7d} up {h.uptime_s:8.1f} s"
                f"  decode_errors {h.counters.get('decode_errors', 0)}  {h.detail}"
            )
    finally:
        bus.close()
    return EXIT_FAILED if missing else EXIT_DONE


async def _stop(args: argparse.Namespace) -> int:
    not_sent = "stop NOT sent, the robot was NOT reached"
    try:
        bus = await ZenohBus.open(_client(args))
    except BusError as exc:
        reason = f"no router reachable at {_endpoint(args)}: {exc}"
        return fail("stop", f"{not_sent}: {reason}", EXIT_CANNOT_RUN)
    key = keys.topic("robot.cmd.stop").key(args.cell)
    try:
        await bus.wait_for_subscribers(key, StopCommand, timeout_s=args.timeout_s)
        bus.publish(key, StopCommand(reason=args.reason, source="cli"))
    except BusError:
        reason = f"no robot gateway subscribed to {key} within {args.timeout_s} s"
        return fail("stop", f"{not_sent}: {reason}", EXIT_CANNOT_RUN)
    finally:
        bus.close()
    print("stop sent")
    return EXIT_DONE


def _run_service(args: argparse.Namespace) -> int:
    module = importlib.import_module(f"{default_graph().service(args.command).module}.app")
    argv = ["--config", args.config] if args.config else []
    return run_service_main(module.main, argv)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add health, stop and one command per service of the shipped graph."""
    health = sub.add_parser("health", help="ask every service for its health")
    _cell_args(health)
    health.add_argument("--timeout-s", type=float, default=2.0)
    health.set_defaults(func=lambda a: asyncio.run(_health(a)))

    stop = sub.add_parser("stop", help="operator stop: halt the robot at once")
    _cell_args(stop)
    stop.add_argument("--reason", default="operator stop")
    stop.add_argument("--timeout-s", type=float, default=2.0)
    stop.set_defaults(func=lambda a: asyncio.run(_stop(a)))

    graph = default_graph()
    for spec in (*graph.services, *graph.optional):
        p = sub.add_parser(spec.name, help=f"run the {spec.name} service ({spec.about})")
        p.add_argument("--config", help="settings file")
        p.set_defaults(func=_run_service)
