"""Zenoh session configurations: clients of a cell's router, and the router itself.

Services always run as clients of a router (peers would link directly, past the router's
access control). Multicast scouting is off: endpoints are given explicitly.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from pathlib import Path

import zenoh

from shared.errors import ConfigError

_RUST_LOCATION = re.compile(r"\s+at \S+\.rs:\d+\.?\s*$")


def zenoh_reason(exc: zenoh.ZError) -> str:
    """A Zenoh error's message without the Rust source location it ends with."""
    return _RUST_LOCATION.sub("", str(exc)).strip()


def _config(base_file: Path | None) -> zenoh.Config:
    if base_file is None:
        return zenoh.Config()
    try:
        return zenoh.Config.from_file(str(base_file))
    except (OSError, zenoh.ZError) as exc:
        raise ConfigError(f"{base_file}: cannot load Zenoh configuration: {exc}") from None


def _insert(conf: zenoh.Config, key: str, value: object) -> None:
    conf.insert_json5(key, json.dumps(value))


def client_config(
    connect: Sequence[str],
    *,
    base_file: Path | None = None,
    user: str | None = None,
    password: str | None = None,
    connect_timeout_ms: int = 2000,
) -> zenoh.Config:
    """A client session that connects to the router(s) at `connect` and listens nowhere."""
    if not connect:
        raise ConfigError("zenoh_connect: at least one router endpoint is needed")
    conf = _config(base_file)
    _insert(conf, "mode", "client")
    _insert(conf, "connect/endpoints", list(connect))
    _insert(conf, "listen/endpoints", [])
    _insert(conf, "scouting/multicast/enabled", False)
    _insert(conf, "scouting/gossip/enabled", False)
    _insert(conf, "connect/timeout_ms", connect_timeout_ms)
    # Reconnect fast after a router restart (the default backs off to seconds).
    _insert(
        conf,
        "connect/retry",
        {"period_init_ms": 100, "period_max_ms": 500, "period_increase_factor": 1.5},
    )
    _insert(conf, "transport/link/tx/lease", 1000)
    if user is not None:
        if password is None:
            raise ConfigError("zenoh user given without a password")
        _insert(conf, "transport/auth/usrpwd", {"user": user, "password": password})
    return conf


def router_config(listen: Sequence[str], *, base_file: Path | None = None) -> zenoh.Config:
    """A router session listening on `listen` (e.g. tcp/127.0.0.1:7447) only."""
    if not listen:
        raise ConfigError("router listen: at least one endpoint is needed")
    conf = _config(base_file)
    _insert(conf, "mode", "router")
    _insert(conf, "listen/endpoints", list(listen))
    _insert(conf, "connect/endpoints", [])
    _insert(conf, "scouting/multicast/enabled", False)
    _insert(conf, "scouting/gossip/enabled", False)
    _insert(conf, "transport/link/tx/lease", 1000)
    return conf
