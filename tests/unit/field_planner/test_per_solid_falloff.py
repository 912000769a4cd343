"""A solid with its own repulsive radius d_h: the bump, the reshaping and the checks."""

from __future__ import annotations

import numpy as np
import pytest

from services.field_planner import Obstruction, build_field
from services.field_planner.reshape import reshape
from shared.errors import SceneError
from shared.footprint import BodyStack
from shared.params import FieldParams
from shared.scene import parse_scene
from shared.testing import two_clip_scene_data

TCP = np.array([0.0, 0.0, 0.10])
PARAMS = FieldParams(falloff_m=0.05)


def test_each_bump_falls_to_zero_at_its_own_d_h() -> None:
    small = Obstruction(np.array([0.2, 0.0, 0.12]), 0.012, falloff_m=0.03)
    wide = Obstruction(np.array([0.2, 0.3, 0.12]), 0.012)  # the field's 5 cm
    field = build_field(TCP, np.array([0.4, 0.0, 0.12]), [small, wide], PARAMS)
    np.testing.assert_allclose(field.bumps.falloffs_m, [0.03, 0.05])
    assert field.bumps.reach_m == 0.05
    each = field.bumps.each
    assert float(each(np.array([0.2 + 0.029, 0.0]))[0]) > 0.0
    assert float(each(np.array([0.2 + 0.031, 0.0]))[0]) == 0.0
    assert float(each(np.array([0.2 + 0.045, 0.3]))[1]) > 0.0
    # the scalar gradient the planner uses agrees with the vectorised one
    for x, y in ((0.225, 0.004), (0.23, 0.27), (0.21, -0.02)):
        scalar = np.array(field.bumps.gradient_at(x, y))
        np.testing.assert_allclose(scalar, field.bumps.gradient(np.array([x, y])), atol=1e-12)


def test_regions_overlap_by_the_sum_of_their_radii() -> None:
    centres = np.array([[0.1, 0.04], [0.1, -0.04]])  # 8 cm apart
    tops = np.column_stack([centres, np.full(2, 0.12)])
    sections = np.full(2, 0.012)
    target = np.array([0.2, 0.0, 0.1])
    apart = reshape(centres, tops, sections, TCP, target, np.array([0.03, 0.045]), 0.05, True)
    assert not apart.reshaped.any()  # 3 + 4.5 cm < 8 cm
    overlap = reshape(centres, tops, sections, TCP, target, np.array([0.035, 0.05]), 0.05, True)
    assert overlap.reshaped.all()  # 3.5 + 5 cm > 8 cm
    np.testing.assert_allclose(overlap.stretch * overlap.half_gamma2_m, [0.035, 0.05])


def test_a_d_h_not_past_the_grown_solid_is_refused_with_its_name() -> None:
    with pytest.raises(ValueError, match=r"falloff_m must be finite and > radius_m"):
        Obstruction(np.array([0.2, 0.0, 0.12]), 0.012, falloff_m=0.01)
    tight = Obstruction(np.array([0.2, 0.0, 0.12]), 0.012, falloff_m=0.02)
    with pytest.raises(ValueError, match=r"falloff_m \(0.02 m, its own\) of obstruction 0"):
        build_field(TCP, np.array([0.4, 0.0, 0.12]), [tight], PARAMS, BodyStack.disc(0.0172))


def test_a_scene_obstacle_d_h_must_exceed_its_radius() -> None:
    data = two_clip_scene_data()
    data["obstacles"] = [{"top_m": [0.55, 0.15, 0.12], "radius_m": 0.02, "falloff_m": 0.015}]
    with pytest.raises(SceneError, match=r"obstacles\[0\]\.falloff_m: 0.015 m must exceed"):
        parse_scene(data)
    data["obstacles"] = [{"top_m": [0.55, 0.15, 0.12], "radius_m": 0.02, "falloff_m": 0.03}]
    assert parse_scene(data).obstacle_falloff_m(0) == 0.03
    data["obstacles"] = [{"top_m": [0.55, 0.15, 0.12], "radius_m": 0.02}]
    assert parse_scene(data).obstacle_falloff_m(0) == FieldParams().falloff_m
