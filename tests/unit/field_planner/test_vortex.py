"""The vortex escape from a local minimum (`vortex.py`): the tangential component, going
round on O_T's side, off without a trap, and ending where there is no way out."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from services.field_planner import Obstruction, PlanOutcome, build_field, plan_step
from services.field_planner.clearance import gaps_m
from services.field_planner.planner import walk
from services.field_planner.vortex import groups, sense_of
from shared.gripper import GripperGeometry
from shared.params import FieldParams

from .scenes import IDENTITY, START, configuration_iii, quat_z, worst_gap_m

GRIPPER = GripperGeometry(finger_width_m=0.02)
HALF = GRIPPER.reach_m
J = np.array([[0.0, -1.0], [1.0, 0.0]])


@pytest.mark.parametrize("reshape", [False, True])
def test_the_vortex_adds_a_quarter_turn_of_each_turned_bump_gradient(reshape: bool) -> None:
    """∇R_h + s·J·∇R_h: the added part has ∇R_h's magnitude and is perpendicular to it."""
    pf = build_field(
        START, np.array([0.1, 0.0, 0.09]), configuration_iii(), FieldParams(reshape=reshape)
    )
    bumps = pf.bumps
    assert bool(np.any(bumps.stretch > 1.0)) is reshape  # elliptic rings turn the same way
    rng = np.random.default_rng(3)
    checked = 0
    for x, y in rng.uniform([-0.02, -0.1], [0.12, 0.1], (400, 2)):
        for sense in (1.0, -1.0):
            plain = np.array(bumps.gradient_at(x, y))
            turned = np.array(bumps.gradient_at(x, y, None, {0: sense}))
            own = np.array(bumps.gradient_at(x, y, [0]))
            added = turned - plain
            np.testing.assert_allclose(added, sense * J @ own, atol=1e-12)
            assert np.linalg.norm(added) == pytest.approx(np.linalg.norm(own), abs=1e-12)
            assert abs(float(added @ own)) <= 1e-12 * max(1.0, float(own @ own))
            checked += int(np.linalg.norm(own) > 0.0)
    assert checked > 100  # most points lie in the first bump's region


def test_the_sense_turns_towards_o_t_and_counter_clockwise_on_a_tie() -> None:
    # p west of the solid, O_T north-east beyond it: clockwise (s = −1) goes round the north.
    u = np.array([-0.03, 0.0])
    assert sense_of(u, np.array([0.06, 0.01])) == -1.0
    assert sense_of(u, np.array([0.06, -0.01])) == 1.0
    assert sense_of(u, np.array([0.06, 0.0])) == 1.0
    # s·J·u leans towards O_T
    for d in (np.array([0.06, 0.01]), np.array([0.06, -0.01])):
        assert float((sense_of(u, d) * J @ u) @ d) > 0.0


def test_solids_closer_than_a_step_turn_together() -> None:
    far = [Obstruction(np.array([0.05, y, 0.12]), 0.01) for y in (-0.047, 0.047)]
    wall = [Obstruction(np.array([0.05, y, 0.12]), 0.01) for y in (-0.02, 0.0, 0.02, 0.3)]
    apart = build_field(START, np.array([0.1, 0.0, 0.09]), far, FieldParams(), GRIPPER.stack())
    joined = build_field(START, np.array([0.1, 0.0, 0.09]), wall, FieldParams(), GRIPPER.stack())
    gap = 0.094 - 2.0 * float(apart.bumps.cores_m[0])
    assert gap > 0.004  # a way between the pair's grown cores, wider than a step
    assert len(set(groups(apart.bumps, 0.004).tolist())) == 2
    labels = groups(joined.bumps, 0.004).tolist()
    assert labels[0] == labels[1] == labels[2] != labels[3]


