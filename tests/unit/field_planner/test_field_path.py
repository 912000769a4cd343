"""The cubic fit, the goal poses and Q_G."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from services.field_planner import plan_step
from services.field_planner.path import (
    FittedPath,
    fit_path,
    goal_orientation,
    goal_poses,
)
from shared.curve import CableCurve
from shared.gripper import GripperGeometry
from shared.params import FieldParams

from .scenes import IDENTITY, START


def test_a_straight_line_is_fitted_exactly_and_a_gentle_curve_closely() -> None:
    line = np.column_stack([np.linspace(0, 0.1, 26), np.linspace(0, 0.05, 26), np.full(26, 0.1)])
    fit = fit_path(line, max_deviation_m=1e-12)
    assert fit.fit == "cubic"
    assert fit.length_m == pytest.approx(math.hypot(0.1, 0.05))
    t = np.linspace(0.0, 1.0, 30)
    pts = np.column_stack([0.1 * t, 0.02 * t**2 - 0.03 * t**3, 0.1 - 0.01 * t])
    fit = fit_path(pts, max_deviation_m=2e-4)
    assert fit.fit == "cubic"
    np.testing.assert_allclose(fit.points_m[0], pts[0], atol=1e-15)
    np.testing.assert_allclose(fit.points_m[-1], pts[-1], atol=1e-15)
    # every input point lies on the fitted curve (to the 1 mm sampling's chord error)
    d = np.linalg.norm(fit.points_m[None, :, :] - pts[:, None, :], axis=2).min(axis=1)
    assert float(d.max()) < 2e-4 + 0.5e-3  # fit error + half the 1 mm sampling
    assert np.all(np.linalg.norm(np.diff(fit.points_m, axis=0), axis=1) < 1.05e-3)


def test_a_path_a_cubic_cannot_follow_falls_back_and_stays_close() -> None:
    s = np.linspace(0.0, 1.0, 60)
    pts = np.column_stack([0.2 * s, 0.02 * np.sin(4 * math.pi * s), np.full(60, 0.1)])
    fit = fit_path(pts, max_deviation_m=0.002)
    assert fit.fit in ("piecewise-cubic", "spline")
    d = np.linalg.norm(fit.points_m[None, :, :] - pts[:, None, :], axis=2).min(axis=1)
    assert float(d.max()) <= 0.002 + 0.5e-3
    np.testing.assert_allclose(fit.points_m[[0, -1]], pts[[0, -1]], atol=1e-6)


def test_single_point_path() -> None:
    fit = fit_path(np.array([[0.1, 0.2, 0.3], [0.1, 0.2, 0.3]]), 0.004)
    assert fit.fit == "point"
    positions, quats = goal_poses(fit, 0.01, IDENTITY, IDENTITY, 0.5)
    np.testing.assert_allclose(positions, [[0.1, 0.2, 0.3]])
    np.testing.assert_allclose(quats, [IDENTITY])


def test_goal_poses_spacing_and_slerp() -> None:
    pts = np.column_stack([np.linspace(0, 0.095, 96), np.zeros(96), np.full(96, 0.1)])
    path = FittedPath(pts, "cubic")
    q_g = Rotation.from_euler("z", 40, degrees=True).as_quat(scalar_first=True)
    positions, quats = goal_poses(path, 0.01, IDENTITY, q_g, 0.5)
    assert len(positions) == 10
    np.testing.assert_allclose(np.diff(positions[:, 0]), 0.0095)
    np.testing.assert_allclose(positions[-1], pts[-1])
    angles = Rotation.from_quat(quats, scalar_first=True).as_euler("zyx", degrees=True)[:, 0]
    np.testing.assert_allclose(angles, 20.0 * np.arange(1, 11) / 10)  # blend 0.5 of 40°
    _, none = goal_poses(path, 0.01, IDENTITY, q_g, 0.0)
    np.testing.assert_allclose(np.abs(none[:, 0]), 1.0)
    _, full = goal_poses(path, 0.01, IDENTITY, q_g, 1.0)
    assert abs(float(np.dot(full[-1], q_g))) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="blend"):
        goal_poses(path, 0.01, IDENTITY, q_g, 1.5)


@pytest.mark.parametrize("tcp_yaw_deg", [0.0, 30.0, 180.0])
def test_goal_orientation_frame(tcp_yaw_deg: float) -> None:
    tcp = Rotation.from_euler("z", tcp_yaw_deg, degrees=True).as_matrix()
    tangent = np.array([math.cos(0.3), math.sin(0.3), -0.1])
    q = goal_orientation(tangent, tcp[:, 1], tcp[:, 2])
    frame = Rotation.from_quat(q, scalar_first=True).as_matrix()
    np.testing.assert_allclose(frame[:, 0], tangent / np.linalg.norm(tangent), atol=1e-12)
    assert float(frame[:, 1] @ tcp[:, 1]) > 0  # y on the TCP's side of the cable
    assert np.linalg.det(frame) == pytest.approx(1.0)
    np.testing.assert_allclose(np.cross(frame[:, 0], frame[:, 1]), frame[:, 2], atol=1e-12)


def test_plan_step_final_orientation_is_the_blend_towards_q_g() -> None:
    s = np.linspace(0.0, 0.3, 31)
    curve = CableCurve(np.column_stack([s, 0.5 * s**2, 0.10 - 0.1 * s]))
    params = FieldParams(w_local=0.3, w_global=0.7)
    r = plan_step(START, IDENTITY, 0.08, curve, [], params, GripperGeometry())
    assert r.global_point_m is not None
    arc = curve.closest_arc(r.global_point_m)
    q_g = goal_orientation(curve.tangent(arc), np.array([0, 1.0, 0]), np.array([0, 0, 1.0]))
    ends = Rotation.from_quat(np.stack([IDENTITY, q_g]), scalar_first=True)
    expected = Slerp([0.0, 1.0], ends)(0.7)
    got = Rotation.from_quat(r.goal_orientations_wxyz[-1], scalar_first=True)
    assert (got.inv() * expected).magnitude() < 1e-3
    first = Rotation.from_quat(r.goal_orientations_wxyz[0], scalar_first=True)
    assert first.magnitude() < got.magnitude()  # the turn grows along the path
