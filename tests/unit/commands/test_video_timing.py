"""Frame times of a video and the samples each frame shows, against hand-worked answers."""

from __future__ import annotations

import numpy as np
import pytest

from services.commands.video_timing import between, frame_times_s, latest, plan_frames


def test_frames_step_by_speed_over_fps_and_stop_within_the_span() -> None:
    np.testing.assert_allclose(frame_times_s(1.0, 2.0, 4.0), [1.0, 1.25, 1.5, 1.75, 2.0])
    np.testing.assert_allclose(frame_times_s(0.0, 1.9, 2.0, speed=2.0), [0.0, 1.0])
    assert len(frame_times_s(0.0, 10.0, 25.0)) == 251  # ⌊10 · 25⌋ + 1
    assert len(frame_times_s(3.0, 3.0, 25.0)) == 1


@pytest.mark.parametrize(
    ("start", "end", "fps", "speed", "match"),
    [(0.0, 1.0, 0.0, 1.0, "fps"), (0.0, 1.0, 25.0, -1.0, "speed"), (2.0, 1.0, 25.0, 1.0, "ends")],
)
def test_bad_spans_and_rates_are_refused(
    start: float, end: float, fps: float, speed: float, match: str
) -> None:
    with pytest.raises(ValueError, match=match):
        frame_times_s(start, end, fps, speed)


def test_between_weights_interpolate_a_line_exactly() -> None:
    s = np.array([0.0, 0.4, 1.0, 1.0, 2.0])  # a duplicated sample at 1.0
    x = 3.0 * s - 1.0
    t = np.array([-0.5, 0.0, 0.1, 0.7, 1.0, 1.5, 2.0, 9.0])
    i, j, w = between(s, t)
    got = (1.0 - w) * x[i] + w * x[j]
    inside = np.clip(t, 0.0, 2.0)  # held at the ends
    np.testing.assert_allclose(got, 3.0 * inside - 1.0)
    assert np.all((w >= 0.0) & (w <= 1.0))


def test_latest_is_the_sample_at_or_before() -> None:
    s = np.array([0.0, 0.004, 0.008, 0.012])
    np.testing.assert_array_equal(
        latest(s, np.array([-1.0, 0.0, 0.0039, 0.004, 0.0119, 5.0])), [0, 0, 0, 1, 2, 3]
    )
    with pytest.raises(ValueError, match="ascending"):
        latest(np.array([0.0, 1.0, 0.5]), np.array([0.2]))


def test_plan_covers_where_both_streams_are_and_the_route() -> None:
    hose = np.arange(0.0, 10.01, 0.1)  # 10 Hz from 0 to 10 s
    robot = np.arange(2.0, 12.0, 0.004)  # 250 Hz from 2 s
    plan = plan_frames(hose, robot, 5.0)
    assert plan.times_s[0] == pytest.approx(2.0)
    assert plan.times_s[-1] == pytest.approx(10.0)
    assert len(plan.times_s) == 41
    np.testing.assert_allclose(robot[plan.robot], plan.times_s, atol=0.004)
    lo, hi = hose[plan.hose_before], hose[plan.hose_after]
    np.testing.assert_allclose((1 - plan.hose_weight) * lo + plan.hose_weight * hi, plan.times_s)
    route = plan_frames(hose, robot, 5.0, speed=2.0, within_s=(3.0, 5.0))
    np.testing.assert_allclose(route.times_s, [3.0, 3.4, 3.8, 4.2, 4.6, 5.0])
    with pytest.raises(ValueError, match="share no time"):
        plan_frames(hose, robot + 20.0, 5.0)
