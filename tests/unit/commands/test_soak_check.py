"""The soak's growth checks against series whose slopes are known exactly."""

from __future__ import annotations

import numpy as np
import pytest

from services.commands.soak_check import (
    LIMIT_PCT_PER_H,
    MIN_ROUTES,
    growth,
    is_checked,
    step_failed,
)

TIMES_S = [60.0 * i for i in range(1, 61)]  # a route a minute for an hour


def ramp(pct_per_h: float, base: float = 100.0) -> list[float]:
    """A series rising by `pct_per_h` of its value after route 3, which is `base`."""
    t3 = TIMES_S[2]
    return [base * (1 + pct_per_h / 100 * (t - t3) / 3600) for t in TIMES_S]


def test_a_flat_series_passes() -> None:
    g = growth(TIMES_S, [100.0] * len(TIMES_S))
    assert g.slope_pct_per_h == 0.0
    assert g.points == 30  # the second half
    assert not g.failed


def test_a_ramp_of_ten_percent_an_hour_fails() -> None:
    g = growth(TIMES_S, ramp(10.0))
    assert g.slope_pct_per_h == pytest.approx(10.0, rel=1e-12)
    assert g.baseline == pytest.approx(100.0)
    assert g.failed


def test_the_limit_is_where_the_check_starts_failing() -> None:
    assert not growth(TIMES_S, ramp(0.99 * LIMIT_PCT_PER_H)).failed
    assert growth(TIMES_S, ramp(1.01 * LIMIT_PCT_PER_H)).failed


def test_noise_around_flat_passes() -> None:
    rng = np.random.default_rng(7)
    noisy = list(100.0 + rng.normal(0.0, 0.5, len(TIMES_S)))  # 0.5 % of the value
    g = growth(TIMES_S, noisy)
    # The slope's standard error is 0.5 / (sqrt(30) · std(t)) per s ≈ 0.63 %/h: 5 %/h is
    # about eight of them.
    assert abs(g.slope_pct_per_h) < 2.0
    assert not g.failed


def test_only_the_second_half_counts() -> None:
    warming = [50.0 + 50.0 * min(i, 10) / 10 for i in range(len(TIMES_S))]  # then flat
    assert not growth(TIMES_S, warming).failed


def test_too_few_routes_say_so() -> None:
    with pytest.raises(ValueError, match=f"3 routes: the growth check needs at least {MIN_ROUTES}"):
        growth(TIMES_S[:3], [1.0, 1.0, 1.0])


def test_four_routes_are_enough() -> None:
    assert growth(TIMES_S[:4], [10.0, 10.0, 10.0, 10.0]).points == 2


@pytest.mark.parametrize(
    ("times", "values", "message"),
    [
        ([0.0, 1.0, 2.0, 3.0], [1.0, 1.0, 1.0], "4 times but 3 values"),
        ([0.0, 1.0, 2.0, 3.0], [1.0, 1.0, 0.0, 1.0], "value after route 3 is 0.0"),
        ([0.0, 1.0, 2.0, 3.0], [1.0, 1.0, 1.0, float("nan")], "not finite"),
        ([0.0, 1.0, 5.0, 5.0], [1.0, 1.0, 1.0, 1.0], "spans no time"),
    ],
)
def test_bad_series_are_refused(times: list[float], values: list[float], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        growth(times, values)


def test_a_step_of_more_than_ten_percent_fails_a_short_run() -> None:
    assert step_failed([100.0, 100.0, 111.0])
    assert not step_failed([100.0, 100.0, 109.0])
    assert not step_failed([50.0, 100.0, 100.0])  # the first route may warm up


def test_the_step_check_needs_three_finite_positive_values() -> None:
    with pytest.raises(ValueError, match="needs 3"):
        step_failed([1.0, 1.0])
    with pytest.raises(ValueError, match="finite and positive"):
        step_failed([1.0, float("inf"), 1.0])


def test_which_series_are_checked() -> None:
    assert is_checked("recorder.rss_kb")
    assert is_checked("recorder.rss_kb", short=True)
    assert is_checked("sim_cell.threads")
    assert not is_checked("sim_cell.threads", short=True)
    assert not is_checked("router.threads")  # the soak's own process
    assert not is_checked("recorder.lag_ms")
    assert not is_checked("recorder.file_bytes")
