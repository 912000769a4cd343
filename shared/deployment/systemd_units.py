"""systemd units for a cell, rendered from its graph file (so they match `cableroute up -f`).

One `Type=notify` unit per service of the graph, one for the Zenoh router (`python -m
services.router`, its restart and timeouts from the graph's `router`), all grouped by
`cableroute.target`. From each service: `WatchdogSec` = `watchdog_s`, `TimeoutStopSec` =
`stop_timeout_s`, `StartLimitBurst` = `restart.limit + 1` starts within
`StartLimitIntervalSec` = `restart.window_s` (the launcher allows the first start plus
`restart.limit` restarts in its window), `After=`/`Requires=` the router and its `after`,
`Environment=` the graph's and its own `environment`, CABLEROUTE_CELL_FILE (the graph's
cell file, installed as <config-dir>/cells/<name>) and, when the graph has settings,
CABLEROUTE_SETTINGS_FILE (<config-dir>/settings.yaml). Exit 78 (EX_CONFIG) is never retried.

Without a `user`, every unit runs under its own `DynamicUser=` UID, so no service can read
another's environment (its Zenoh password) through /proc; with one `user` for all they
share a UID and that separation is lost (the units say so).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import PurePosixPath

from shared.deployment.graph_env import settings_yaml
from shared.deployment.service_table import ROUTER_NAME, Graph, ServiceSpec
from shared.keys import check_name

TARGET = "cableroute.target"
EX_CONFIG = 78
READY_TIMEOUT_S = 30.0  # as the launcher's ready_timeout_s
RESTART_DELAY_S = 0.5
TLS_KEY_CREDENTIAL = "tls.key"  # a service's TLS key, as a credential of its unit
ROUTER_KEY_CREDENTIAL = "router.key"
DEFAULT_VENV = PurePosixPath("/opt/cableroute/venv")
DEFAULT_CONFIG_DIR = PurePosixPath("/etc/cableroute")

# Services whose driver opens a local device (serial/USB pads): no PrivateDevices= for them.
DEVICE_SERVICES = frozenset({"tactile_gateway"})

# Families: UNIX (sd_notify), INET/INET6 (Zenoh over TCP), NETLINK (getifaddrs: Zenoh lists
# the interfaces of each link).
ADDRESS_FAMILIES = "AF_UNIX AF_INET AF_INET6 AF_NETLINK"

HARDENING = (
    ("NoNewPrivileges", "yes"),
    ("ProtectSystem", "strict"),
    ("ProtectHome", "yes"),
    ("PrivateTmp", "yes"),
    ("ProtectKernelTunables", "yes"),
    ("ProtectKernelModules", "yes"),
    ("ProtectKernelLogs", "yes"),
    ("ProtectControlGroups", "yes"),
    ("ProtectClock", "yes"),
    ("ProtectHostname", "yes"),
    ("ProtectProc", "invisible"),
    ("RestrictAddressFamilies", ADDRESS_FAMILIES),
    ("RestrictNamespaces", "yes"),
    ("RestrictRealtime", "yes"),
    ("RestrictSUIDSGID", "yes"),
    ("LockPersonality", "yes"),
    ("SystemCallArchitectures", "native"),
    ("SystemCallFilter", "@system-service"),
    ("SystemCallErrorNumber", "EPERM"),
    ("CapabilityBoundingSet", ""),
    ("AmbientCapabilities", ""),
    ("UMask", "0027"),
)


@dataclass(frozen=True)
class InstallLayout:
    """Where a cell is installed: the venv, the configuration directory, the user, the cell."""

    venv: PurePosixPath = DEFAULT_VENV
    config_dir: PurePosixPath = DEFAULT_CONFIG_DIR
    user: str | None = None  # None: a DynamicUser per unit
    cell: str = "cell1"
    tls: bool = False  # mutual TLS: keys as credentials, a client config per service

    def __post_init__(self) -> None:
        check_name("cell", self.cell)
        if not self.venv.is_absolute() or not self.config_dir.is_absolute():
            raise ValueError("venv and config_dir must be absolute paths")
        if self.user is not None and not self.user.replace("-", "").replace("_", "").isalnum():
            raise ValueError(f"user {self.user!r}: use letters, digits, '-' or '_'")

    @property
    def python(self) -> PurePosixPath:
        """The venv's interpreter (ExecStart)."""
        return self.venv / "bin" / "python"

    @property
    def router_config(self) -> PurePosixPath:
        """The router's JSON5 configuration."""
        return self.config_dir / "zenoh" / "router.json5"

    @property
    def router_credentials(self) -> PurePosixPath:
        """The router's `user:password` dictionary (root-only; passed as a credential)."""
        return self.config_dir / "zenoh" / "credentials.txt"

    @property
    def cell_env(self) -> PurePosixPath:
        """Optional settings common to every service (e.g. CABLEROUTE_ZENOH_CONNECT)."""
        return self.config_dir / "cell.env"

    def cell_file(self, graph: Graph) -> PurePosixPath:
        """Where the graph's cell file is installed."""
        return self.config_dir / "cells" / graph.cell_file.name

    @property
    def settings_file(self) -> PurePosixPath:
        """The settings file rendered from the graph's `settings` (see `settings_yaml`)."""
        return self.config_dir / "settings.yaml"

    def service_env(self, name: str) -> PurePosixPath:
        """The environment file with one service's Zenoh user and password."""
        return self.config_dir / "credentials" / f"{name}.env"

    @property
    def tls_dir(self) -> PurePosixPath:
        """Certificates (`<user>.pem`, `ca.pem`), keys and per-service client configs."""
        return self.config_dir / "tls"


