"""Unrolling a route along its cable: clips at their arcs, points at the nearest arc."""

from __future__ import annotations

import math

import numpy as np
import pytest

from services.commands.route_unroll import ClipLine, clip_line, unroll


def _line() -> ClipLine:
    """Clip 1 at (0, 0) heading +y, arc 0.1; clip 2 at (0, 0.3), arc 0.45; cable 0.6 m."""
    return clip_line(
        np.array([[0.0, 0.0], [0.0, 0.3]]),
        np.array([0.1, 0.45]),
        np.array([0.0, 1.0, 0.0]),
        np.array([0.0, 1.0, 0.0]),
        0.6,
    )


def test_the_line_runs_from_the_cables_start_to_its_end_through_the_clips() -> None:
    line = _line()
    np.testing.assert_allclose(line.xy_m, [[0.0, -0.1], [0.0, 0.0], [0.0, 0.3], [0.0, 0.45]])
    np.testing.assert_allclose(line.arcs_m, [0.0, 0.1, 0.45, 0.6])


def test_a_scene_along_y_unrolls_to_its_length() -> None:
    line = _line()
    pts = np.array([[0.0, 0.0, 0.2], [0.0, 0.3, 0.1], [0.05, 0.15, 0.1], [0.0, -0.5, 0.0]])
    # Between the clips 0.3 m of chord carry 0.35 m of arc: s = 0.1 + 0.35 · (y / 0.3).
    np.testing.assert_allclose(unroll(line, pts), [0.1, 0.45, 0.1 + 0.35 * 0.5, 0.0])


def test_unrolling_does_not_depend_on_the_scenes_heading() -> None:
    rng = np.random.default_rng(7)
    pts = rng.uniform(-0.1, 0.4, size=(50, 2))
    base = unroll(_line(), pts)
    yaw = 0.7
    rot = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    axis = rot @ np.array([0.0, 1.0])
    turned = clip_line(
        np.array([[0.0, 0.0], [0.0, 0.3]]) @ rot.T,
        np.array([0.1, 0.45]),
        axis,
        axis,
        0.6,
    )
    np.testing.assert_allclose(unroll(turned, pts @ rot.T), base, atol=1e-12)


def test_bad_lines_and_points_are_refused() -> None:
    with pytest.raises(ValueError, match="outside the cable"):
        clip_line(np.zeros((1, 2)), np.array([0.7]), np.ones(2), np.ones(2), 0.6)
    with pytest.raises(ValueError, match="never decreasing"):
        ClipLine(np.zeros((2, 2)), np.array([0.2, 0.1]))
    with pytest.raises(ValueError, match=r"\(m, 2\)"):
        unroll(_line(), np.zeros((3, 4)))
