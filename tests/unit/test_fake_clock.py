"""The fake clock: sleepers wake exactly when the test moves time past their deadline."""

from __future__ import annotations

import asyncio

import pytest

from shared.clock import Clock
from shared.testing.fake_clock import FakeClock, settled


async def test_a_sleeper_wakes_once_the_clock_reaches_its_deadline() -> None:
    clock = FakeClock(start_s=10.0)
    woke: list[float] = []

    async def sleeper(deadline: float) -> None:
        await clock.sleep_until(deadline)
        woke.append(clock.monotonic())

    tasks = [asyncio.create_task(sleeper(d)) for d in (10.3, 10.1)]
    await settled()
    clock.advance(0.0999)
    await settled()
    assert woke == []
    clock.advance_to(10.1)
    await settled()
    assert woke == [10.1]
    clock.advance(1.0)
    await settled()
    assert woke == [10.1, 11.1]
    await asyncio.gather(*tasks)


async def test_a_periodic_loop_does_not_drift() -> None:
    clock: Clock = FakeClock(start_s=0.0)
    ticks: list[float] = []

    async def every_tenth() -> None:
        deadline = clock.monotonic()
        while True:
            ticks.append(deadline)
            deadline += 0.1
            await clock.sleep_until(deadline)

    task = asyncio.create_task(every_tenth())
    assert isinstance(clock, FakeClock)
    await settled()
    clock.advance(0.35)  # one jump over three deadlines: the loop catches up, no skips
    await settled()
    task.cancel()
    assert ticks == pytest.approx([0.0, 0.1, 0.2, 0.3])


async def test_wall_time_moves_with_monotonic_time() -> None:
    clock = FakeClock(start_s=5.0, start_time_ns=1_000)
    clock.advance(0.5)
    assert clock.time_ns() == 1_000 + 500_000_000


def test_time_cannot_go_back() -> None:
    with pytest.raises(ValueError, match="cannot go back"):
        FakeClock().advance(-0.1)


async def test_a_cancelled_sleeper_is_skipped() -> None:
    clock = FakeClock()
    sleeping = asyncio.create_task(clock.sleep_until(clock.monotonic() + 1))
    await settled()
    sleeping.cancel()
    await settled()
    clock.advance(2)
    await settled()
    assert sleeping.cancelled()