def credential_path(name: str, credential: str) -> PurePosixPath:
    """Where systemd puts a `LoadCredential=` file of a unit ($CREDENTIALS_DIRECTORY)."""
    return PurePosixPath("/run/credentials") / unit_name(name) / credential


def unit_name(name: str) -> str:
    """`cableroute-<name>.service`."""
    return f"cableroute-{name}.service"


def _seconds(value_s: float) -> str:
    if value_s <= 0:
        raise ValueError(f"a time span must be > 0 s, got {value_s}")
    ms = round(value_s * 1000)
    return f"{ms // 1000}s" if ms % 1000 == 0 else f"{ms}ms"


def _section(name: str, items: Sequence[tuple[str, str]]) -> str:
    return "\n".join([f"[{name}]", *(f"{k}={v}" for k, v in items)])


def _user(layout: InstallLayout) -> list[tuple[str, str]]:
    if layout.user is None:
        return [("DynamicUser", "yes")]
    return [("User", layout.user), ("Group", layout.user)]


def _generated(graph: Graph) -> str:
    source = "a graph" if graph.source is None else f"graph {graph.source.name}"
    return f"# Generated by `cableroute deploy units` from {source}: do not edit, regenerate."


def _environment(name: str, value: str) -> str:
    """One `Environment=` value, quoted when it has a space, quote, backslash or '%'."""
    text = f"{name}={value}"
    if not any(c in text for c in ' "\\%\t'):
        return text
    escaped = text.replace("\\", "\\\\").replace('"', '\\"').replace("%", "%%")
    return f'"{escaped}"'


def _header(layout: InstallLayout, graph: Graph) -> str:
    lines = [_generated(graph)]
    if layout.user is not None:
        lines.append(
            f"# Every unit runs as {layout.user}: services can read each other's environment."
        )
    return "\n".join(lines)


