"""`cableroute scenes generate`: files in the board's frame with their seed, never over."""

from __future__ import annotations

from pathlib import Path

import pytest

from services.cli import main
from shared.scene import load_scene, read_scene_file

REPO = Path(__file__).resolve().parents[3]


def _generate(out: Path, *extra: str) -> int:
    with pytest.raises(SystemExit) as info:
        main(["scenes", "generate", "--seed", "5", "--count", "2", "--out", str(out), *extra])
    return int(info.value.code or 0)


def test_generate_writes_each_board_with_both_hoses(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cell = str(REPO / "deploy" / "cells" / "sim.yaml")
    assert _generate(tmp_path, "--cell", cell) == 0
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == [f"gen-5-{k:03d}-{h}.yaml" for k in range(2) for h in ("pa12", "soft")]
    for path in tmp_path.iterdir():
        written = read_scene_file(path)
        assert written.generated is not None
        assert (written.generated.seed, written.scene.name) == (5, path.stem)
        assert written.board is not None
        assert written.board != "cell"
        assert written.scene.clips[0].position_m[:2] == (0.0, 0.0)
        assert load_scene(path).clips[0].position_m != written.scene.clips[0].position_m
    soft = read_scene_file(tmp_path / "gen-5-001-soft.yaml").scene
    pa12 = read_scene_file(tmp_path / "gen-5-001-pa12.yaml").scene
    assert soft.clips == pa12.clips
    assert soft.obstacles == pa12.obstacles
    assert (soft.cable.youngs_modulus_pa, pa12.cable.youngs_modulus_pa) == (1.0e8, 1.0e9)
    out = capsys.readouterr().out
    assert "2 boards accepted of" in out
    assert "| rejected because | candidates |" in out


def test_generate_never_writes_over_a_suite(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "gen-5-001-pa12.yaml").write_text("kept")
    assert _generate(tmp_path, "--cell", str(REPO / "deploy" / "cells" / "sim.yaml")) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("exists: a suite is never regenerated over (choose another --out)")
    assert (tmp_path / "gen-5-001-pa12.yaml").read_text() == "kept"


def test_generate_with_a_missing_cell_file_says_so_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert _generate(tmp_path / "out", "--cell", str(tmp_path / "none.yaml")) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err
    assert "cannot read cell file" in err
