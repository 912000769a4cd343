"""The schema of a graph file (deploy/graphs/*.yaml): the router, the services, the cell file.

A graph file is what `cableroute up -f FILE` runs and what `cableroute deploy units` renders
as systemd units, in the spirit of a compose file. Its services start in the order written
and stop in reverse; a service's `after` may name only services above it. `optional`
services start only when asked (`--view` starts the viewer, `--only` may name them), after
all the others, and get no systemd unit. Paths are
relative to the graph file. Every model is frozen and refuses unknown fields, so a typo is
an error naming the field (`load_graph`). To add a service, add a row to a graph file.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from shared.errors import ConfigError
from shared.keys import check_name
from shared.strict_yaml import describe, load_yaml

ROUTER_NAME = "router"
DEFAULT_PORT = 7447
_ENV_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
# Set for every child by the launcher or from the graph's own fields: not in `environment`.
RESERVED_ENV = {
    "CABLEROUTE_CELL": "the graph's cell (or --cell)",
    "CABLEROUTE_ZENOH_CONNECT": "the graph's router",
    "CABLEROUTE_CELL_FILE": "the graph's cell_file",
    "CABLEROUTE_SCENE_FILE": "the graph's scene (or --scene)",
    "CABLEROUTE_GRAPH_FILE": "the graph file itself",
    "NOTIFY_SOCKET": "the launcher",
}


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


def _check_environment(env: dict[str, str]) -> dict[str, str]:
    for name in env:
        if not _ENV_NAME.match(name):
            raise ValueError(f"{name!r} is not an environment variable name")
        if name in RESERVED_ENV:
            raise ValueError(f"{name} comes from {RESERVED_ENV[name]}, not from environment")
    return env


class RestartPolicy(_Frozen):
    """Restart a crashed process up to `limit` times within `window_s` seconds, then give
    up (systemd: StartLimitBurst = limit + 1 in StartLimitIntervalSec = window_s)."""

    limit: int = Field(3, ge=0)
    window_s: float = Field(60.0, gt=0)


class ServiceSpec(_Frozen):
    """How to run one service process (`python -m <module>`); `settings` is the service's
    section of the settings file, `environment` variables only it gets."""

    name: str
    module: str = Field(description="Python module run with -m (default services.<name>)")
    about: str = ""
    after: tuple[str, ...] = ()
    restart: RestartPolicy = RestartPolicy()
    stop_timeout_s: float = Field(10.0, gt=0)
    watchdog_s: float = Field(5.0, gt=0)
    environment: dict[str, str] = Field(default_factory=dict)
    settings: dict[str, Any] = Field(default_factory=dict)

    @field_validator("name")
    @classmethod
    def _name(cls, value: str) -> str:
        return check_name("service", value)

    @field_validator("environment")
    @classmethod
    def _env(cls, value: dict[str, str]) -> dict[str, str]:
        return _check_environment(value)

    @model_validator(mode="before")
    @classmethod
    def _default_module(cls, data: Any) -> Any:
        if isinstance(data, dict) and not data.get("module"):
            return {**data, "module": f"services.{data.get('name')}"}
        return data

    @property
    def argv(self) -> tuple[str, ...]:
        """The command after the Python interpreter."""
        return ("-m", self.module)


class RouterSpec(_Frozen):
    """The cell's Zenoh router: opened by the launcher on 127.0.0.1:`port`, or (`connect`)
    one already running elsewhere that the services join; its restart and timeouts are
    its systemd unit's."""

    port: int | None = Field(None, ge=1, le=65535)
    connect: str | None = Field(None, pattern=r"^(tcp|tls|quic|udp)/.+:\d+$")
    restart: RestartPolicy = RestartPolicy(limit=5)
    stop_timeout_s: float = Field(5.0, gt=0)
    watchdog_s: float = Field(5.0, gt=0)

    @model_validator(mode="after")
    def _one_router(self) -> RouterSpec:
        if self.port is not None and self.connect is not None:
            raise ValueError("give port (a router of the launcher) or connect, not both")
        return self

    @property
    def endpoint(self) -> str:
        """Where the services connect."""
        return self.connect or f"tcp/127.0.0.1:{self.port or DEFAULT_PORT}"

    def as_service(self) -> ServiceSpec:
        """The router as a process of its own (`python -m services.router`, a systemd unit)."""
        return ServiceSpec(
            name=ROUTER_NAME,
            module="services.router",
            about="the cell's Zenoh router (authentication, access control)",
            restart=self.restart,
            stop_timeout_s=self.stop_timeout_s,
            watchdog_s=self.watchdog_s,
        )