def _unit(
    spec: ServiceSpec,
    layout: InstallLayout,
    graph: Graph,
    exec_start: str,
    extra: list[tuple[str, str]],
) -> str:
    deps = [ROUTER_NAME, *spec.after] if spec.name != ROUTER_NAME else []
    needs = " ".join(unit_name(d) for d in deps)
    unit: list[tuple[str, str]] = [
        ("Description", f"cableroute {spec.name} ({layout.cell}): {spec.about}"),
        ("PartOf", TARGET),
        ("After", " ".join(["network.target", *(unit_name(d) for d in deps)])),
    ]
    if needs:
        unit.append(("Requires", needs))
    unit += [
        ("StartLimitIntervalSec", _seconds(spec.restart.window_s)),
        ("StartLimitBurst", str(spec.restart.limit + 1)),
    ]
    state = f"cableroute/{spec.name}"
    service: list[tuple[str, str]] = [
        ("Type", "notify"),
        ("NotifyAccess", "main"),
        ("ExecStart", exec_start),
        ("Environment", "PYTHONUNBUFFERED=1"),
        ("Environment", f"CABLEROUTE_CELL={layout.cell}"),
        *extra,
        ("WatchdogSec", _seconds(spec.watchdog_s)),
        ("TimeoutStartSec", _seconds(READY_TIMEOUT_S)),
        ("TimeoutStopSec", _seconds(spec.stop_timeout_s)),
        ("Restart", "on-failure"),
        ("RestartSec", _seconds(RESTART_DELAY_S)),
        ("RestartPreventExitStatus", str(EX_CONFIG)),
        ("StandardOutput", "journal"),
        ("StandardError", "journal"),
        ("SyslogIdentifier", f"cableroute-{spec.name}"),
        *_user(layout),
        ("StateDirectory", state),
        ("WorkingDirectory", f"%S/{state}"),
        *HARDENING,
    ]
    if spec.name not in DEVICE_SERVICES:
        service.append(("PrivateDevices", "yes"))
    return (
        "\n\n".join(
            [
                _header(layout, graph),
                _section("Unit", unit),
                _section("Service", service),
                _section("Install", [("WantedBy", TARGET)]),
            ]
        )
        + "\n"
    )


def service_unit(spec: ServiceSpec, layout: InstallLayout, graph: Graph) -> str:
    """The unit of one service of the graph."""
    exec_start = " ".join([str(layout.python), *spec.argv])
    env = {"CABLEROUTE_CELL_FILE": str(layout.cell_file(graph))}
    if settings_yaml(graph) is not None:
        env["CABLEROUTE_SETTINGS_FILE"] = str(layout.settings_file)
    env.update(graph.environment)
    env.update(spec.environment)
    extra = [("Environment", _environment(k, v)) for k, v in env.items()]
    extra += [
        ("EnvironmentFile", f"-{layout.cell_env}"),
        ("EnvironmentFile", str(layout.service_env(spec.name))),
    ]
    if layout.tls:
        extra += [
            ("Environment", f"CABLEROUTE_ZENOH_CONFIG_FILE={layout.tls_dir}/{spec.name}.json5"),
            ("LoadCredential", f"{TLS_KEY_CREDENTIAL}:{layout.tls_dir}/{spec.name}.key"),
        ]
    return _unit(spec, layout, graph, exec_start, extra)


def router_unit(layout: InstallLayout, graph: Graph) -> str:
    """The unit of the cell's Zenoh router (its credentials dictionary as a credential)."""
    router = graph.router.as_service()
    exec_start = " ".join([str(layout.python), *router.argv, "--config", str(layout.router_config)])
    extra = [("LoadCredential", f"credentials.txt:{layout.router_credentials}")]
    if layout.tls:
        extra.append(("LoadCredential", f"{ROUTER_KEY_CREDENTIAL}:{layout.tls_dir}/router.key"))
    return _unit(router, layout, graph, exec_start, extra)


def target_unit(layout: InstallLayout, graph: Graph) -> str:
    """`cableroute.target`: starting it starts the router and every service."""
    units = " ".join(unit_name(name) for name in (ROUTER_NAME, *graph.names))
    unit = [
        ("Description", f"cableroute cell {layout.cell}: the Zenoh router and every service"),
        ("Wants", units),
        ("After", units),
    ]
    return (
        "\n\n".join(
            [
                _generated(graph),
                _section("Unit", unit),
                _section("Install", [("WantedBy", "multi-user.target")]),
            ]
        )
        + "\n"
    )


def render_units(layout: InstallLayout, graph: Graph) -> dict[str, str]:
    """Every unit file of a cell by file name: the target, the router, one per service
    (the graph's checks hold: `after` names services above, no service called router)."""
    units = {
        TARGET: target_unit(layout, graph),
        unit_name(ROUTER_NAME): router_unit(layout, graph),
    }
    for spec in graph.services:
        units[unit_name(spec.name)] = service_unit(spec, layout, graph)
    return units
