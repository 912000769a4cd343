"""O_L, O_G and O_T; input checks of plan_step."""

from __future__ import annotations

import math

import numpy as np
import pytest

from services.field_planner import plan_step
from services.field_planner.attractive import mu_rule
from services.field_planner.target import find_target
from shared.curve import CableCurve
from shared.gripper import GripperGeometry
from shared.params import FieldParams

from .scenes import IDENTITY, START, quat_z

GRIPPER = GripperGeometry()


def _arc_curve() -> CableCurve:
    """A cable leaving the TCP along +x, bending to +y and dipping 3 cm over 25 cm."""
    s = np.linspace(0.0, 0.25, 26)
    return CableCurve(np.column_stack([s, 0.8 * s**2, 0.10 - 0.12 * s]))


def test_local_point_is_lookahead_along_the_tcp_x_axis() -> None:
    q = quat_z(math.radians(30))
    t = find_target(START, np.array([math.cos(0.5236), math.sin(0.5236), 0]), 0.05, None, 0, 1, 1)
    np.testing.assert_allclose(
        t.local_m, START + 0.05 * np.array([math.sqrt(3) / 2, 0.5, 0]), atol=1e-5
    )
    r = plan_step(START, q, 0.05, None, [], FieldParams(), GRIPPER)
    np.testing.assert_allclose(r.local_point_m, t.local_m, atol=1e-5)
    np.testing.assert_allclose(r.target_m[:2], t.local_m[:2], atol=1e-5)  # no curve: O_T = O_L
    assert r.global_point_m is None


def test_global_point_is_on_the_curve_at_lookahead_along_x() -> None:
    curve = _arc_curve()
    t = find_target(START, np.array([1.0, 0, 0]), 0.08, curve, 0.0, 0.5, 0.5)
    assert t.global_m is not None
    assert t.global_m[0] == pytest.approx(0.08, abs=1e-7)
    np.testing.assert_allclose(t.global_m, curve.point(t.global_arc_m or 0.0))
    assert not t.global_at_curve_end
    np.testing.assert_allclose(t.target_m, (t.local_m + t.global_m) / 2)


@pytest.mark.parametrize(("w_l", "w_g"), [(1.0, 0.0), (0.0, 1.0), (0.3, 0.7)])
def test_weights_select_local_or_global_point(w_l: float, w_g: float) -> None:
    curve = _arc_curve()
    params = FieldParams(w_local=w_l, w_global=w_g)
    r = plan_step(START, IDENTITY, 0.08, curve, [], params, GRIPPER)
    assert r.global_point_m is not None
    blend = (w_l * r.local_point_m + w_g * r.global_point_m) / (w_l + w_g)
    np.testing.assert_allclose(r.target_m[:2], blend[:2], atol=1e-12)
    assert r.target_m[2] == pytest.approx(mu_rule(blend[2], START[2], params.mu_m))
    if w_g == 0:
        np.testing.assert_allclose(r.target_m[:2], r.local_point_m[:2], atol=1e-12)
    if w_l == 0:
        np.testing.assert_allclose(r.target_m, r.global_point_m, atol=1e-12)


def test_curve_ending_before_lookahead_uses_its_end() -> None:
    curve = CableCurve(np.column_stack([np.linspace(0, 0.04, 5), np.zeros(5), np.full(5, 0.1)]))
    t = find_target(START, np.array([1.0, 0, 0]), 0.08, curve, 0.0, 0.5, 0.5)
    assert t.global_at_curve_end
    assert t.global_m is not None
    np.testing.assert_allclose(t.global_m, [0.04, 0.0, 0.1], atol=1e-12)
    r = plan_step(START, IDENTITY, 0.08, curve, [], FieldParams(), GRIPPER)
    assert r.global_at_curve_end


@pytest.mark.parametrize(
    ("position", "quat", "lookahead", "match"),
    [
        (np.array([0.0, np.nan, 0.1]), IDENTITY, 0.05, "tcp_position_m"),
        (START, np.zeros(4), 0.05, "tcp_orientation"),
        (START, np.array([1.0, 0, 0, np.inf]), 0.05, "tcp_orientation"),
        (START, IDENTITY, 0.0, "lookahead_m"),
        (START, IDENTITY, -0.02, "lookahead_m"),
        (START, IDENTITY, float("nan"), "lookahead_m"),
        (np.zeros(2), IDENTITY, 0.05, "tcp_position_m"),
    ],
)
def test_plan_step_rejects_bad_input(
    position: np.ndarray, quat: np.ndarray, lookahead: float, match: str
) -> None:
    with pytest.raises(ValueError, match=match):
        plan_step(position, quat, lookahead, None, [], FieldParams(), GRIPPER)
