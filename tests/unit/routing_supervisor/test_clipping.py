"""The scripted clipping skill's poses: approach above, insert before the clip, sweep
across it, y_E kept."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from services.routing_supervisor.clipping import ClippingParams, clipping_poses, grasp_before_m
from services.routing_supervisor.pose import TcpPose
from shared.gripper import GripperGeometry
from shared.scene import Clip

UP = np.array([0.0, 0.0, 1.0])


def clip_at(heading_rad: float) -> Clip:
    return Clip(position_m=(0.3, 0.1, 0.05), heading_rad=heading_rad, radius_m=0.01)


def level_pose(position: tuple[float, float, float], yaw_rad: float) -> TcpPose:
    return TcpPose.from_rotation(np.array(position), Rotation.from_euler("z", yaw_rad))


def test_approach_then_insert_along_the_clip_axis() -> None:
    clip = clip_at(0.0)
    current = level_pose((0.28, 0.1, 0.1), 0.05)
    params = ClippingParams(
        approach_height_m=0.03, press_depth_m=0.0, grasp_before_m=0.0, sweep_passes=0
    )
    steps = clipping_poses(clip, current, params)
    assert [s.name for s in steps] == ["approach", "insert"]
    approach, insert = steps[0].pose, steps[1].pose
    np.testing.assert_allclose(approach.position_m, [0.3, 0.1, 0.08])
    np.testing.assert_allclose(insert.position_m, [0.3, 0.1, 0.05])
    for pose in (approach, insert):
        np.testing.assert_allclose(pose.x_axis, [1.0, 0.0, 0.0], atol=1e-12)
        np.testing.assert_allclose(pose.z_axis, UP, atol=1e-12)
        np.testing.assert_allclose(pose.y_axis, [0.0, 1.0, 0.0], atol=1e-12)


def test_the_stretch_ahead_of_the_fingers_is_pressed_in_a_zig_zag() -> None:
    clip = clip_at(math.pi / 2)  # the clip's axis along +y
    current = level_pose((0.3, 0.05, 0.1), math.pi / 2)
    params = ClippingParams(
        approach_height_m=0.015,
        press_depth_m=0.01,
        grasp_before_m=0.024,
        sweep_m=0.004,
        sweep_passes=4,
    )
    steps = clipping_poses(clip, current, params)
    names = ["approach", "insert", "press 1", "press 2", "press 3", "press 4", "centre"]
    assert [s.name for s in steps] == names
    at = {s.name: s.pose.position_m for s in steps}
    # 24 mm of cable before the clip point along x_E (+y), then down to the clip's height.
    np.testing.assert_allclose(at["approach"], [0.3, 0.076, 0.065], atol=1e-12)
    np.testing.assert_allclose(at["insert"], [0.3, 0.076, 0.05], atol=1e-12)
    # Across the axis: y_E = z × x_E = −x here; first against it, then along it, 2.5 mm
    # lower each leg, and back on the axis 10 mm below the clip's height.
    np.testing.assert_allclose(at["press 1"], [0.304, 0.076, 0.0475], atol=1e-12)
    np.testing.assert_allclose(at["press 2"], [0.296, 0.076, 0.045], atol=1e-12)
    np.testing.assert_allclose(at["press 4"], [0.296, 0.076, 0.04], atol=1e-12)
    np.testing.assert_allclose(at["centre"], [0.3, 0.076, 0.04], atol=1e-12)
    # Held firmly on the way there, only at D once pressing into the clip.
    assert [s.loose for s in steps] == [False, False, True, True, True, True, True]
    for step in steps:
        np.testing.assert_allclose(step.pose.x_axis, [0.0, 1.0, 0.0], atol=1e-12)


def test_heading_flipped_to_keep_y_on_the_same_side() -> None:
    clip = clip_at(0.0)
    current = level_pose((0.32, 0.1, 0.1), math.pi - 0.1)  # sliding towards −x, y_E ≈ −y
    steps = clipping_poses(clip, current)
    for step in steps:
        np.testing.assert_allclose(step.pose.x_axis, [-1.0, 0.0, 0.0], atol=1e-12)
        assert float(step.pose.y_axis @ current.y_axis) > 0.9


@pytest.mark.parametrize("heading_deg", [-150.0, -60.0, 0.0, 35.0, 90.0, 170.0])
@pytest.mark.parametrize("yaw_deg", [-120.0, -10.0, 45.0, 100.0])
def test_any_heading_keeps_the_side(heading_deg: float, yaw_deg: float) -> None:
    clip = clip_at(math.radians(heading_deg))
    current = TcpPose.from_rotation(
        np.array([0.3, 0.1, 0.2]),
        Rotation.from_euler("zy", [math.radians(yaw_deg), 0.2]),  # pitched a little
    )
    insert = clipping_poses(clip, current)[-1].pose
    axis = np.array(clip.axis)
    assert abs(float(insert.x_axis @ axis)) == pytest.approx(1.0)
    np.testing.assert_allclose(insert.z_axis, UP, atol=1e-12)
    assert float(insert.y_axis @ current.y_axis) >= 0.0


def test_lift_first_when_below_the_approach_height() -> None:
    clip = clip_at(0.0)
    current = level_pose((0.25, 0.12, 0.06), 0.0)
    params = ClippingParams(approach_height_m=0.03, press_depth_m=0.002, sweep_passes=0)
    steps = clipping_poses(clip, current, params)
    assert [s.name for s in steps] == ["lift", "approach", "insert"]
    lift = steps[0].pose
    np.testing.assert_allclose(lift.position_m, [0.25, 0.12, 0.08])
    assert lift.isclose(TcpPose(lift.position_m, current.quat_wxyz))
    np.testing.assert_allclose(steps[2].pose.position_m, [0.27, 0.1, 0.048])
    no_lift = clipping_poses(clip, current, ClippingParams(lift_first=False, sweep_passes=0))
    assert [s.name for s in no_lift] == ["approach", "insert"]


def test_params_are_checked() -> None:
    with pytest.raises(ValueError, match="approach_height_m"):
        ClippingParams(approach_height_m=0.0)
    with pytest.raises(ValueError, match="press_depth_m"):
        ClippingParams(press_depth_m=-0.001)
    with pytest.raises(ValueError, match="grasp_before_m"):
        ClippingParams(grasp_before_m=math.nan)
    with pytest.raises(ValueError, match="sweep_m"):
        ClippingParams(sweep_m=-0.001)
    with pytest.raises(ValueError, match="sweep_passes"):
        ClippingParams(sweep_passes=-1)


def test_the_zig_zag_is_centred_away_from_where_the_cable_lay() -> None:
    clip = clip_at(0.0)  # axis +x, y_E = +y: "across" is +y
    params = ClippingParams(grasp_before_m=0.024, sweep_m=0.008, sweep_passes=2, sweep_bias_m=0.004)
    grasped_left = level_pose((0.27, 0.125, 0.05), 0.0)  # 25 mm to +y of the clip's axis
    steps = {s.name: s.pose.position_m for s in clipping_poses(clip, grasped_left, params)}
    # The held stretch is brought down beside the axis too, against its spring-back.
    np.testing.assert_allclose(steps["approach"], [0.276, 0.1 - 0.004, 0.065], atol=1e-12)
    np.testing.assert_allclose(steps["insert"], [0.276, 0.1 - 0.004, 0.05], atol=1e-12)
    np.testing.assert_allclose(steps["press 1"][:2], [0.276, 0.1 - 0.004 - 0.008], atol=1e-12)
    np.testing.assert_allclose(steps["press 2"][:2], [0.276, 0.1 - 0.004 + 0.008], atol=1e-12)
    np.testing.assert_allclose(steps["centre"][:2], [0.276, 0.1], atol=1e-12)  # on the axis
    grasped_right = level_pose((0.27, 0.075, 0.05), 0.0)
    right = {s.name: s.pose.position_m for s in clipping_poses(clip, grasped_right, params)}
    np.testing.assert_allclose(right["insert"][:2], [0.276, 0.1 + 0.004], atol=1e-12)
    np.testing.assert_allclose(right["press 1"][:2], [0.276, 0.1 + 0.004 - 0.008], atol=1e-12)


def test_the_grasp_point_keeps_the_fingers_front_edge_outside_the_clip() -> None:
    clip = Clip(position_m=(0.3, 0.1, 0.05), heading_rad=0.0, radius_m=0.015)
    gripper = GripperGeometry(finger_width_m=0.02, pad_length_m=0.024)
    # r_i + half the longer of finger and pad + the clearance
    assert grasp_before_m(clip, gripper, 0.005) == pytest.approx(0.015 + 0.012 + 0.005)
    assert grasp_before_m(clip, GripperGeometry()) == pytest.approx(0.03)
