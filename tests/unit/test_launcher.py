"""Launcher options that need no process: which router, where the notify sockets are."""

from __future__ import annotations

import pytest

from services.commands.packaged import default_graph
from shared.deployment.launcher import Launcher
from shared.zenoh_config import router_config

SPECS = (default_graph().service("shape_estimator"),)


def test_the_in_process_router_listens_on_the_port() -> None:
    launcher = Launcher(SPECS, cell="c", port=7447)
    assert launcher.endpoint == "tcp/127.0.0.1:7447"
    assert launcher.external_router is None


def test_an_external_router_is_where_the_children_connect() -> None:
    launcher = Launcher(SPECS, cell="c", external_router="tcp/10.0.0.1:7447")
    assert launcher.endpoint == "tcp/10.0.0.1:7447"
    assert launcher.port is None


@pytest.mark.parametrize("port", [None, 7447])
def test_exactly_one_of_port_and_external_router(port: int | None) -> None:
    external = None if port is None else "tcp/10.0.0.1:7447"
    with pytest.raises(ValueError, match="either a port"):
        Launcher(SPECS, cell="c", port=port, external_router=external)


def test_no_router_configuration_with_an_external_router() -> None:
    with pytest.raises(ValueError, match="router_conf"):
        Launcher(
            SPECS,
            cell="c",
            external_router="tcp/10.0.0.1:7447",
            router_conf=router_config(["tcp/127.0.0.1:7447"]),
        )
