"""Eq. (1) of services/sim_devices/servo.py against hand-computed speeds."""

from __future__ import annotations

import numpy as np
import pytest

from services.sim_devices.servo import follow_speed_m_s

T = 0.004  # one EGM cycle at 250 Hz


def test_a_setpoint_that_kept_up_moves_one_target_step_per_cycle() -> None:
    # 0.6 mm a cycle: the path's 0.15 m/s, whatever the measured lag below it
    speed = follow_speed_m_s(
        np.array([0.5006, 0.0, 0.1]), np.array([0.5, 0.0, 0.1]), np.array([0.5001, 0.0, 0.1]), T
    )
    assert speed == pytest.approx(0.0006 / T)


def test_a_setpoint_that_fell_behind_catches_up_within_the_cycle() -> None:
    # two targets landed in one simulation cycle: the TCP is 1.2 mm short, not 0.6 mm
    speed = follow_speed_m_s(
        np.array([0.5012, 0.0, 0.1]), np.array([0.5006, 0.0, 0.1]), np.array([0.5, 0.0, 0.1]), T
    )
    assert speed == pytest.approx(0.0012 / T)


def test_a_held_target_keeps_a_positive_speed_and_a_jump_is_capped() -> None:
    here = np.array([0.5, 0.0, 0.1])
    assert follow_speed_m_s(here, here, here, T) == pytest.approx(1e-3)
    assert follow_speed_m_s(here + 0.1, here, here, T) == pytest.approx(0.5)
    assert follow_speed_m_s(here + 0.1, here, here, T, max_speed_m_s=0.25) == pytest.approx(0.25)


@pytest.mark.parametrize(
    ("period_s", "min_speed", "max_speed", "message"),
    [(0.0, 1e-3, 0.5, "period_s"), (T, 0.0, 0.5, "min_speed"), (T, 0.6, 0.5, "min_speed")],
)
def test_bad_parameters_are_named(
    period_s: float, min_speed: float, max_speed: float, message: str
) -> None:
    here = np.zeros(3)
    with pytest.raises(ValueError, match=message):
        follow_speed_m_s(
            here, here, here, period_s, min_speed_m_s=min_speed, max_speed_m_s=max_speed
        )


def test_a_non_finite_target_is_refused() -> None:
    here = np.zeros(3)
    with pytest.raises(ValueError, match="finite"):
        follow_speed_m_s(np.array([np.nan, 0.0, 0.0]), here, here, T)
