"""The suite's routes as Ray tasks: one task per route, one CPU each.

Every node must have cableroute installed from the same lock (the `ray` extra); a task
brings a whole simulated cell up on its own node, on a free port and its own key prefix.
`address` "local" starts a Ray instance here with `num_cpus` CPUs.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shared.errors import CableRouteError

if TYPE_CHECKING:
    from services.commands.suite import Job, Outcome


class RayUnavailableError(CableRouteError):
    """The Ray instance or cluster could not be started or reached."""


def _route(job: Job, out: str, timeout_s: float) -> Outcome:
    from services.commands.suite import route_job

    return asyncio.run(route_job(job, Path(out), timeout_s))


def run_on_ray(
    jobs: Sequence[Job],
    address: str,
    out: Path,
    timeout_s: float,
    done: Callable[[Outcome], None],
    num_cpus: int = 1,
) -> list[Outcome]:
    """Every job on the cluster; results in job order, `done` called as each ends."""
    import ray

    try:
        if address == "local":
            ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, log_to_driver=False)
    except Exception as exc:  # noqa: BLE001 (Ray raises bare Exceptions when a raylet dies)
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise RayUnavailableError(f"Ray did not start at {address!r}: {first}") from None
    try:
        task: Any = ray.remote(num_cpus=1)(_route)
        pending = {task.remote(job, str(out), timeout_s): k for k, job in enumerate(jobs)}
        results: dict[int, Outcome] = {}
        waiting = list(pending)
        while waiting:
            ready, waiting = ray.wait(waiting, num_returns=1)
            for ref in ready:
                outcome: Outcome = ray.get(ref)
                results[pending[ref]] = outcome
                done(outcome)
        return [results[k] for k in range(len(jobs))]
    finally:
        ray.shutdown()
