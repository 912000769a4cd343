"""How every Zenoh key is formed: `cableroute/<cell>/<service>/<topic>`.

The service names, the spec of a topic (its key, message type, publisher and delivery:
`EVERY` for commands and events, `LATEST` for state streams) and of a request/reply
query, and the builders of liveliness and wildcard keys. The table of every topic and
query is `shared.keys`, which re-exports all of this.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import StrEnum

from shared.messages import Message

ROOT = "cableroute"
_NAME = re.compile(r"^[a-z0-9][a-z0-9_\-]*$")

TACTILE_GATEWAY = "tactile_gateway"
ROBOT_GATEWAY = "robot_gateway"
SHAPE_ESTIMATOR = "shape_estimator"
FIELD_PLANNER = "field_planner"
ROUTING_SUPERVISOR = "routing_supervisor"
SIM_CELL = "sim_cell"
SIM_DEVICES = "sim_devices"  # the simulated cell's fake devices (hardware drivers on the sim)
SIM = "sim"  # the key segment of the simulated cell's ground truth and driver links
RECORDER = "recorder"
VIEWER = "viewer"  # the live Foxglove view (optional: publishes nothing but its health)
OPERATOR = "operator"
BENCH = "bench"  # the key segment of benchmarks' probes (benchmarks/ only, no service)

SERVICES = (
    TACTILE_GATEWAY,
    ROBOT_GATEWAY,
    SHAPE_ESTIMATOR,
    FIELD_PLANNER,
    ROUTING_SUPERVISOR,
)


class Delivery(StrEnum):
    """How a subscriber wants a topic."""

    EVERY = "every"  # commands, events: every sample, in order, bounded FIFO
    LATEST = "latest"  # state streams: only the newest sample


@dataclass(frozen=True)
class TopicSpec:
    """One row of the topic table."""

    name: str
    owner: str  # the key's service segment
    topic: str
    message: type[Message]
    publisher: str
    delivery: Delivery
    about: str
    rate_hz: float = 0.0  # nominal rate of a periodic stream; 0: published when something happens

    def key(self, cell: str) -> str:
        """The concrete key for a cell."""
        return f"{cell_root(cell)}/{self.owner}/{self.topic}"


@dataclass(frozen=True)
class QuerySpec:
    """One request/reply service (a Zenoh queryable)."""

    name: str
    owner: str
    topic: str
    request: type[Message]
    reply: type[Message]
    about: str

    def key(self, cell: str) -> str:
        """The concrete key for a cell."""
        return f"{cell_root(cell)}/{self.owner}/{self.topic}"


def check_name(kind: str, name: str) -> str:
    """Reject a cell or service name that would break a key expression."""
    if not _NAME.match(name):
        raise ValueError(f"{kind} {name!r}: use lowercase letters, digits, '_' or '-'")
    return name


def cell_root(cell: str) -> str:
    """`cableroute/<cell>`."""
    return f"{ROOT}/{check_name('cell', cell)}"


def alive(cell: str, service: str) -> str:
    """The liveliness token key of a service."""
    return f"{cell_root(cell)}/{check_name('service', service)}/alive"


def alive_all(cell: str) -> str:
    """Key expression matching every service's liveliness token."""
    return f"{cell_root(cell)}/*/alive"


def everything(cell: str) -> str:
    """Key expression matching every key of a cell."""
    return f"{cell_root(cell)}/**"


def bench(cell: str, probe: str) -> str:
    """A benchmark's probe key, `cableroute/<cell>/bench/<probe>`: raw bytes, no message."""
    return f"{cell_root(cell)}/{BENCH}/{check_name('probe', probe)}"


def sim_root(cell: str) -> str:
    """Ground truth only the simulated cell publishes: `cableroute/<cell>/sim/...`."""
    return f"{cell_root(cell)}/{SIM}"


def service_of_alive_key(key: str) -> str:
    """The service name in a liveliness key."""
    parts = key.split("/")
    if len(parts) != 4 or parts[0] != ROOT or parts[3] != "alive":
        raise ValueError(f"not a liveliness key: {key!r}")
    return parts[2]
