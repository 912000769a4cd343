"""The gradient planner on constructed scenes: clearance, Configuration III, mirroring, ending."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from services.field_planner import Obstruction, PlanOutcome, build_field, plan_step
from shared.gripper import GripperGeometry
from shared.params import FieldParams

from .scenes import IDENTITY, START, configuration_iii, quat_z, worst_gap_m

GRIPPER = GripperGeometry(finger_width_m=0.02)
HALF = GRIPPER.reach_m


def test_configuration_iii_needs_reshaping() -> None:
    """Paper Configuration III: stuck without reshaping (or Γ_min = 2d_h), through with it."""
    obs = configuration_iii()
    for unshaped in (FieldParams(reshape=False), FieldParams(gamma_min_m=0.10)):
        stuck = plan_step(START, IDENTITY, 0.10, None, obs, unshaped, GRIPPER)
        assert stuck.outcome is PlanOutcome.NO_PROGRESS
        assert stuck.stuck_at_m is not None
        assert 0.0 < stuck.stuck_at_m[0] < 0.05  # in front of the obstacles
        assert abs(stuck.stuck_at_m[1]) < 1e-9

    # Across φ a reshaped region reaches Γ_2/2 = max(d_h²/|p_E − p_h|, Γ_min/2) from its
    # axis: 3.5 cm to 4.375 cm for the paper's Γ_min of 5 to 8.75 cm, inside the 4.7 cm
    # half gap, so the valley between the obstacles opens.
    for gamma_min in (0.05, 0.0625, 0.075, 0.0875):
        through = plan_step(
            START, IDENTITY, 0.10, None, obs, FieldParams(gamma_min_m=gamma_min), GRIPPER
        )
        assert through.outcome is PlanOutcome.REACHED, gamma_min
        np.testing.assert_allclose(through.path_m[-1], through.target_m, atol=1e-9)
        assert worst_gap_m(through.path_m, obs, HALF) >= 0.0
        assert through.clearance_m >= 0.0


@pytest.mark.parametrize("ascending", [False, True])
@pytest.mark.parametrize("offset", [0.0005, 0.005, 0.02, -0.012])
def test_path_keeps_clear_of_an_obstacle_in_the_way(ascending: bool, offset: float) -> None:
    ob = [Obstruction(np.array([0.05, offset, 0.12]), 0.015)]
    dz = 0.02 if ascending else -0.02
    # the TCP tilted down/up so that O_L is dz away in height
    pitch = -math.atan2(dz, 0.1)
    q = np.array([math.cos(pitch / 2), 0.0, math.sin(pitch / 2), 0.0])
    r = plan_step(START, q, math.hypot(0.1, dz), None, ob, FieldParams(), GRIPPER)
    assert r.ascending is ascending
    assert r.outcome is PlanOutcome.REACHED
    assert worst_gap_m(r.path_m, ob, HALF) >= 0.0
    assert worst_gap_m(r.goal_positions_m, ob, HALF) >= 0.0
    assert r.clearance_m >= 0.0  # every body, leaning with the 11° pitch
    # the TCP height goes from z_E to z_OT without leaving that band
    assert r.path_m[0, 2] == pytest.approx(START[2])
    assert r.path_m[-1, 2] == pytest.approx(r.target_m[2])
    lo, hi = sorted((START[2], r.target_m[2]))
    # (the falloff ring the path skirts lifts it by a fraction of a millimetre at most)
    assert np.all((r.path_m[:, 2] >= lo - 5e-4) & (r.path_m[:, 2] <= hi + 5e-4))


def test_ascending_field_mirrors_the_bumps_into_pits() -> None:
    obs = configuration_iii()
    params = FieldParams(reshape=False)
    up = build_field(START, np.array([0.1, 0.0, 0.13]), obs, params)
    down = build_field(START, np.array([0.1, 0.0, 0.07]), obs, params)
    assert up.ascending
    assert not down.ascending
    centre = obs[0].top_m
    solid_above_tcp = centre[2] + 0.01 - START[2]
    # bump / pit of the solid's height above z_E (down uses z_OT < z_E: a taller bump)
    assert float(up.value(centre) - up.attractive.value(centre[:2])) == pytest.approx(
        -solid_above_tcp
    )
    assert float(down.repulsive(centre)) == pytest.approx(centre[2] + 0.01 - 0.07)
    # mirrored about z = z_E: A's part mirrors exactly, repulsion flips sign, same footprint
    grid = np.stack(np.meshgrid(np.linspace(-0.05, 0.15, 41), np.linspace(-0.08, 0.08, 33)), -1)
    np.testing.assert_allclose(
        up.attractive.value(grid) - START[2], -(down.attractive.value(grid) - START[2])
    )
    assert np.all(up.repulsive(grid) <= 0.0)
    assert np.all(down.repulsive(grid) >= 0.0)
    np.testing.assert_array_equal(up.repulsive(grid) < 0, down.repulsive(grid) > 0)
    # the planner climbs: P at the end is higher than at the start
    r = plan_step(START, IDENTITY, 0.1, None, [], FieldParams(), GRIPPER)
    assert r.ascending  # μ rule lifts a level target: a maximum
    assert float(r.field.value(r.path_m[-1])) > float(r.field.value(START))


def test_planner_ends_at_a_zero_gradient() -> None:
    """A TCP sitting exactly on a bump's axis behind which the target lies... still ends."""
    ob = [Obstruction(np.array([0.05, 0.0, 0.12]), 0.015)]
    r = plan_step(START, IDENTITY, 0.1, None, ob, FieldParams(reshape=False, max_steps=50), GRIPPER)
    assert r.n_steps <= 50


