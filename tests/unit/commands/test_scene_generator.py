"""The scenario generator: draws within its design space, regenerable from its numbers."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from services.commands.cell_room import generator_cell
from services.commands.scene_checks import Reason
from services.commands.scene_draw import (
    PA12,
    PAPER_LENGTH_M,
    PAPER_MASS_KG,
    SOFT,
    Ranges,
    arc_end_angle_rad,
    draw_clips,
    fit_board,
    hose_cable,
    stand_in_route,
)
from services.commands.scene_generator import Cell, check, draw, generate, scene_counts
from shared.cell_config import load_cell
from shared.scene import board_to_world

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def cell() -> Cell:
    return generator_cell(load_cell(REPO / "deploy" / "cells" / "sim.yaml"))


@pytest.mark.parametrize("slack", [0.001, 0.01, 0.05, 0.15])
def test_the_arc_end_angle_solves_phi_over_sin_phi(slack: float) -> None:
    phi = arc_end_angle_rad(slack)
    assert phi / math.sin(phi) == pytest.approx(1.0 + slack, rel=1e-12)
    if slack <= 0.01:  # φ/sin φ ≈ 1 + φ²/6 for a flat arc
        assert phi == pytest.approx(math.sqrt(6.0 * slack), rel=0.01)


def test_the_counts_cycle_through_their_ranges() -> None:
    counts = [scene_counts(k, Ranges()) for k in range(16)]
    assert sorted(counts) == [(c, o) for c in range(3, 7) for o in range(4)]
    assert scene_counts(16, Ranges()) == scene_counts(0, Ranges())


def test_spans_stay_in_the_design_space() -> None:
    r = Ranges()
    for attempt in range(40):
        rng = np.random.default_rng([5, 0, attempt])
        clips = draw_clips(rng, 6, r)
        assert clips[0].position_m[:2] == (0.0, 0.0)
        assert clips[0].heading_rad == 0.0
        for a, b in itertools.pairwise(clips):
            chord = np.subtract(b.position_m, a.position_m)
            length = float(np.linalg.norm(chord))
            assert a.arc_to_next_m is not None
            slack = a.arc_to_next_m / length - 1.0
            assert r.slack[0] <= slack <= r.slack[1] + 1e-3
            assert r.chord_m[0] - 2e-4 <= length <= r.chord_m[1] + 2e-4
            turn = abs(math.remainder(b.heading_rad - a.heading_rad, 2 * math.pi))
            assert turn <= r.max_turn_rad + 1e-3
            # Both clip axes meet the chord within the arc's end angle for that slack.
            limit = arc_end_angle_rad(slack) + 1e-3
            for clip in (a, b):
                cos = float(np.dot(clip.axis, chord)) / length
                assert math.acos(min(cos, 1.0)) <= limit
        heights = [c.position_m[2] for c in clips]
        assert min(heights) >= r.clip_height_m[0]
        assert max(heights) <= r.clip_height_m[1]


def test_the_hose_keeps_the_papers_mass_per_metre() -> None:
    r = Ranges()
    clips = draw_clips(np.random.default_rng(1), 4, r)
    soft, pa12 = hose_cable(SOFT, clips, r), hose_cable(PA12, clips, r)
    spans = sum(c.arc_to_next_m or 0.0 for c in clips)
    assert soft.length_m == pytest.approx(spans + 2 * r.end_stretch_m, abs=1e-4)
    assert soft.mass_kg / soft.length_m == pytest.approx(PAPER_MASS_KG / PAPER_LENGTH_M, rel=1e-3)
    assert (soft.youngs_modulus_pa, pa12.youngs_modulus_pa) == (1.0e8, 1.0e9)
    assert soft.model_copy(update={"youngs_modulus_pa": 1.0e9}) == pa12


def test_the_stand_in_route_passes_through_the_clips_along_their_axes() -> None:
    clips = draw_clips(np.random.default_rng(2), 3, Ranges())
    route = stand_in_route(clips, per_span=4096)
    assert np.array_equal(route[0], clips[0].position_m)
    assert np.allclose(route[4096], clips[1].position_m, atol=1e-15)
    start = (route[1] - route[0]) / np.linalg.norm(route[1] - route[0])
    assert np.allclose(start, clips[0].axis, atol=1e-3)


def test_the_board_is_centred_in_the_box_along_its_longer_side(cell: Cell) -> None:
    candidate = draw(3, 2, 0, Ranges(), cell)
    assert fit_board(candidate.board.clips, cell.box, cell.board_z_m) == candidate.pose
    world = board_to_world(candidate.board.model_copy(update={"obstacles": ()}), candidate.pose)
    xy = np.array([c.position_m[:2] for c in world.clips])
    middle = 0.5 * (xy.min(axis=0) + xy.max(axis=0))
    centre = 0.5 * (np.array(cell.box.min_m[:2]) + np.array(cell.box.max_m[:2]))
    assert np.allclose(middle, centre, atol=2e-4)
    extent = xy.max(axis=0) - xy.min(axis=0)
    assert extent[1] > extent[0]  # the sim box is longer in y (0.7 m) than in x (0.5 m)


def test_a_candidate_is_drawn_again_exactly_from_its_numbers(cell: Cell) -> None:
    first = draw(11, 5, 3, Ranges(), cell)
    again = draw(11, 5, 3, Ranges(), cell)
    assert again == first
    assert draw(11, 5, 4, Ranges(), cell).board != first.board
    assert (len(first.board.clips), len(first.board.obstacles)) == scene_counts(5, Ranges())


def test_at_least_a_third_of_the_obstacles_are_taller_than_the_palm(cell: Cell) -> None:
    for attempt in range(20):
        candidate = draw(4, 15, attempt, Ranges(), cell)  # 3 obstacles
        route = stand_in_route(candidate.board.clips)
        tall = 0
        for o in candidate.board.obstacles:
            nearest = np.argmin(np.linalg.norm(route[:, :2] - np.array(o.top_m[:2]), axis=1))
            tall += o.top_m[2] + o.radius_m > route[nearest, 2] + cell.palm_bottom_m
        assert tall >= 1


def test_generate_counts_every_rejection_and_accepts_only_feasible_boards(cell: Cell) -> None:
    generation = generate(9, 3, Ranges(), cell)
    assert [c.index for c in generation.scenes] == [0, 1, 2]
    assert generation.attempts == 3 + sum(generation.rejected.values())
    assert sum(c.attempt for c in generation.scenes) == sum(generation.rejected.values())
    assert set(generation.rejected) <= set(Reason)
    for candidate in generation.scenes:
        assert check(candidate, Ranges(), cell) is None
        for attempt in range(candidate.attempt):
            rejected = draw(9, candidate.index, attempt, Ranges(), cell)
            assert check(rejected, Ranges(), cell) is not None
