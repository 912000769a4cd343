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


@pytest.mark.timeout(900)
def test_two_scenes_on_a_local_ray_instance_with_one_worker(tmp_path: Path) -> None:
    """Two scenes, one route each, fanned out as Ray tasks on a local one-CPU instance: the
    command exits 0 and writes one row per route, with the pictures and the contact sheet."""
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
            "--ray",
            "local",
            "--workers",
            "1",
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
    assert run.returncode == 0, run.stderr[-2000:]
    assert "Traceback" not in run.stderr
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