class Graph(_Frozen):
    """One graph file: the cell's name on the bus, its cell file (given to every service as
    CABLEROUTE_CELL_FILE), the scene a simulated cell is built from, common environment,
    the router, the services in start order and the optional services."""

    name: str
    cell: str = "cell1"
    cell_file: Path
    scene: Path | None = None
    environment: dict[str, str] = Field(default_factory=dict)
    router: RouterSpec = RouterSpec()
    services: tuple[ServiceSpec, ...] = Field(min_length=1)
    optional: tuple[ServiceSpec, ...] = ()
    source: Path | None = Field(None, description="the file it was read from")

    @field_validator("cell")
    @classmethod
    def _cell(cls, value: str) -> str:
        return check_name("cell", value)

    @field_validator("environment")
    @classmethod
    def _env(cls, value: dict[str, str]) -> dict[str, str]:
        return _check_environment(value)

    @model_validator(mode="after")
    def _order(self) -> Graph:
        seen: set[str] = set()
        rows = [("services", s) for s in self.services] + [("optional", s) for s in self.optional]
        for section, spec in rows:
            if spec.name == ROUTER_NAME:
                raise ValueError(f"{section}.{ROUTER_NAME}: the name is the router's")
            if spec.name in seen:
                raise ValueError(f"{section}.{spec.name}: given twice")
            later = [name for name in spec.after if name not in seen]
            if later:
                raise ValueError(
                    f"{section}.{spec.name}.after: {', '.join(later)} not a service above it"
                )
            seen.add(spec.name)
        return self

    def service(self, name: str) -> ServiceSpec:
        """The service called `name` (of `services` or `optional`)."""
        for spec in (*self.services, *self.optional):
            if spec.name == name:
                return spec
        known = [s.name for s in (*self.services, *self.optional)]
        raise KeyError(f"no service {name!r}; known: {', '.join(known)}")

    @property
    def names(self) -> tuple[str, ...]:
        """The services' names, in start order."""
        return tuple(s.name for s in self.services)

    def only(self, names: list[str]) -> Graph:
        """The graph with just the services `names` (in the graph's order, `after` trimmed to
        them); KeyError naming an unknown one."""
        for name in names:
            self.service(name)
        kept = [s for s in (*self.services, *self.optional) if s.name in names]
        trimmed = [
            s.model_copy(update={"after": tuple(a for a in s.after if a in names)}) for s in kept
        ]
        left = tuple(s for s in self.optional if s.name not in names)
        return self.model_copy(update={"services": tuple(trimmed), "optional": left})

    def with_optional(self, name: str) -> Graph:
        """The graph with its optional service `name` started last (unchanged when it is
        already a service); KeyError naming an unknown one."""
        if name in self.names:
            return self
        spec = next((s for s in self.optional if s.name == name), None)
        if spec is None:
            known = ", ".join(s.name for s in self.optional) or "none"
            raise KeyError(f"no optional service {name!r} in graph {self.name} (has: {known})")
        left = tuple(s for s in self.optional if s.name != name)
        return self.model_copy(update={"services": (*self.services, spec), "optional": left})

    @property
    def simulated(self) -> bool:
        """Whether the graph runs the simulated cell (its world is built from `scene`)."""
        return any(s.module == "services.sim_cell" for s in self.services)


def _where(loc: tuple[int | str, ...], names: dict[str, list[str]]) -> str:
    """A pydantic error location as the graph file spells it (services by name)."""
    parts = [str(p) for p in loc]
    if len(parts) >= 2 and parts[0] in names and parts[1].isdigit():
        index, section = int(parts[1]), names[parts[0]]
        parts[1] = section[index] if index < len(section) else parts[1]
    return ".".join(parts)


def _rows(where: str, section: str, data: Any) -> list[dict[str, Any]]:
    """The services of a section (name: settings) as rows with their name."""
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: {section}: a mapping of service name to its settings")
    rows = []
    for name, body in data.items():
        if body is not None and not isinstance(body, dict):
            raise ConfigError(f"{where}: {section}.{name}: a mapping")
        if body is not None and "name" in body:
            raise ConfigError(f"{where}: {section}.{name}.name: the key above is the name")
        rows.append({"name": name, **(body or {})})
    return rows


def parse_graph(data: Any, source: Path) -> Graph:
    """A graph from parsed YAML; relative paths are relative to `source`'s folder."""
    where = f"graph {source}"
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: a graph file must be a mapping")
    sections = {"services": _rows(where, "services", data.get("services"))}
    if "optional" in data:
        sections["optional"] = _rows(where, "optional", data["optional"])
    names = {key: [str(row["name"]) for row in rows] for key, rows in sections.items()}
    source = source.resolve()
    folder = source.parent
    fields = {**data, **sections, "source": source}
    for key in ("cell_file", "scene"):
        if isinstance(data.get(key), str):
            fields[key] = (folder / data[key]).resolve()
    try:
        return Graph.model_validate(fields)
    except ValidationError as exc:
        first = exc.errors()[0]
        msg = first["msg"].removeprefix("Value error, ")
        more = f" (and {exc.error_count() - 1} more)" if exc.error_count() > 1 else ""
        field = _where(first["loc"], names)
        raise ConfigError(f"{where}: {field + ': ' if field else ''}{msg}{more}") from None


def load_graph(path: Path) -> Graph:
    """Read and check a graph file; ConfigError naming the file and the field."""
    try:
        data = load_yaml(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(f"graph {path}: cannot read: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"graph {path}: not valid YAML: {describe(exc)}") from None
    return parse_graph(data, path)
