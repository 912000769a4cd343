"""O_T moved out of the solids' grown cores (`target.out_of_cores`), and through plan_step."""

from __future__ import annotations

import math

import numpy as np
import pytest

from services.field_planner import Obstruction, plan_step
from services.field_planner.target import out_of_cores
from shared.footprint import BodyStack
from shared.gripper import GripperGeometry
from shared.params import FieldParams

from .scenes import IDENTITY

TCP = np.array([0.0, 0.0, 0.10])
POST = Obstruction(np.array([0.06, 0.02, 0.12]), 0.012)
FINGERS = BodyStack.disc(0.018)


def test_a_target_inside_a_core_goes_straight_out_to_its_edge() -> None:
    target = np.array([0.06, 0.005, 0.104])  # 15 mm from the axis, the core 12 + 18 mm
    moved = out_of_cores(target, TCP, [POST], FINGERS)
    assert float(np.linalg.norm(moved[:2] - POST.top_m[:2])) == pytest.approx(0.030)
    np.testing.assert_allclose(moved[0], 0.06, atol=1e-12)  # radially: straight down in y
    assert moved[1] < target[1]
    assert moved[2] == target[2]


def test_a_target_outside_every_core_or_below_a_low_solid_stays() -> None:
    outside = np.array([0.06, -0.02, 0.104])  # 40 mm from the axis
    np.testing.assert_array_equal(out_of_cores(outside, TCP, [POST], FINGERS), outside)
    low = Obstruction(np.array([0.06, 0.02, 0.05]), 0.012)  # rule C: its apex below the TCP
    inside = np.array([0.06, 0.02, 0.104])
    np.testing.assert_array_equal(out_of_cores(inside, TCP, [low], FINGERS), inside)


def test_a_target_on_the_axis_is_pushed_back_towards_the_tcp() -> None:
    on_axis = np.array([0.06, 0.02, 0.104])
    moved = out_of_cores(on_axis, TCP, [POST], FINGERS)
    back = (TCP[:2] - POST.top_m[:2]) / np.linalg.norm(TCP[:2] - POST.top_m[:2])
    np.testing.assert_allclose(moved[:2], POST.top_m[:2] + 0.030 * back, atol=1e-9)


def test_pushed_into_a_second_core_it_settles_where_the_two_cores_meet() -> None:
    other = Obstruction(np.array([0.10, -0.01, 0.12]), 0.012)  # the cores overlap by 1 cm
    moved = out_of_cores(np.array([0.07, 0.0, 0.104]), TCP, [POST, other], FINGERS)
    gaps = [float(np.linalg.norm(moved[:2] - o.top_m[:2])) - 0.030 for o in (POST, other)]
    assert min(gaps) == pytest.approx(0.0, abs=1e-5)  # on both edges, within 10 µm
    assert max(gaps) == pytest.approx(0.0, abs=1e-5)


def test_between_cores_that_close_the_way_it_stays_inside_one() -> None:
    # Two cores on one line across the target: the pushes go back and forth along it and
    # end inside one of them (the planner then reports no progress towards it).
    other = Obstruction(np.array([0.06, -0.035, 0.12]), 0.012)
    moved = out_of_cores(np.array([0.06, 0.01, 0.104]), TCP, [POST, other], FINGERS)
    gaps = [float(np.linalg.norm(moved[:2] - o.top_m[:2])) - 0.030 for o in (POST, other)]
    assert min(gaps) < 0.0
    assert np.all(np.isfinite(moved))


def test_plan_step_reaches_the_edge_of_the_core_instead_of_stopping_short() -> None:
    # The cable runs 15 mm beside a post: O_L lies inside its grown core.
    gripper = GripperGeometry()
    d_h = 0.032
    post = Obstruction(np.array([0.06, 0.015, 0.12]), 0.012, falloff_m=d_h)
    params = FieldParams(falloff_m=0.05)
    r = plan_step(TCP, IDENTITY, 0.06, None, [post], params, gripper)
    core = post.radius_m + gripper.reach_m + 0.001
    assert float(np.linalg.norm(r.target_m[:2] - post.top_m[:2])) == pytest.approx(core)
    end = r.goal_positions_m[-1]
    assert float(np.linalg.norm(end[:2] - r.target_m[:2])) < d_h - core + 1e-9
    assert r.clearance_m >= 0.0
    assert math.isfinite(r.clearance_m)
