"""Three routes back to back in one simulated cell: each ends definitely, none collides,
and no service grows by a gross step from route 2 to route 3 (soak_check.step_failed)."""

from __future__ import annotations

from pathlib import Path

import pytest

from services.commands.packaged import default_graph
from services.commands.soak_check import is_checked, step_failed
from services.commands.soak_run import ROUTER, same_world_scenes, soak_cell
from shared.cell_config import load_cell
from shared.scene import load_scene

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.timeout(300)
async def test_three_routes_in_one_cell_end_definitely_and_do_not_leak(tmp_path: Path) -> None:
    """Three routes in under five minutes (the timeout). A slope over three routes says
    nothing at 5 %/h, so the growth check here is the short-run one: RSS, descriptors and
    sessions after route 3 at most 10 % above route 2's (a leak doubling a service in
    about ten routes); route 1 is left out (caches and pools fill then). Threads must be
    sampled, not steady: a pool thread or two is 10 % of a service's."""
    graph = default_graph()
    scene = load_scene(
        REPO / "deploy" / "scenarios" / "default.yaml", load_cell(graph.cell_file).board
    )
    scenes = same_world_scenes(scene, REPO / "deploy" / "suites" / "public", graph.cell_file)
    soak = await soak_cell(
        scene, scenes, routes=3, duration_s=None, timeout_s=90.0, out=tmp_path, progress=False
    )
    assert len(soak.routes) == 3
    for route in soak.routes:
        assert route.outcome in ("routed", "aborted"), route.cause
        assert (route.outcome == "aborted") == (route.cause is not None)
        assert route.collisions == 0
    assert sum(soak.restarts.values()) == 0
    for service in (*graph.names, ROUTER):
        for quantity in ("rss_kb", "fds", "threads"):
            assert len(soak.series[f"{service}.{quantity}"]) == 3, f"{service}.{quantity}"
    assert len(soak.series[f"{ROUTER}.sessions"]) == 3
    checked = [name for name in soak.series if is_checked(name, short=True)]
    assert len(checked) == 2 * (len(graph.names) + 1) + 1  # RSS, fds; and sessions
    for name in checked:
        values = [v for _, v in soak.series[name]]
        assert not step_failed(values), f"{name} grew from {values[1]} to {values[2]}"
    assert soak.series["recorder.file_bytes"][-1][1] > soak.series["recorder.file_bytes"][0][1]
