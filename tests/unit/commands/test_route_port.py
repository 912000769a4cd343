"""A cell whose router found its port taken is brought up again on a new one."""

from __future__ import annotations

import asyncio

from services.commands.route import _port_taken


def _ended_with(exc: BaseException | None) -> asyncio.Task[int]:
    async def run() -> int:
        if exc is not None:
            raise exc
        return 0

    async def finished() -> asyncio.Task[int]:
        task = asyncio.create_task(run())
        await asyncio.wait({task})
        return task

    return asyncio.run(finished())


def test_only_a_port_in_use_is_retried() -> None:
    assert _port_taken(_ended_with(OSError("Address already in use (os error 98)")))
    assert not _port_taken(_ended_with(OSError("No such file or directory")))
    assert not _port_taken(_ended_with(None))
