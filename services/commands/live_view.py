"""`--view PORT` of `route` and `up`: the cell with the viewer service, live in Foxglove.

The viewer is an optional service of the graph file (its `optional` section): `--view`
starts it last, on 127.0.0.1:PORT.
"""

from __future__ import annotations

import argparse
import socket

from shared import keys
from shared.deployment.service_table import Graph

VIEW_HOST = "127.0.0.1"
LAYOUT = "deploy/foxglove/cableroute-layout.json"


def view_port(text: str) -> int:
    """An argparse type: a TCP port free on 127.0.0.1 (else a usage error naming it)."""
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a port number") from None
    if not 1 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"port {port} is not in 1..65535")
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        try:
            probe.bind((VIEW_HOST, port))
        except OSError as exc:
            raise argparse.ArgumentTypeError(
                f"port {port} on {VIEW_HOST}: {exc.strerror}"
            ) from None
    return port


def add_view_option(parser: argparse.ArgumentParser) -> None:
    """Add `--view PORT`."""
    parser.add_argument(
        "--view",
        type=view_port,
        metavar="PORT",
        help="serve the live Foxglove view on ws://127.0.0.1:PORT (open it in Foxglove with "
        f"Open connection → Foxglove WebSocket; layout {LAYOUT})",
    )


def with_view(graph: Graph, env: dict[str, str], port: int | None) -> tuple[Graph, dict[str, str]]:
    """The graph and environment with the viewer on `port` (unchanged for None); KeyError
    when the graph has no viewer service."""
    if port is None:
        return graph, env
    return graph.with_optional(keys.VIEWER), {
        **env,
        "VIEWER_HOST": VIEW_HOST,
        "VIEWER_PORT": str(port),
    }


def view_url(port: int) -> str:
    """The URL Foxglove connects to."""
    return f"ws://{VIEW_HOST}:{port}"