def test_a_solid_straight_ahead_is_gone_round() -> None:
    """Symmetric: the plain planner stops on the axis; the escape goes round (a tie: O_T
    lies straight behind the solid, counter-clockwise seen from above, by −y)."""
    ob = [Obstruction(np.array([0.05, 0.0, 0.12]), 0.015)]
    plain = plan_step(START, IDENTITY, 0.1, None, ob, FieldParams(), GRIPPER)
    assert plain.outcome is PlanOutcome.NO_PROGRESS
    assert plain.escape_steps == 0
    assert np.all(plain.steps_m[:, 1] == 0.0)
    out = plan_step(START, IDENTITY, 0.1, None, ob, FieldParams(), GRIPPER, escape=True)
    assert out.outcome is PlanOutcome.REACHED
    np.testing.assert_allclose(out.path_m[-1], out.target_m, atol=1e-9)
    assert 0 < out.escape_steps < out.n_steps <= FieldParams().max_steps
    core = float(out.field.bumps.cores_m[0])
    assert out.steps_m[:, 1].max() <= 0.0
    assert out.steps_m[:, 1].min() < -core  # round the grown core, not through it
    assert out.clearance_m >= 0.0
    assert worst_gap_m(out.path_m, ob, HALF) >= 0.0
    assert worst_gap_m(out.goal_positions_m, ob, HALF) >= 0.0


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_a_wall_is_gone_round_on_o_t_s_side(side: float) -> None:
    """Three solids whose grown cores overlap, across the way; O_T beyond, 1 cm to one side:
    the plain planner stops in front of the wall, the escape goes round its end on that side."""
    wall = [Obstruction(np.array([0.05, y, 0.12]), 0.01) for y in (-0.02, 0.0, 0.02)]
    heading, lookahead = math.atan2(side * 0.01, 0.1), math.hypot(0.1, 0.01)
    args = (START, quat_z(heading), lookahead, None, wall, FieldParams(), GRIPPER)
    plain = plan_step(*args)
    assert plain.outcome is PlanOutcome.NO_PROGRESS
    out = plan_step(*args, escape=True)
    assert out.outcome is PlanOutcome.REACHED
    assert out.escape_steps > 0
    across = side * out.steps_m[:, 1]
    assert across.min() >= 0.0  # never on the far side
    assert across.max() > 0.02 + float(out.field.bumps.cores_m[2])  # past the wall's end
    assert out.clearance_m >= 0.0
    assert worst_gap_m(out.path_m, wall, HALF) >= 0.0


def test_configuration_iii_without_reshaping_goes_between_the_pair() -> None:
    """Paper Configuration III: both solids trap the TCP, each turns towards O_T's side, the
    tangents add up along the way between them (which the round regions closed)."""
    obs = configuration_iii()
    for unshaped in (FieldParams(reshape=False), FieldParams(gamma_min_m=0.10)):
        assert plan_step(START, IDENTITY, 0.10, None, obs, unshaped, GRIPPER).outcome is (
            PlanOutcome.NO_PROGRESS
        )
        out = plan_step(START, IDENTITY, 0.10, None, obs, unshaped, GRIPPER, escape=True)
        assert out.outcome is PlanOutcome.REACHED
        assert out.escape_steps > 0
        np.testing.assert_allclose(out.steps_m[:, 1], 0.0, atol=1e-12)  # on the symmetry line
        assert out.clearance_m >= 0.0
        assert worst_gap_m(out.path_m, obs, HALF) >= 0.0


def _scene(seed: int) -> tuple[float, float, list[Obstruction]]:
    """Random obstacles (as in test_field_planner), kept r + the fingers' reach + 5 mm from
    p_E and O_T."""
    rng = np.random.default_rng(1000 + seed)
    heading = float(rng.uniform(-math.pi, math.pi))
    lookahead = float(rng.uniform(0.08, 0.2))
    target = START[:2] + lookahead * np.array([math.cos(heading), math.sin(heading)])
    obs: list[Obstruction] = []
    while len(obs) < 4:
        centre = START[:2] + rng.uniform(-0.12, 0.12, 2)
        radius = float(rng.uniform(0.005, 0.02))
        if min(float(np.linalg.norm(centre - e)) for e in (START[:2], target)) < (
            radius + HALF + 0.005
        ):
            continue
        obs.append(Obstruction(np.array([*centre, rng.uniform(0.09, 0.15)]), radius))
    return heading, lookahead, obs


def test_escape_changes_nothing_where_the_planner_makes_progress() -> None:
    params = FieldParams(gamma_min_m=0.05)
    reached = 0
    for seed in range(40):
        heading, lookahead, obs = _scene(seed)
        args = (START, quat_z(heading), lookahead, None, obs, params, GRIPPER)
        plain, out = plan_step(*args), plan_step(*args, escape=True)
        if plain.outcome is not PlanOutcome.REACHED:
            continue
        reached += 1
        assert out.outcome is PlanOutcome.REACHED
        assert out.escape_steps == 0
        np.testing.assert_array_equal(out.steps_m, plain.steps_m)
        np.testing.assert_array_equal(out.path_m, plain.path_m)
        np.testing.assert_array_equal(out.goal_orientations_wxyz, plain.goal_orientations_wxyz)
    assert reached >= 30


