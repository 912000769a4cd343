"""The robot gateway's own limits (pure): refused motions name the limit they break."""

from __future__ import annotations

import numpy as np
import pytest

from services.robot_gateway.safety import Limits, check_motion, distance_to_polyline_m
from shared.messages import OutcomeCause

LIMITS = Limits((0.0, -0.5, 0.0), (1.0, 0.5, 0.5), 0.25, 0.02, 1.0, 0.02)
TCP = np.array([0.5, 0.0, 0.1])


def _path(*points: tuple[float, float, float]) -> np.ndarray:
    return np.array(points, dtype=np.float64)


def test_a_motion_inside_every_limit_may_run() -> None:
    path = _path((0.51, 0.0, 0.1), (0.52, 0.0, 0.1))
    assert check_motion(path, 0.15, TCP, 0.05, LIMITS) is None


@pytest.mark.parametrize(
    ("path", "speed", "age", "cause", "words"),
    [
        (
            _path((0.51, 0.0, 0.1), (1.2, 0.0, 0.1)),
            0.15,
            0.05,
            OutcomeCause.WORKSPACE,
            "outside the workspace",
        ),
        (_path((0.51, 0.0, 0.1)), 0.3, 0.05, OutcomeCause.SPEED_LIMIT, "exceeds the limit"),
        (_path((0.51, 0.0, 0.1)), 0.15, 2.0, OutcomeCause.DATA_TOO_OLD, "old"),
        (_path((0.51, 0.0, 0.1)), 0.15, -5.0, OutcomeCause.CLOCK_SKEW, "future"),
        (_path((0.6, 0.0, 0.1), (0.61, 0.0, 0.1)), 0.15, 0.05, OutcomeCause.START_OFFSET, "starts"),
    ],
)
def test_refusals_name_the_limit_and_say_why(
    path: np.ndarray, speed: float, age: float, cause: OutcomeCause, words: str
) -> None:
    refusal = check_motion(path, speed, TCP, age, LIMITS)
    assert refusal is not None
    assert refusal.cause is cause
    assert words in refusal.detail


def test_distance_to_a_polyline_is_exact() -> None:
    line = _path((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0))
    assert distance_to_polyline_m(line, np.array([0.5, 0.3, 0.0])) == pytest.approx(0.3)
    assert distance_to_polyline_m(line, np.array([1.2, 0.5, 0.0])) == pytest.approx(0.2)
    assert distance_to_polyline_m(line, np.array([-1.0, 0.0, 0.0])) == pytest.approx(1.0)
    assert distance_to_polyline_m(line[:1], np.array([0.0, 0.0, 2.0])) == pytest.approx(2.0)


def test_limits_refuse_an_empty_workspace() -> None:
    with pytest.raises(ValueError, match="workspace"):
        Limits((0.0, 0.0, 0.0), (0.0, 1.0, 1.0), 0.25, 0.02, 1.0, 0.02)
