"""The gripper's bodies against the solids: footprints per body, per solid height (exact)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.arrays import F64Array
from shared.footprint import (
    UPRIGHT,
    BodyStack,
    Lean,
    gaps_by_body_m,
    grow,
    leaning_reaches,
    lowest_bottoms,
    meet,
)
from shared.gripper import Block, GripperGeometry

# A gripper whose wrist is wider than its palm, so that each of fingers, palm and wrist
# can set a solid's grown core.
WIDE_WRIST = GripperGeometry(
    blocks=(
        Block(name="palm", bottom_m=0.05, top_m=0.08, half_x_m=0.015, half_y_m=0.045),
        Block(name="wrist", bottom_m=0.08, top_m=0.20, radius_m=0.06),
    )
)
Z_TCP = 0.10
R = 0.01


def _post(top_z_m: float) -> tuple[np.ndarray, np.ndarray]:
    return np.array([[0.3, 0.0, top_z_m]]), np.array([R])


def test_each_body_reaches_its_footprint_at_the_opening() -> None:
    g = GripperGeometry()
    stack = g.stack(0.01)
    assert stack.names == ("pads", "fingers", "palm", "housing", "wrist")
    np.testing.assert_allclose(stack.bottoms_m, [-0.008, -0.01, 0.05, 0.08, 0.182])
    np.testing.assert_allclose(stack.tops_m, [0.008, 0.05, 0.08, 0.182, 0.282])
    expected = [
        math.hypot(0.01, 0.005 + 0.003),  # a pad's outer corner
        math.hypot(0.01, 0.005 + 0.003 + 0.006),  # a finger's outer corner
        math.hypot(0.015, 0.045),  # the palm's corner: 4.74 cm
        0.0315,
        0.045,
    ]
    np.testing.assert_allclose(stack.reaches_m, expected, rtol=1e-12)
    assert g.reach_m == pytest.approx(expected[1])
    wide = g.stack(0.05)  # fully open: the fingers reach 2.5 cm + pad + finger across
    assert wide.reaches_m[1] == pytest.approx(math.hypot(0.01, 0.025 + 0.009))
    np.testing.assert_allclose(wide.reaches_m[2:], expected[2:])
    with pytest.raises(ValueError, match=r"opening_m must be in \[0, 0.05\]"):
        g.stack(0.06)


@pytest.mark.parametrize(
    ("top_z_m", "body", "section_m"),
    [
        (0.12, "fingers", R),  # apex 13 cm: below the palm's bottom (15 cm)
        (0.16, "palm", R),  # above the palm's bottom, below the wrist's (18 cm)
        (0.145, "palm", math.sqrt(R**2 - 0.005**2)),  # its cap pokes 5 mm past the palm's
        (0.19, "wrist", R),  # above the wrist's bottom
    ],
)
def test_a_solid_grows_by_the_reach_of_the_widest_body_it_meets(
    top_z_m: float, body: str, section_m: float
) -> None:
    stack = WIDE_WRIST.stack()
    b = stack.names.index(body)
    growth = grow(*_post(top_z_m), Z_TCP, stack)
    assert growth.cores_m[0] == pytest.approx(section_m + stack.reaches_m[b], abs=1e-12)
    assert stack.names[int(growth.governing[0])] == body
    fingers = R + WIDE_WRIST.reach_m  # at the fingers' bottom (9 cm) every post is rule A
    assert growth.extra_m[0] == pytest.approx(growth.cores_m[0] - fingers, abs=1e-12)
    # H: the solid's height above the gripper's lowest point (the fingertips, 1 cm down)
    assert growth.heights_m[0] == pytest.approx(top_z_m + R - (Z_TCP - 0.01), abs=1e-12)


def test_below_the_palm_a_solid_grows_by_the_fingers_alone() -> None:
    growth = grow(*_post(0.12), Z_TCP, GripperGeometry().stack())
    assert growth.cores_m[0] == pytest.approx(R + GripperGeometry().reach_m)
    assert growth.extra_m[0] == 0.0


def test_rules_a_b_c_per_body_at_its_own_height() -> None:
    stack = WIDE_WRIST.stack()  # bottoms: pads 9.2, fingers 9, palm 15, wrist 18 cm
    tops, radii = _post(0.145)  # cylinder to 14.5 cm, apex 15.5 cm
    height, section = meet(tops, radii, Z_TCP, stack)
    np.testing.assert_allclose(height[0], [0.155 - 0.092, 0.155 - 0.09, 0.005, 0.0], atol=1e-12)
    np.testing.assert_allclose(section[0], [R, R, math.sqrt(R**2 - 0.005**2), 0.0], atol=1e-12)
    # The TCP at 15 cm: pads and fingers reach down to the cylinder (A), palm and wrist
    # pass above the apex (C)
    height, section = meet(tops, radii, 0.15, stack)
    np.testing.assert_allclose(height[0], [0.155 - 0.142, 0.015, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(section[0], [R, R, 0.0, 0.0], atol=1e-12)
    # At 15.2 cm the pads' bottom (14.4 cm) is on the cylinder, the fingers' (14.2) too;
    # at 15.4 cm the fingers' bottom (14.4) is still below 14.5, the pads' (14.6) on the cap
    height, section = meet(tops, radii, 0.154, stack)
    np.testing.assert_allclose(height[0, :2], [0.155 - 0.146, 0.155 - 0.144], atol=1e-12)
    np.testing.assert_allclose(section[0, :2], [math.sqrt(R**2 - 0.001**2), R], atol=1e-12)
    growth = grow(tops, radii, 0.17, stack)  # every body above the apex: no field
    assert not growth.active[0]
    assert growth.cores_m[0] == 0.0
    assert int(growth.governing[0]) == -1


def test_each_body_has_its_own_gap_to_each_solid() -> None:
    stack = WIDE_WRIST.stack()
    tops, radii = _post(0.19)  # apex 20 cm: met by every body of a TCP at 10 cm
    tcp = np.array([[0.3, 0.065, Z_TCP]])  # 6.5 cm from the post's axis
    gaps = gaps_by_body_m(tcp, tops, radii, stack)[0, 0]
    np.testing.assert_allclose(gaps, 0.065 - R - stack.reaches_m, atol=1e-12)
    assert gaps[stack.names.index("palm")] > 0.0 > gaps[stack.names.index("wrist")]
    high = gaps_by_body_m(np.array([[0.3, 0.08, 0.165]]), tops, radii, stack)[0, 0]
    assert np.isinf(high[2:]).all()  # palm (21.5 cm) and wrist pass above the apex
    # the fingers' bottom at 15.5 cm meets the cylinder (rule A)
    assert high[1] == pytest.approx(0.08 - R - stack.reaches_m[1])


def test_a_point_gripper_is_the_paper() -> None:
    point = BodyStack.disc()
    tops, radii = _post(0.12)
    growth = grow(tops, radii, Z_TCP, point)
    assert growth.heights_m[0] == pytest.approx(0.12 + R - Z_TCP)
    assert growth.cores_m[0] == pytest.approx(R)
    assert growth.extra_m[0] == 0.0
    with pytest.raises(ValueError, match="one bottom, top and reach per body"):
        BodyStack(("a", "b"), np.zeros(1), np.ones(1), np.zeros(1))
    with pytest.raises(ValueError, match="margin_m must be finite"):
        point.widened(-0.001)


def test_a_pitched_gripper_leans_by_its_boxes_corner() -> None:
    """Pitched by θ about y_E, the palm box (1.5 × 4.5 cm half sizes) leans out along x_E
    by L·sin θ, L its top (8 cm): its corner then reaches |(1.5 + 8 sin θ, 4.5)| cm."""
    stack = GripperGeometry().stack()
    theta = math.radians(5.0)
    lean = Lean(math.sin(theta), 0.0)
    palm = stack.names.index("palm")
    tops, radii = np.array([[0.37, 0.0, 0.19]]), np.array([R])
    tcp = np.array([[0.3, 0.0, Z_TCP]])
    upright = gaps_by_body_m(tcp, tops, radii, stack)[0, 0, palm]
    leaning = gaps_by_body_m(tcp, tops, radii, stack, lean)[0, 0, palm]
    corner = math.hypot(0.015 + 0.08 * math.sin(theta), 0.045)
    assert upright == pytest.approx(0.07 - R - math.hypot(0.015, 0.045))
    assert leaning == pytest.approx(0.07 - R - corner)
    grown = grow(tops, radii, Z_TCP, stack, lean)
    assert grown.body_cores_m[0, palm] == pytest.approx(R + corner)
    # A low post meets only the palm's lowest part: L = (apex − z + ρ·sin θ)/cos θ
    low = grow(np.array([[0.37, 0.0, 0.145]]), np.array([R]), Z_TCP, stack, lean)
    rho = math.hypot(0.015, 0.045)
    reach_up = (0.155 - Z_TCP + rho * math.sin(theta)) / math.cos(theta)
    bottom = Z_TCP + 0.05 * math.cos(theta) - rho * math.sin(theta)
    section = math.sqrt(R**2 - (bottom - 0.145) ** 2)
    assert low.body_cores_m[0, palm] == pytest.approx(
        section + math.hypot(0.015 + reach_up * math.sin(theta), 0.045)
    )
    housing = stack.names.index("housing")  # a cylinder: ρ + L·sin θ
    tall = grow(np.array([[0.37, 0.0, 0.30]]), np.array([R]), Z_TCP, stack, lean)
    assert tall.body_cores_m[0, housing] == pytest.approx(R + 0.0315 + 0.182 * math.sin(theta))
    assert UPRIGHT.tilt_sin == 0.0
    with pytest.raises(ValueError, match="less than 90°"):
        Lean(0.8, 0.7)


def test_every_corner_of_a_turned_body_lies_within_its_leaning_reach(
    rng: np.random.Generator,
) -> None:
    g = GripperGeometry()
    stack = g.stack()
    boxes = {"palm": (0.015, 0.045, 0.05, 0.08), "fingers": (0.01, 0.014, -0.01, 0.05)}
    for _ in range(300):
        yaw, pitch, roll = rng.uniform(-np.pi, np.pi), *rng.uniform(-0.5, 0.5, size=2)
        rot = _rz(yaw) @ _ry(pitch) @ _rx(roll)
        x = rot[:2, 0] / np.linalg.norm(rot[:2, 0])
        z = rot[:2, 2]
        lean = Lean(abs(float(z @ x)), abs(float(z[1] * x[0] - z[0] * x[1])))
        for name, (hx, hy, lo, hi) in boxes.items():
            corners = np.array(
                [[sx * hx, sy * hy, h] for sx in (-1, 1) for sy in (-1, 1) for h in (lo, hi)]
            )
            moved = corners @ rot.T
            b = stack.names.index(name)
            heights = np.full(len(stack.names), max(abs(lo), hi))
            reach = leaning_reaches(stack, heights, lean)[b]
            assert np.linalg.norm(moved[:, :2], axis=1).max() <= reach + 1e-12, name
            lowest = lowest_bottoms(stack, lean)[b]
            assert moved[:, 2].min() >= lowest - 1e-12, name


def _rz(a: float) -> F64Array:
    return np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0, 0, 1]])


def _ry(a: float) -> F64Array:
    return np.array([[math.cos(a), 0.0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0.0, math.cos(a)]])


def _rx(a: float) -> F64Array:
    return np.array([[1, 0, 0], [0.0, math.cos(a), -math.sin(a)], [0.0, math.sin(a), math.cos(a)]])
