"""Figure 7's ellipses: when, how much, and their shape (r_h of the ellipse is d_h)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from services.field_planner import Obstruction, build_field
from services.field_planner.repulsive import DOME, MIN_RING
from shared.footprint import BodyStack
from shared.params import FieldParams

from .scenes import START, configuration_iii

TARGET = np.array([0.1, 0.0, 0.08])
D_H = 0.05


@pytest.mark.parametrize("gamma_min", [0.001, 0.05, 0.0625, 0.075, 0.0875])
def test_overlapping_near_bumps_are_reshaped_by_the_papers_ratio(gamma_min: float) -> None:
    field = build_field(START, TARGET, configuration_iii(), FieldParams(gamma_min_m=gamma_min))
    assert field.reshaped.tolist() == [True, True]
    top = configuration_iii()[0].top_m
    distance = float(np.linalg.norm(top - START))
    gamma2 = max(2 * D_H**2 / distance, gamma_min)  # Γ_2 = max(2r_h²/|p_E − p_h|, Γ_min)
    np.testing.assert_allclose(field.bumps.stretch, 2 * D_H / gamma2)  # k = Γ_1/Γ_2, Γ_1 = 2d_h
    np.testing.assert_allclose(field.bumps.major, [1.0, 0.0])


def test_the_outline_across_phi_is_half_gamma2() -> None:
    """Round core r_c, the outline d_h along φ and Γ_2/2 across it."""
    half_width = 0.01
    gamma_min = 0.08
    field = build_field(
        START,
        TARGET,
        configuration_iii(),
        FieldParams(gamma_min_m=gamma_min),
        gripper=BodyStack.disc(half_width),
    )
    r_c = 0.01 + half_width
    np.testing.assert_allclose(field.bumps.cores_m, r_c)
    np.testing.assert_allclose(field.bumps.across_reach_m(), gamma_min / 2)
    k_r = float(field.bumps.ring_stretch[0])
    assert k_r == pytest.approx((D_H - r_c) / (gamma_min / 2 - r_c))
    ring = D_H - r_c
    centre = configuration_iii()[0].top_m[:2]
    each = field.bumps.each
    for frac in (0.1, 0.5, 0.9):
        along = each(centre + np.array([r_c + frac * ring, 0.0]))[0]
        across = each(centre + np.array([0.0, r_c + frac * ring / k_r]))[0]
        assert across == pytest.approx(along)
        assert along > 0.0
    assert each(centre + np.array([0.0, gamma_min / 2]))[0] == 0.0
    assert each(centre + np.array([D_H - 1e-6, 0.0]))[0] > 0.0
    for rho in (0.005, 0.015):  # inside the core: round
        along = each(centre + np.array([rho, 0.0]))[0]
        across = each(centre + np.array([0.0, rho]))[0]
        diagonal = each(centre + rho * np.array([math.cos(0.7), math.sin(0.7)]))[0]
        assert across == pytest.approx(along)
        assert diagonal == pytest.approx(along)


@pytest.mark.parametrize("gamma_min", [0.001, 0.02, 0.04])
def test_the_core_is_never_squeezed(gamma_min: float) -> None:
    """Γ_2/2 below the core: the ring keeps a tenth of its width outside r_c, all round."""
    half_width = 0.01
    obs = [Obstruction(np.array([0.12, y, 0.12]), 0.02) for y in (0.035, -0.035)]
    field = build_field(
        START, TARGET, obs, FieldParams(gamma_min_m=gamma_min), gripper=BodyStack.disc(half_width)
    )
    assert field.reshaped.all()
    r_c = 0.02 + half_width
    floor = r_c + MIN_RING * (D_H - r_c)
    across = field.bumps.across_reach_m()
    assert float(field.bumps.falloffs_m[0] / field.bumps.stretch[0]) < floor  # Γ_2/2 < r_c
    np.testing.assert_allclose(across, floor)
    centre = obs[0].top_m[:2]
    for theta in np.linspace(0.0, 2.0 * math.pi, 37):
        u = np.array([math.cos(theta), math.sin(theta)])
        inside = float(field.bumps.each(centre + (r_c - 1e-6) * u)[0])
        assert inside >= (1 - DOME) * float(field.bumps.heights_m[0]) - 1e-9


def test_major_axis_follows_the_direction_to_the_target() -> None:
    target = np.array([0.06, 0.08, 0.08])
    field = build_field(START, target, configuration_iii(0.02), FieldParams(gamma_min_m=0.05))
    np.testing.assert_allclose(field.bumps.major, [0.6, 0.8])


@pytest.mark.parametrize(
    "params",
    [FieldParams(reshape=False), FieldParams(gamma_min_m=0.10), FieldParams(gamma_min_m=0.12)],
    ids=["disabled", "gamma_min=2d_h", "gamma_min>2d_h"],
)
def test_no_reshaping(params: FieldParams) -> None:
    field = build_field(START, TARGET, configuration_iii(), params)
    np.testing.assert_array_equal(field.bumps.stretch, [1.0, 1.0])
    np.testing.assert_array_equal(field.bumps.ring_stretch, [1.0, 1.0])
    np.testing.assert_allclose(field.bumps.across_reach_m(), D_H)


def test_close_to_the_tcp_the_ratio_keeps_the_region_round() -> None:
    """Γ_2 = 2d_h²/|p_E − p_h| reaches Γ_1 = 2d_h once the TCP is within d_h of p_h."""
    p_e = np.array([0.03, 0.0, 0.12])
    obs = configuration_iii(0.035)
    assert float(np.linalg.norm(obs[0].top_m - p_e)) < D_H
    field = build_field(p_e, TARGET, obs, FieldParams(gamma_min_m=0.05))
    assert field.reshaped.all()
    np.testing.assert_allclose(field.bumps.stretch, [1.0, 1.0])


def test_only_overlapping_and_near_bumps_are_reshaped() -> None:
    params = FieldParams(gamma_min_m=0.05, falloff_m=D_H)
    obs = [
        *configuration_iii(),
        Obstruction(np.array([0.05, 0.2, 0.12]), 0.01),  # near nothing else
        Obstruction(np.array([0.6, 0.0, 0.12]), 0.01),  # overlaps the next, but far away
        Obstruction(np.array([0.6, 0.05, 0.12]), 0.01),
    ]
    field = build_field(START, TARGET, obs, params)
    assert field.reshaped.tolist() == [True, True, False, False, False]
