"""The whole gripper in the field: cores grown per body, the ring moved out, the TCP pushed
aside past a tall solid, and the clearance held for every body (docs/gripper-in-the-field.md)."""

from __future__ import annotations

import numpy as np
import pytest

from services.field_planner import Obstruction, build_field, plan_step
from services.field_planner.clearance import body_gaps_m
from shared.footprint import BodyStack
from shared.gripper import GripperGeometry
from shared.params import FieldParams

from .scenes import IDENTITY

GRIPPER = GripperGeometry()
STACK = GRIPPER.stack()
FINGERS = GRIPPER.reach_m
PALM = GRIPPER.palm.reach_m
MARGIN_M = 0.001  # plan_step's core margin (`plan._CORE_MARGIN_M`)
TCP = np.array([0.0, 0.0, 0.10])
R = 0.012
SHORT_TOP_M = 0.11  # apex 12.2 cm: below the palm's bottom (15 cm above a TCP at 10 cm)
TALL_TOP_M = 0.16  # apex 17.2 cm: above it


def _post(top_z_m: float, y_m: float = 0.025, falloff_m: float | None = None) -> Obstruction:
    return Obstruction(np.array([0.06, y_m, top_z_m]), R, falloff_m)


def test_a_tall_solid_grows_by_the_palm_and_its_ring_moves_out_by_as_much() -> None:
    d_h = 0.05
    target = np.array([0.1, 0.0, 0.09])  # descending: judged at 9 cm, the palm at 14
    short, tall = _post(SHORT_TOP_M), _post(TALL_TOP_M)
    field = build_field(TCP, target, [short, tall], FieldParams(falloff_m=d_h), STACK)
    bumps = field.bumps
    np.testing.assert_allclose(bumps.cores_m, [R + FINGERS, R + PALM], rtol=1e-12)
    extra = (R + PALM) - (R + FINGERS)
    np.testing.assert_allclose(bumps.falloffs_m, [d_h, d_h + extra], rtol=1e-12)
    ring = bumps.falloffs_m - bumps.cores_m
    assert ring[0] == pytest.approx(ring[1])  # the width d_h − r − ρ_fingers the scene chose
    low = 0.09 + GRIPPER.finger_bottom_m  # the fingertips, 1 cm under the TCP
    np.testing.assert_allclose(bumps.heights_m, [SHORT_TOP_M + R - low, TALL_TOP_M + R - low])
    palm = STACK.names.index("palm")
    assert np.isnan(field.body_cores_m[0, palm])  # the palm passes above the short post
    assert field.body_cores_m[1, palm] == pytest.approx(R + PALM)


def test_a_falloff_inside_the_palms_core_is_measured_from_it() -> None:
    """d_h = 3.5 cm is less than the tall post's grown core (5.9 cm): the region starts there."""
    d_h = 0.035
    field = build_field(TCP, np.array([0.1, 0.0, 0.1]), [_post(TALL_TOP_M)], FieldParams(), STACK)
    assert field.bumps.reach_m > 0.0  # the default d_h works too
    field = build_field(
        TCP, np.array([0.1, 0.0, 0.1]), [_post(TALL_TOP_M, falloff_m=d_h)], FieldParams(), STACK
    )
    assert float(field.bumps.falloffs_m[0]) == pytest.approx(d_h + PALM - FINGERS)
    assert float(field.bumps.falloffs_m[0] - field.bumps.cores_m[0]) == pytest.approx(
        d_h - R - FINGERS
    )
    with pytest.raises(ValueError, match=r"plus the reach of the gripper's fingers"):
        build_field(
            TCP,
            np.array([0.1, 0.0, 0.1]),
            [_post(TALL_TOP_M, falloff_m=R + FINGERS)],
            FieldParams(),
            STACK,
        )


def _plan(post: Obstruction) -> tuple[np.ndarray, float, np.ndarray, np.ndarray]:
    r = plan_step(TCP, IDENTITY, 0.06, None, [post], FieldParams(), GRIPPER)
    return r.target_m, r.clearance_m, r.path_m, r.goal_positions_m


