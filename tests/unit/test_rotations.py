"""shared.rotations against exact answers: known rotations, round trips, slerp midpoints."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared import rotations as rot

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
H = math.sqrt(0.5)


def about(axis: int, angle_rad: float) -> np.ndarray:
    """(w, x, y, z) of a turn by ``angle_rad`` about world axis 0, 1 or 2: (cos ½θ, sin ½θ·e)."""
    q = np.zeros(4)
    q[0] = math.cos(0.5 * angle_rad)
    q[1 + axis] = math.sin(0.5 * angle_rad)
    return q


def test_known_matrices() -> None:
    # 90° about z takes x to y and y to −x.
    np.testing.assert_allclose(
        rot.matrix(np.array([H, 0.0, 0.0, H])),
        [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
        atol=1e-15,
    )
    # 180° about x: y → −y, z → −z.
    np.testing.assert_allclose(
        rot.matrix(np.array([0.0, 1.0, 0.0, 0.0])), np.diag([1.0, -1.0, -1.0]), atol=1e-15
    )
    np.testing.assert_allclose(rot.matrix(IDENTITY), np.eye(3), atol=0.0)


def test_known_quaternions_from_matrices_have_w_non_negative() -> None:
    quarter_z = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(rot.from_matrix(quarter_z), [H, 0.0, 0.0, H], atol=1e-15)
    # −90° about y is (cos 45°, 0, −sin 45°, 0); its matrix sends x to +z.
    minus_y = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    np.testing.assert_allclose(rot.from_matrix(minus_y), [H, 0.0, -H, 0.0], atol=1e-15)
    # 270° about z is −90°: the w ≥ 0 form is (cos 45°, 0, 0, −sin 45°), not (−cos, 0, 0, sin).
    q = rot.from_matrix(rot.matrix(about(2, 1.5 * math.pi)))
    np.testing.assert_allclose(q, [H, 0.0, 0.0, -H], atol=1e-15)


def test_matrix_round_trip_of_a_stack(rng: np.random.Generator) -> None:
    q = rng.normal(size=(200, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q *= np.sign(q[:, :1])  # the w ≥ 0 representative
    back = rot.from_matrix(rot.matrix(q))
    np.testing.assert_allclose(back, q, atol=1e-14)
    m = rot.matrix(q)
    np.testing.assert_allclose(
        m @ np.swapaxes(m, 1, 2), np.broadcast_to(np.eye(3), m.shape), atol=1e-14
    )


def test_zyx_is_yaw_after_pitch_after_roll() -> None:
    yaw, pitch, roll = 0.7, -0.3, 0.2
    expected = rot.matrix(about(2, yaw)) @ rot.matrix(about(1, pitch)) @ rot.matrix(about(0, roll))
    np.testing.assert_allclose(
        rot.matrix(rot.from_zyx(np.array([yaw, pitch, roll]))), expected, atol=1e-15
    )
    np.testing.assert_allclose(rot.from_zyx(np.array([0.4, 0.0, 0.0])), about(2, 0.4), atol=1e-15)


def test_zyx_round_trip() -> None:
    angles = np.array([[0.7, -0.3, 0.2], [-3.0, 1.2, 3.1], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(rot.to_zyx(rot.from_zyx(angles)), angles, atol=1e-12)


def test_zyx_at_gimbal_lock_keeps_the_rotation_without_a_warning() -> None:
    q = rot.from_zyx(np.array([0.5, 0.5 * math.pi, 0.2]))
    angles = rot.to_zyx(q)  # warnings are errors in this suite
    assert angles[1] == pytest.approx(0.5 * math.pi, abs=1e-6)
    assert float(rot.angle_between(rot.from_zyx(angles), q)) < 1e-6


def test_angle_between() -> None:
    assert float(rot.angle_between(IDENTITY, about(0, 1.2))) == pytest.approx(1.2, abs=1e-15)
    # q and −q are one rotation; a 350° turn is 10° the other way.
    assert float(rot.angle_between(about(1, 0.3), -about(1, 0.3))) == pytest.approx(0.0, abs=1e-7)
    assert float(rot.angle_between(IDENTITY, about(2, math.radians(350)))) == pytest.approx(
        math.radians(10.0), abs=1e-12
    )
    stacked = rot.angle_between(np.stack([IDENTITY, IDENTITY]), np.stack([about(2, 0.1), IDENTITY]))
    np.testing.assert_allclose(stacked, [0.1, 0.0], atol=1e-15)


def test_slerp_midpoints_and_ends_about_one_axis() -> None:
    u = np.array([0.0, 0.25, 0.5, 1.0])
    out = rot.slerp(IDENTITY, about(2, 0.5 * math.pi), u)
    np.testing.assert_allclose(out, [about(2, f * 0.5 * math.pi) for f in u], atol=1e-15)


def test_slerp_midpoint_of_a_general_pair_is_half_the_turn(rng: np.random.Generator) -> None:
    q0, q1 = rng.normal(size=(2, 4))
    q0 /= np.linalg.norm(q0)
    q1 /= np.linalg.norm(q1)
    mid = rot.slerp(q0, q1, np.array(0.5))
    whole = float(rot.angle_between(q0, q1))
    assert float(rot.angle_between(q0, mid)) == pytest.approx(0.5 * whole, abs=1e-12)
    assert float(rot.angle_between(mid, q1)) == pytest.approx(0.5 * whole, abs=1e-12)
    # Shoemake's form for u = ½ on one hemisphere: (q0 + q1) / |q0 + q1|.
    q1s = q1 if float(q0 @ q1) >= 0 else -q1
    np.testing.assert_allclose(mid, (q0 + q1s) / np.linalg.norm(q0 + q1s), atol=1e-14)


def test_slerp_takes_the_short_way_and_stays_on_the_first_hemisphere() -> None:
    goal = -about(2, math.radians(10.0))  # the same rotation as +10°
    mid = rot.slerp(IDENTITY, goal, np.array(0.5))
    np.testing.assert_allclose(mid, about(2, math.radians(5.0)), atol=1e-15)
    start = -about(0, 0.4)  # a w < 0 start: the result keeps its sign
    out = rot.slerp(start, -about(0, 0.8), np.array([0.0, 0.5]))
    np.testing.assert_allclose(out, [-about(0, 0.4), -about(0, 0.6)], atol=1e-15)


def test_slerp_row_by_row() -> None:
    q0 = np.stack([IDENTITY, about(0, 0.2)])
    q1 = np.stack([about(1, 1.0), about(0, 1.0)])
    out = rot.slerp(q0, q1, np.array([0.5, 0.25]))
    np.testing.assert_allclose(out, [about(1, 0.5), about(0, 0.4)], atol=1e-15)


def test_slerp_pair_is_slerp_for_one_pair(rng: np.random.Generator) -> None:
    for _ in range(100):
        q0, q1 = rng.normal(size=(2, 4))
        u = float(rng.uniform())
        np.testing.assert_allclose(
            rot.slerp_pair(q0, q1, u),
            rot.slerp(q0 / np.linalg.norm(q0), q1 / np.linalg.norm(q1), np.array(u)),
            atol=1e-14,
        )
    np.testing.assert_allclose(rot.slerp_pair(IDENTITY, IDENTITY, 0.3), IDENTITY, atol=0.0)
    mid = rot.slerp_pair(IDENTITY, -about(2, math.radians(10.0)), 0.5)
    np.testing.assert_allclose(mid, about(2, math.radians(5.0)), atol=1e-15)