def test_o_t_inside_a_solid_ends_within_the_budget() -> None:
    """No way in (the walk alone: plan_step would move O_T out of the core first)."""
    ob = [Obstruction(np.array([0.1, 0.0, 0.12]), 0.01)]
    for goal in ([0.1, 0.0, 0.09], [0.105, 0.003, 0.09]):
        pf = build_field(START, np.array(goal), ob, FieldParams(), GRIPPER.stack())
        assert np.linalg.norm(pf.target_m[:2] - ob[0].top_m[:2]) < pf.bumps.cores_m[0]
        for max_steps in (30, 400):
            out = walk(pf, pf.target_m[:2], 0.004, 0.004, max_steps, 25, escape=True)
            assert out.outcome is not PlanOutcome.REACHED
            assert len(out.points_xy_m) <= max_steps + 1
            assert out.escape_steps <= max_steps
        assert out.outcome is PlanOutcome.NO_PROGRESS
        assert out.escape_steps > 0  # tried, with the budget to spare


def test_a_corral_round_o_t_ends_with_the_plan_without_escape() -> None:
    """Eight solids whose grown cores overlap on a 4 cm circle round O_T: the vortex turns
    the TCP round them and gives up; the result is the plain planner's."""
    ring = [
        Obstruction(np.array([0.1 + 0.04 * math.cos(a), 0.04 * math.sin(a), 0.12]), 0.01)
        for a in np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False)
    ]
    plain = plan_step(START, IDENTITY, 0.1, None, ring, FieldParams(), GRIPPER)
    out = plan_step(START, IDENTITY, 0.1, None, ring, FieldParams(), GRIPPER, escape=True)
    assert plain.outcome is out.outcome is PlanOutcome.NO_PROGRESS
    assert out.escape_steps > 0
    np.testing.assert_array_equal(out.steps_m, plain.steps_m)
    np.testing.assert_array_equal(out.path_m, plain.path_m)
    assert out.clearance_m == plain.clearance_m


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    derandomize=True,
)
@given(
    seed=st.integers(0, 2**32 - 1),
    n_obstacles=st.integers(1, 6),
    heading=st.floats(-math.pi, math.pi),
    dz=st.floats(-0.04, 0.04),
    lookahead=st.floats(0.04, 0.15),
    reshape=st.booleans(),
    max_steps=st.integers(20, 400),
)
def test_an_escape_always_ends_and_keeps_every_body_clear(
    seed: int,
    n_obstacles: int,
    heading: float,
    dz: float,
    lookahead: float,
    reshape: bool,
    max_steps: int,
) -> None:
    rng = np.random.default_rng(seed)
    c, s = math.cos(heading), math.sin(heading)
    obs = []
    for _ in range(n_obstacles):  # in the way: from 2 cm ahead to O_T, up to 5 cm aside
        u, v = rng.uniform(0.02, lookahead), rng.uniform(-0.05, 0.05)
        top = [START[0] + c * u - s * v, START[1] + s * u + c * v, rng.uniform(0.05, 0.16)]
        obs.append(Obstruction(np.array(top), float(rng.uniform(0.005, 0.03))))
    start = START + np.array([0.0, 0.0, dz])
    params = FieldParams(reshape=reshape, max_steps=max_steps, gamma_min_m=0.05)
    args = (start, quat_z(heading), lookahead, None, obs, params, GRIPPER)
    plain, out = plan_step(*args), plan_step(*args, escape=True)
    assert 0 <= out.n_steps <= max_steps
    assert out.escape_steps <= max_steps
    if out.outcome is PlanOutcome.REACHED and out.escape_steps:
        assert np.linalg.norm(out.steps_m[-1, :2] - out.target_m[:2]) <= params.tolerance_m
        bodies = GRIPPER.stack()  # upright: no S_F and a level TCP lean nowhere
        along = gaps_m(out.path_m, obs, bodies).min(axis=0)
        at_start = gaps_m(start, obs, bodies)[0]
        assert np.all(along >= np.minimum(0.0, at_start) - 1e-12)
    else:
        assert out.outcome is plain.outcome
        np.testing.assert_array_equal(out.steps_m, plain.steps_m)
        np.testing.assert_array_equal(out.path_m, plain.path_m)
