"""A clock that moves only when the test moves it (implements `shared.clock.Clock`)."""

from __future__ import annotations

import asyncio
import heapq
import itertools

START_S = 1000.0  # monotonic seconds at the start: far from 0, as on a running machine


class FakeClock:
    """Monotonic time in s set by the test; `sleep_until` wakes once `advance` passes it."""

    def __init__(self, start_s: float = START_S, start_time_ns: int = 1_700_000_000 * 10**9):
        self._now_s = start_s
        self._start_s = start_s
        self._start_time_ns = start_time_ns
        self._sleepers: list[tuple[float, int, asyncio.Future[None]]] = []
        self._order = itertools.count()

    def monotonic(self) -> float:
        """The test's monotonic seconds."""
        return self._now_s

    def time_ns(self) -> int:
        """Wall-clock ns, moving with `monotonic()` from `start_time_ns`."""
        return self._start_time_ns + round((self._now_s - self._start_s) * 1e9)

    async def sleep_until(self, deadline: float) -> None:
        """Until `advance` reaches `deadline`; a past deadline still yields once, as the
        real clock's `asyncio.sleep(0)` does."""
        if deadline <= self._now_s:
            await asyncio.sleep(0)
            return
        woken: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        heapq.heappush(self._sleepers, (deadline, next(self._order), woken))
        await woken

    def advance(self, dt_s: float) -> None:
        """Move on by `dt_s` (see `advance_to`)."""
        if dt_s < 0:
            raise ValueError(f"a monotonic clock cannot go back, got dt_s={dt_s}")
        self.advance_to(self._now_s + dt_s)

    def advance_to(self, now_s: float) -> None:
        """Move to monotonic `now_s` exactly and wake, in deadline order, every sleeper now
        due (they run at the loop's next turns: `await settled()` lets them)."""
        if now_s < self._now_s:
            raise ValueError(f"a monotonic clock cannot go back, from {self._now_s} to {now_s}")
        self._now_s = now_s
        while self._sleepers and self._sleepers[0][0] <= self._now_s:
            _, _, woken = heapq.heappop(self._sleepers)
            if not woken.done():  # a cancelled sleeper's future is done already
                woken.set_result(None)


async def settled() -> None:
    """Run the loop until every other task waits on something not yet done.

    Callbacks scheduled with `call_soon` (bus deliveries) run in the turns this takes. A task
    blocked in a worker thread counts as waiting: join it with its own future.
    """
    me = asyncio.current_task()
    while True:
        await asyncio.sleep(0)
        if all(t is me or t.done() or _waiting(t) for t in asyncio.all_tasks()):
            return


def _waiting(task: asyncio.Task[object]) -> bool:
    # CPython keeps the future a task waits on in `_fut_waiter` (None while it is runnable).
    waiter = getattr(task, "_fut_waiter", None)
    return waiter is not None and not waiter.done()
