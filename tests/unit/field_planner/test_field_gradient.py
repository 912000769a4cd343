"""The analytic gradient against central differences; vectorised against pointwise."""

from __future__ import annotations

import numpy as np
import pytest

from services.field_planner import Obstruction, PotentialField, build_field
from shared.footprint import BodyStack
from shared.params import FieldParams

from .scenes import configuration_iii


def _fields() -> list[PotentialField]:
    p_e = np.array([0.0, 0.0, 0.10])
    obs = [
        *configuration_iii(),
        Obstruction(np.array([0.09, 0.01, 0.105]), 0.012),  # rule B at z_E = 0.10 + ...
        Obstruction(np.array([-0.03, 0.04, 0.20]), 0.02),
    ]
    reshaped = FieldParams(gamma_min_m=0.05)
    return [
        build_field(
            p_e, np.array([0.1, 0.0, 0.08]), obs, reshaped, BodyStack.disc(0.01)
        ),  # descending, ovals
        build_field(
            p_e, np.array([0.1, 0.02, 0.13]), obs, reshaped, BodyStack.disc(0.01)
        ),  # ascending, pits
        build_field(p_e, np.array([0.1, -0.01, 0.07]), obs, FieldParams(reshape=False)),
    ]


@pytest.mark.parametrize("index", [0, 1, 2])
def test_gradient_matches_central_differences(index: int, rng: np.random.Generator) -> None:
    field = _fields()[index]
    assert field.bumps.heights_m.size >= 3
    assert index == 2 or field.reshaped.any()
    pts = rng.uniform([-0.06, -0.08], [0.16, 0.08], size=(2000, 2))
    h = 1e-7
    ex, ey = np.array([h, 0.0]), np.array([0.0, h])
    fd = np.column_stack(
        [
            (field.value(pts + ex) - field.value(pts - ex)) / (2 * h),
            (field.value(pts + ey) - field.value(pts - ey)) / (2 * h),
        ]
    )
    analytic = field.gradient(pts)
    scale = max(1.0, float(np.abs(analytic).max()))
    np.testing.assert_allclose(analytic, fd, atol=2e-5 * scale, rtol=0)


@pytest.mark.parametrize("index", [0, 1, 2])
def test_scalar_gradient_matches_vectorised(index: int, rng: np.random.Generator) -> None:
    field = _fields()[index]
    pts = rng.uniform([-0.06, -0.08], [0.16, 0.08], size=(300, 2))
    vec = field.uphill(pts)
    scalar = np.array([field.uphill_at(float(x), float(y)) for x, y in pts])
    np.testing.assert_allclose(scalar, vec, rtol=1e-12, atol=1e-12)


def test_grid_evaluation_equals_pointwise() -> None:
    field = _fields()[0]
    gx, gy = np.meshgrid(np.linspace(-0.05, 0.15, 37), np.linspace(-0.07, 0.07, 23))
    grid = np.stack([gx, gy], axis=-1)
    values = field.value(grid)
    grads = field.gradient(grid)
    assert values.shape == (23, 37)
    assert grads.shape == (23, 37, 2)
    for i in range(grid.shape[0]):
        for j in range(grid.shape[1]):
            p = grid[i, j][None, :]
            assert values[i, j] == pytest.approx(float(field.value(p)[0]), abs=1e-15)
            np.testing.assert_allclose(grads[i, j], field.gradient(p)[0], atol=1e-15)


def test_points_with_z_are_accepted_and_z_is_ignored() -> None:
    field = _fields()[0]
    xy = np.array([[0.02, 0.01], [0.07, -0.03]])
    xyz = np.column_stack([xy, [5.0, -3.0]])
    np.testing.assert_array_equal(field.value(xy), field.value(xyz))
    with pytest.raises(ValueError, match="points"):
        field.value(np.zeros((3, 4)))


def test_candidate_bumps_give_the_same_gradient(rng: np.random.Generator) -> None:
    field = _fields()[0]
    everyone = list(range(len(field.bumps.heights_m)))
    for x, y in rng.uniform([-0.06, -0.08], [0.16, 0.08], size=(200, 2)):
        near = field.bumps.nearby(float(x), float(y), field.bumps.reach_m + 0.01)
        default = field.uphill_at(float(x), float(y))
        assert field.uphill_at(float(x), float(y), near) == pytest.approx(default, abs=1e-15)
        assert field.uphill_at(float(x), float(y), everyone) == pytest.approx(default, abs=1e-15)