@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    derandomize=True,
)
@given(
    seed=st.integers(0, 2**32 - 1),
    n_obstacles=st.integers(0, 8),
    heading=st.floats(-math.pi, math.pi),
    dz=st.floats(-0.04, 0.04),
    lookahead=st.floats(0.005, 0.12),
    reshape=st.booleans(),
    max_steps=st.integers(1, 300),
)
def test_planner_always_terminates_and_reports_consistently(
    seed: int,
    n_obstacles: int,
    heading: float,
    dz: float,
    lookahead: float,
    reshape: bool,
    max_steps: int,
) -> None:
    rng = np.random.default_rng(seed)
    obs = [
        Obstruction(
            np.array([*rng.uniform(-0.12, 0.12, 2), rng.uniform(0.05, 0.16)]),
            float(rng.uniform(0.005, 0.03)),
        )
        for _ in range(n_obstacles)
    ]
    q = quat_z(heading)
    params = FieldParams(reshape=reshape, max_steps=max_steps, gamma_min_m=0.05)
    start = START + np.array([0.0, 0.0, dz])
    r = plan_step(start, q, lookahead, None, obs, params, GRIPPER)
    assert 0 <= r.n_steps <= max_steps
    assert len(r.steps_m) == r.n_steps + 1
    assert np.all(np.isfinite(r.path_m))
    assert np.all(np.isfinite(r.goal_orientations_wxyz))
    np.testing.assert_allclose(np.linalg.norm(r.goal_orientations_wxyz, axis=1), 1.0)
    horizontal = float(np.linalg.norm(r.steps_m[-1, :2] - r.target_m[:2]))
    if r.outcome is PlanOutcome.REACHED:
        assert horizontal <= params.tolerance_m
        assert r.stuck_at_m is None
    elif r.outcome is PlanOutcome.NO_PROGRESS:
        assert r.stuck_at_m is not None
        np.testing.assert_allclose(r.stuck_at_m[:2], r.steps_m[-1, :2])
    else:
        assert r.n_steps == max_steps


def test_reached_paths_keep_clear_on_random_scenes() -> None:
    """Random obstacles, some across the way: every reached fitted path keeps its clearance.

    Obstacles keep r + the fingers' reach + 5 mm from p_E and O_T (so both are reachable in
    principle) but may sit anywhere else, right across the straight line between them
    included.
    """
    outcomes = []
    for seed in range(80):
        rng = np.random.default_rng(1000 + seed)
        params = FieldParams(gamma_min_m=0.05)
        heading = float(rng.uniform(-math.pi, math.pi))
        lookahead = float(rng.uniform(0.08, 0.2))
        target = START + lookahead * np.array([math.cos(heading), math.sin(heading), 0.0])
        obs: list[Obstruction] = []
        while len(obs) < 4:
            centre = START[:2] + rng.uniform(-0.12, 0.12, 2)
            radius = float(rng.uniform(0.005, 0.02))
            ends = (START[:2], target[:2])
            if min(float(np.linalg.norm(centre - e)) for e in ends) < radius + HALF + 0.005:
                continue
            obs.append(Obstruction(np.array([*centre, rng.uniform(0.09, 0.15)]), radius))
        r = plan_step(START, quat_z(heading), lookahead, None, obs, params, GRIPPER)
        outcomes.append(r.outcome)
        if r.outcome is PlanOutcome.REACHED:
            assert worst_gap_m(r.path_m, obs, HALF) >= 0.0, seed
            assert worst_gap_m(r.goal_positions_m, obs, HALF) >= 0.0, seed
        else:
            assert r.stuck_at_m is not None or r.outcome is PlanOutcome.MAX_STEPS
    assert outcomes.count(PlanOutcome.REACHED) >= 60
