"""The public suite (deploy/suites/public): what it holds, and its boards regenerated from
their seeds to the committed text exactly (the suite itself is never regenerated)."""

from __future__ import annotations

from pathlib import Path

import pytest

from services.commands.cell_room import generator_cell
from services.commands.scene_draw import Ranges
from services.commands.scene_generator import GENERATOR, draw
from services.commands.scenes import scene_file_text
from shared.cell_config import load_cell
from shared.scene import load_scene, read_scene_file

REPO = Path(__file__).resolve().parents[3]
SUITE = REPO / "deploy" / "suites" / "public"
SCENARIOS = ("default", "config-1", "config-2", "config-3")


def _generated() -> list[Path]:
    return sorted(SUITE.glob("gen-*.yaml"))


def test_the_suite_holds_30_boards_with_both_hoses_and_the_four_scenarios() -> None:
    files = _generated()
    boards = {p.stem.rsplit("-", 1)[0] for p in files}
    assert len(boards) >= 30
    assert sorted(p.name for p in files) == sorted(
        f"{b}-{h}.yaml" for b in boards for h in ("soft", "pa12")
    )
    for name in SCENARIOS:
        assert load_scene(SUITE / f"{name}.yaml").name == name
    assert sorted(p.name for p in SUITE.glob("*.yaml")) == sorted(
        [p.name for p in files] + [f"{n}.yaml" for n in SCENARIOS]
    )


def test_every_generated_file_names_its_seed_and_loads_in_the_cell() -> None:
    sim = load_cell(REPO / "deploy" / "cells" / "sim.yaml")
    for path in _generated():
        written = read_scene_file(path)
        g = written.generated
        assert g is not None
        assert g.generator == GENERATOR
        assert path.stem == f"gen-{g.seed}-{g.scene:03d}-{g.hose}" == written.scene.name
        assert written.board is not None
        assert written.board != "cell"
        load_scene(path, sim.board)


@pytest.mark.parametrize(
    "name",
    ["gen-18-000-soft", "gen-18-007-pa12", "gen-18-014-soft", "gen-18-027-pa12", "gen-18-029-pa12"],
)
def test_a_board_is_regenerated_exactly_from_its_seed(name: str) -> None:
    path = SUITE / f"{name}.yaml"
    g = read_scene_file(path).generated
    assert g is not None
    cell = generator_cell(load_cell(REPO / "deploy" / "cells" / "sim.yaml"))
    candidate = draw(g.seed, g.scene, g.attempt, Ranges(), cell)
    assert scene_file_text(candidate, g.hose) == path.read_text(encoding="utf-8")
