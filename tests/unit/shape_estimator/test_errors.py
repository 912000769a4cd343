"""Impossible requests raise ShapeRequestError with a message that says what is wrong."""

from __future__ import annotations

import numpy as np
import pytest

from services.shape_estimator.errors import NotConvergedError, ShapeRequestError
from services.shape_estimator.estimate import TcpHold, estimate_shape
from shared.errors import CableRouteError
from shared.params import ShapeParams

from .scenes import default_scene, raised_tcp

PARAMS = ShapeParams(n_links=19)
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def tcp(x: float, z: float, s_bar: float, quat: np.ndarray = IDENTITY) -> TcpHold:
    return TcpHold(np.array([x, 0.0, z]), quat, s_bar)


def test_error_is_a_cableroute_error() -> None:
    assert issubclass(ShapeRequestError, CableRouteError)


def test_tcp_farther_from_the_last_clip_than_s_bar_allows() -> None:
    # clip 1 is at x = 0.3; the TCP 300 mm away with only 200 mm of cable between them
    with pytest.raises(ShapeRequestError, match=r"stretch 100\.0 mm"):
        estimate_shape(default_scene(), [0, 3], tcp(0.6, 0.1, 0.2), PARAMS)


def test_tcp_farther_from_the_next_clip_than_the_remaining_arc() -> None:
    # s̄ = 600 mm leaves 30 mm of cable for the 570 mm from the TCP to clip 4
    with pytest.raises(ShapeRequestError, match=r"clip 4 but only 30\.0 mm.*stretch 540\.0 mm"):
        estimate_shape(default_scene(), [0, 3], tcp(0.33, 0.1, 0.6), PARAMS)


def test_s_bar_past_the_last_clip() -> None:
    with pytest.raises(ShapeRequestError, match="reaches past clip 4"):
        estimate_shape(default_scene(), [0, 3], tcp(0.6, 0.1, 0.7), PARAMS)


def test_tcp_counts_from_the_last_clipped_clip() -> None:
    # with clips 1 and 2 clipped, s̄ runs from clip 2 at (0.5, 0.03): 104.4 mm from x = 0.6
    estimate = estimate_shape(default_scene(), [0, 1, 3], tcp(0.6, 0.1, 0.11), PARAMS)
    assert estimate.converged
    with pytest.raises(ShapeRequestError, match="from clip 2"):
        estimate_shape(default_scene(), [0, 1, 3], tcp(0.6, 0.1, 0.08), PARAMS)


def test_gripper_overlapping_a_clip() -> None:
    with pytest.raises(ShapeRequestError, match="would overlap"):
        estimate_shape(default_scene(), [0, 3], tcp(0.305, 0.1, 0.005), PARAMS)


@pytest.mark.parametrize(
    ("clipped", "match"),
    [
        ([0, 2, 1, 3], "ascending"),
        ([0, 1, 1, 3], "ascending"),
        ([1, 3], "contain clip 1 and clip 4"),
        ([0, 2], "contain clip 1 and clip 4"),
        ([], "contain clip 1 and clip 4"),
        ([0, 4], r"\[5\] \(1-based\) out of range"),
        ([-1, 0, 3], "out of range"),
    ],
)
def test_bad_clip_lists(clipped: list[int], match: str) -> None:
    with pytest.raises(ShapeRequestError, match=match):
        estimate_shape(default_scene(), clipped, None, PARAMS)


@pytest.mark.parametrize(
    "bad",
    [
        TcpHold(np.array([np.nan, 0.0, 0.15]), IDENTITY, 0.315),
        TcpHold(np.array([0.6, 0.0, 0.15]), np.array([np.nan, 0.0, 0.0, 0.0]), 0.315),
        TcpHold(np.array([0.6, 0.0, 0.15]), IDENTITY, float("nan")),
        TcpHold(np.array([0.6, 0.0, 0.15]), IDENTITY, float("inf")),
    ],
)
def test_nan_in_the_request(bad: TcpHold) -> None:
    with pytest.raises(ShapeRequestError, match="NaN"):
        estimate_shape(default_scene(), [0, 3], bad, PARAMS)


def test_nan_in_the_warm_start() -> None:
    warm = np.zeros((20, 3))
    warm[3, 1] = np.nan
    with pytest.raises(ShapeRequestError, match="warm start contains NaN"):
        estimate_shape(default_scene(), [0, 3], None, PARAMS, warm_start_m=warm)


@pytest.mark.parametrize(
    ("quat", "match"),
    [(np.array([2.0, 0.0, 0.0, 0.0]), "unit quaternion"), (np.zeros(3), r"\(4,\)")],
)
def test_bad_orientation(quat: np.ndarray, match: str) -> None:
    with pytest.raises(ShapeRequestError, match=match):
        estimate_shape(default_scene(), [0, 3], tcp(0.6, 0.185, 0.315, quat), PARAMS)


def test_non_positive_s_bar() -> None:
    with pytest.raises(ShapeRequestError, match="positive"):
        estimate_shape(default_scene(), [0, 3], tcp(0.3, 0.1, 0.0), PARAMS)


def test_non_converging_solve_says_so_with_the_residual() -> None:
    with pytest.raises(
        NotConvergedError, match=r"did not converge in 2 iterations: .* [0-9.e+-]+ N"
    ):
        estimate_shape(default_scene(), [0, 1, 2, 3], None, PARAMS, max_iterations=2)
    capped = estimate_shape(
        default_scene(), [0, 1, 2, 3], None, PARAMS, max_iterations=2, allow_unconverged=True
    )
    assert not capped.converged
    assert capped.residual_n > 1e-6


def test_unknown_solver() -> None:
    with pytest.raises(ShapeRequestError, match="solver"):
        estimate_shape(default_scene(), [0, 3], None, PARAMS, solver="rk4")  # type: ignore[arg-type]


def test_a_valid_raised_request_passes() -> None:
    assert estimate_shape(default_scene(), [0, 3], raised_tcp(), PARAMS).converged
