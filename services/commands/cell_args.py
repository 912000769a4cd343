"""What the commands on a cell share: the cell's name as an argparse type, the graph file,
the run-state folder, and a bus to a running cell's router.

A command on a running cell (`start`, `echo`, `hz`) reaches the router the run-state names
(`--cell`, `--state-dir`, or the one cell up), or with `--connect ENDPOINT` any router (a
cell under systemd, another host; then `--cell` is the cell's name, default cell1). It logs
in as $CABLEROUTE_ZENOH_USER, else as the operator of a `--secure` cell (its run-state
names the credentials), with TLS from $CABLEROUTE_ZENOH_CONFIG_FILE.
"""

from __future__ import annotations

import argparse
import os
from dataclasses import dataclass
from pathlib import Path

import zenoh

from services.commands.packaged import DEFAULT_GRAPH, default_graph
from shared import keys
from shared.bus import ZenohBus
from shared.deployment.run_state import RunState, find_cell, read_state
from shared.deployment.service_table import Graph, load_graph
from shared.deployment.zenoh_credentials import PASSWORD_ENV, USER_ENV
from shared.errors import BusError, ConfigError
from shared.zenoh_config import client_config

DEFAULT_CELL = "cell1"


def cell_name(text: str) -> str:
    """An argparse type: a cell name that fits in a key expression (else a usage error)."""
    try:
        return keys.check_name("cell", text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def graph_of(args: argparse.Namespace) -> Graph:
    """The graph of `-f` (default the shipped one), cut to `--only` if given (KeyError
    naming a service it does not have)."""
    graph = load_graph(Path(args.file)) if args.file else default_graph(DEFAULT_GRAPH)
    if getattr(args, "only", None):
        graph = graph.only([name.strip() for name in args.only.split(",") if name.strip()])
    return graph


def state_dir_arg(parser: argparse.ArgumentParser) -> None:
    """--state-dir: the cell's run-state folder (default one per cell under the runtime dir)."""
    parser.add_argument(
        "--state-dir",
        metavar="DIR",
        help="the cell's run-state folder (default $XDG_RUNTIME_DIR/cableroute/<cell>)",
    )


def target_args(parser: argparse.ArgumentParser) -> None:
    """--cell, --state-dir and --connect: which running cell a command acts on."""
    parser.add_argument("--cell", type=cell_name, help="which cell (default: the one up)")
    state_dir_arg(parser)
    parser.add_argument(
        "--connect", metavar="ENDPOINT", help="a router to use instead of the run-state's"
    )


@dataclass(frozen=True)
class Target:
    """The cell a command acts on: its name, its router, its run-state (None: --connect)."""

    cell: str
    endpoint: str
    state: RunState | None


def target(args: argparse.Namespace) -> Target:
    """The cell of --connect/--cell, else the run-state's; CellNotUpError when there is none."""
    if args.connect:
        return Target(args.cell or DEFAULT_CELL, args.connect, None)
    state_dir = Path(args.state_dir) if args.state_dir else None
    state = read_state(find_cell(state_dir, args.cell))
    return Target(state.cell, state.endpoint, state)


def _credentials(state: RunState | None) -> tuple[str | None, str | None]:
    user, password = os.environ.get(USER_ENV), os.environ.get(PASSWORD_ENV)
    if user is not None or state is None or state.operator_env is None:
        return user, password
    try:
        lines = state.operator_env.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise ConfigError(f"{state.operator_env}: cannot read: {exc.strerror}") from None
    env = dict(line.split("=", 1) for line in lines if "=" in line)
    return env.get(USER_ENV), env.get(PASSWORD_ENV)


def client(where: Target) -> zenoh.Config:
    """A client configuration for the target's router."""
    base = os.environ.get("CABLEROUTE_ZENOH_CONFIG_FILE")
    user, password = _credentials(where.state)
    return client_config(
        [where.endpoint], base_file=Path(base) if base else None, user=user, password=password
    )


async def open_bus(where: Target) -> ZenohBus:
    """A bus on the target's router; BusError naming the endpoint when none answers."""
    try:
        return await ZenohBus.open(client(where))
    except BusError as exc:
        raise BusError(f"no router reachable at {where.endpoint}: {exc}") from None