def test_beside_a_tall_solid_the_tcp_is_pushed_aside_and_the_palm_kept_clear() -> None:
    """The cable runs 1.3 cm from a post 7 cm taller than it: the fingers pass it 2 mm off the
    cable, the palm (4.7 cm from the axis) would not; O_T moves out of the palm's core, and
    the TCP with it."""
    tall = _post(TALL_TOP_M)
    target, clearance, path, goals = _plan(tall)
    core = R + PALM + MARGIN_M
    assert float(np.linalg.norm(target[:2] - tall.top_m[:2])) == pytest.approx(core)
    assert target[1] == pytest.approx(0.025 - core)  # straight across, away from the post
    assert clearance >= 0.0
    gaps = body_gaps_m(path, [tall], STACK)[:, 0, :]
    assert gaps.min() >= 0.0  # every body, every point
    palm = STACK.names.index("palm")
    assert clearance == pytest.approx(gaps.min())
    assert int(np.argmin(gaps.min(axis=0))) == palm  # the palm is the body nearest the post
    assert goals[-1][1] < -0.03  # the TCP ends more than 3 cm aside

    short_target, short_clearance, short_path, _ = _plan(_post(SHORT_TOP_M))
    assert short_target[1] == pytest.approx(0.025 - (R + FINGERS + MARGIN_M))
    assert short_clearance >= 0.0
    # Where the fingers alone would go, the palm runs into the tall post.
    assert body_gaps_m(short_path, [tall], STACK)[:, 0, palm].min() < 0.0


def test_the_clearance_is_the_nearest_body_of_the_whole_stack() -> None:
    tall = _post(TALL_TOP_M)
    points = np.array([[0.06, -0.02, 0.10], [0.06, -0.05, 0.10], [0.06, -0.02, 0.20]])
    gaps = body_gaps_m(points, [tall], STACK)[:, 0, :]
    distance = np.array([0.045, 0.075, 0.045])
    fingers, palm = STACK.names.index("fingers"), STACK.names.index("palm")
    np.testing.assert_allclose(gaps[:2, fingers], distance[:2] - R - FINGERS)
    np.testing.assert_allclose(gaps[:2, palm], distance[:2] - R - PALM)
    assert gaps[0].min() == gaps[0, palm] < 0.0 < gaps[1].min()
    assert np.isinf(gaps[2, palm])  # at 20 cm the palm (25 cm) is above the apex (17.2)
    # a point gripper (the paper) sees only the solid itself
    point = body_gaps_m(points[:1], [tall], BodyStack.disc())
    assert float(point[0, 0, 0]) == pytest.approx(0.045 - R)


def test_a_pitched_gripper_keeps_farther_by_its_leaning_palm() -> None:
    """Pitched 5° about y_E (the fingers along a sagging cable), the palm's top leans out
    along x_E by 8 cm·sin 5° = 7 mm: its corner reaches |(1.5 + 0.7, 4.5)| cm, 2.7 mm
    farther than upright, and O_T keeps that much farther from the tall post."""
    theta = np.radians(5.0)
    pitched = np.array([np.cos(theta / 2), 0.0, np.sin(theta / 2), 0.0])
    start = TCP - np.array([0.04, 0.0, 0.0])
    post = Obstruction(np.array([0.06, 0.03, TALL_TOP_M]), R)  # O_L 3 cm beside it
    kept = []
    for q in (IDENTITY, pitched):
        r = plan_step(start, q, 0.1, None, [post], FieldParams(), GRIPPER)
        assert r.clearance_m >= 0.0
        kept.append(float(np.linalg.norm(r.target_m[:2] - post.top_m[:2])))
    corner = np.hypot(0.015 + 0.08 * np.sin(theta), 0.045)
    assert kept[0] == pytest.approx(R + PALM + MARGIN_M)
    assert kept[1] == pytest.approx(R + corner + MARGIN_M)


def test_the_lean_of_a_step_is_read_off_the_poses_and_the_cables_pitch() -> None:
    from services.field_planner.plan import lean_of_step
    from shared.curve import CableCurve
    from shared.rotations import matrix as quat_axes

    yaw = 0.5
    turned = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    pitch = 0.1  # Q_G pitched about its y axis
    q_g = np.array(
        [
            np.cos(pitch / 2) * np.cos(yaw / 2),
            -np.sin(pitch / 2) * np.sin(yaw / 2),
            np.sin(pitch / 2) * np.cos(yaw / 2),
            np.cos(pitch / 2) * np.sin(yaw / 2),
        ]
    )
    lean = lean_of_step(quat_axes(turned), q_g, None, None, None)
    assert lean.pitch_sin == pytest.approx(np.sin(pitch))
    assert lean.roll_sin == pytest.approx(0.0, abs=1e-12)
    s = np.linspace(0.0, 0.2, 41)
    sag = CableCurve(np.column_stack([s, np.zeros_like(s), 0.1 - 0.5 * (s - 0.1) ** 2]))
    along = lean_of_step(quat_axes(IDENTITY), IDENTITY, sag, 0.15, 0.05)  # either order
    steepest = 0.05 / np.hypot(1.0, 0.05)  # the parabola's slope 0.05 at x = 0.05, 0.15
    assert along.pitch_sin == pytest.approx(steepest, rel=1e-2)  # arc ≈ x within 0.1 %
    assert along.roll_sin == 0.0
