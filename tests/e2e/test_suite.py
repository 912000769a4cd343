"""`cableroute suite` as a user runs it: a folder of scenes, whole routes, the tables."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]


def _suite(tmp_path: Path, *runner: str) -> tuple[subprocess.CompletedProcess[str], Path]:
    """`cableroute suite` over two shipped scenes, one route each, with `runner`'s flags."""
    suite = tmp_path / "suite"
    suite.mkdir()
    shutil.copy(REPO / "deploy" / "scenarios" / "default.yaml", suite / "a-default.yaml")
    shutil.copy(REPO / "deploy" / "scenarios" / "config-1.yaml", suite / "b-config-1.yaml")
    out = tmp_path / "out"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "services.cli",
            "suite",
            str(suite),
            *runner,
            "--out",
            str(out),
            "--timeout-s",
            "400",
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=880,
        check=False,
    )
    return run, out


def _check_tables(out: Path) -> None:
    report = json.loads((out / "suite.json").read_text())
    assert [r["scene"] for r in report["routes"]] == ["a-default", "b-config-1"]
    assert report["summary"]["all"]["routes"] == 2
    for r in report["routes"]:
        assert r["outcome"] in ("routed", "aborted"), r
    assert (out / "suite.md").read_text().count("| a-default |") == 1
    assert len((out / "suite.csv").read_text().splitlines()) == 3
    assert (out / "contact-sheet.png").stat().st_size > 0
    assert sorted(p.name for p in (out / "routes").glob("*.png")) == [
        "a-default-1.png",
        "b-config-1-1.png",
    ]
    assert list((out / "recordings").glob("*.mcap"))


@pytest.mark.timeout(900)
def test_two_scenes_one_cell_at_a_time(tmp_path: Path) -> None:
    """Two scenes routed by the local runner, one cell at a time: the command exits 0 and
    writes one row per route, with the pictures and the contact sheet."""
    run, out = _suite(tmp_path, "--workers", "1")
    assert run.returncode == 0, run.stderr[-2000:]
    assert "Traceback" not in run.stderr
    _check_tables(out)


@pytest.mark.timeout(900)
def test_two_scenes_as_ray_tasks_or_a_clear_line_when_ray_cannot_start(tmp_path: Path) -> None:
    """The same on a local one-CPU Ray instance. Ray's raylet gives up when its agents take
    over 15 s to start (ray-project/ray#65983, a loaded machine): then the suite must end
    with exit 3 and one line saying Ray did not start, never a traceback."""
    run, out = _suite(tmp_path, "--ray", "local", "--workers", "1")
    assert "Traceback" not in run.stderr
    if run.returncode == 3 and "Ray did not start" in run.stderr:
        assert run.stderr.strip().splitlines()[-1].startswith("cableroute suite: Ray did not")
        return
    assert run.returncode == 0, run.stderr[-2000:]
    _check_tables(out)
