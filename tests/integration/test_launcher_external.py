"""The launcher joined to a router it does not run, its children under a command prefix."""

from __future__ import annotations

import asyncio

import pytest

from services.commands.packaged import default_graph
from shared import keys
from shared.bus import ZenohBus
from shared.deployment.launcher import running_cell
from shared.messages import Empty, Health
from shared.zenoh_config import client_config

pytestmark = [pytest.mark.integration, pytest.mark.slow]

CELL = "external"


@pytest.mark.timeout(60)
async def test_children_under_a_prefix_join_the_external_router(router_endpoint: str) -> None:
    # `env` execs the service as it is: the prefix is in argv, the notify socket is a file.
    async with running_cell(
        (default_graph().service("shape_estimator"),),
        cell=CELL,
        external_router=router_endpoint,
        command_prefix=("env",),
        up_timeout_s=30,
    ) as launcher:
        assert launcher.endpoint == router_endpoint
        async with await ZenohBus.open(client_config([router_endpoint])) as bus:
            presence = bus.watch_alive(keys.alive_all(CELL))
            await asyncio.wait_for(presence.wait_for({keys.alive(CELL, keys.SHAPE_ESTIMATOR)}), 10)
            key = keys.health(keys.SHAPE_ESTIMATOR).key(CELL)
            health = await bus.request(key, Empty(), Health, timeout_s=5)
            assert health.service == keys.SHAPE_ESTIMATOR
