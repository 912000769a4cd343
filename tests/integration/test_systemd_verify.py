"""`systemd-analyze verify` on the generated units: any output on stderr is a failure.

systemd-analyze exits 1 for a missing binary or unit but only warns (exit 0) on a bad
value, so the test fails on any stderr line. The units are rendered into a temporary
directory with ExecStart pointing at this venv's interpreter (verify needs it to exist).
On Linux a missing systemd-analyze fails the test with the line that installs it; only
where systemd cannot exist (not Linux) is it skipped.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path, PurePosixPath

import pytest

from services.commands.packaged import default_graph
from shared.deployment.systemd_units import InstallLayout, render_units

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

INSTALL_HINT = "apt-get install -y --no-install-recommends systemd"


def _systemd_analyze() -> str:
    if not sys.platform.startswith("linux"):
        pytest.skip(f"systemd exists only on Linux, not on {sys.platform}")
    path = shutil.which("systemd-analyze")
    if path is None:
        pytest.fail(f"systemd-analyze is missing: install it with `{INSTALL_HINT}`")
    return path


def _verify(directory: Path) -> subprocess.CompletedProcess[str]:
    files = sorted(str(p) for p in directory.iterdir())
    return subprocess.run(
        [_systemd_analyze(), "verify", "--man=no", *files],
        capture_output=True,
        text=True,
        check=False,
        cwd=directory,
        timeout=30,
    )


def _render(directory: Path, layout: InstallLayout) -> None:
    directory.mkdir()
    for name, text in render_units(layout, default_graph()).items():
        (directory / name).write_text(text, encoding="utf-8")


def _this_venv() -> PurePosixPath:
    venv = PurePosixPath(sys.prefix)
    assert Path(venv / "bin" / "python").exists(), f"no interpreter at {venv}/bin/python"
    return venv


@pytest.mark.parametrize(
    ("user", "tls"),
    [(None, False), ("cableroute", False), (None, True)],
    ids=["dynamic-user", "shared-user", "tls"],
)
def test_generated_units_verify_without_a_warning(
    tmp_path: Path, user: str | None, tls: bool
) -> None:
    layout = InstallLayout(venv=_this_venv(), user=user, cell="verify", tls=tls)
    _render(tmp_path / "units", layout)
    done = _verify(tmp_path / "units")
    assert done.stderr == "", done.stderr
    assert done.returncode == 0, done.stdout


@pytest.mark.parametrize(
    ("good", "bad"),
    [
        ("WatchdogSec=5s", "WatchdogSec=five"),
        ("ProtectSystem=strict", "ProtectSystem=sometimes"),
    ],
)
def test_a_bad_value_is_caught(tmp_path: Path, good: str, bad: str) -> None:
    directory = tmp_path / "units"
    _render(directory, InstallLayout(venv=_this_venv()))
    router = directory / "cableroute-router.service"
    text = router.read_text(encoding="utf-8")
    assert good in text
    router.write_text(text.replace(good, bad, 1), encoding="utf-8")
    done = _verify(directory)
    assert bad.split("=")[1] in done.stderr


def test_a_missing_interpreter_is_caught(tmp_path: Path) -> None:
    _render(tmp_path / "units", InstallLayout(venv=PurePosixPath(tmp_path / "no-venv")))
    done = _verify(tmp_path / "units")
    assert done.returncode != 0
    assert "no-venv" in done.stderr
