"""When a path that stopped short of O_T is still a step to take (`near_target`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from services.routing_supervisor.near_target import near_enough, ring_slack_m
from shared.gripper import GripperGeometry
from shared.scene import load_scene

SCENE = load_scene(Path(__file__).resolve().parents[3] / "deploy" / "scenarios" / "config-1.yaml")
POST = np.array(SCENE.obstacles[0].top_m)
GRIPPER = GripperGeometry()
REACH = GRIPPER.reach_m
POST_RING = SCENE.obstacle_falloff_m(0) - SCENE.obstacles[0].radius_m - REACH
CLIP_RING = SCENE.planner.field.falloff_m - SCENE.clips[1].radius_m - REACH


def test_the_slack_is_the_widest_ring_holding_the_target() -> None:
    beside_post = POST + np.array([0.0, 0.031, -0.02])
    assert ring_slack_m(beside_post, SCENE, GRIPPER) == pytest.approx(POST_RING)
    far = np.array([0.40, 0.25, 0.10])
    assert ring_slack_m(far, SCENE, GRIPPER) == 0.0
    beside_clip = np.array(SCENE.clips[1].position_m) + np.array([0.0, 0.04, 0.0])
    assert ring_slack_m(beside_clip, SCENE, GRIPPER) == pytest.approx(CLIP_RING)
    assert ring_slack_m(beside_clip, SCENE, GRIPPER, approach_clip=1) == 0.0  # its bump is dropped


def test_a_path_ending_inside_the_ring_that_holds_o_t_is_taken() -> None:
    # O_T 4 cm from clip 3 (not the one approached): its 1.6 cm ring holds it.
    target = np.array(SCENE.clips[2].position_m) + np.array([0.0, 0.04, 0.0])
    start = target - np.array([0.03, 0.0, 0.0])  # 3 cm away: 30 % of it is 9 mm
    assert 3.0 * SCENE.planner.field.tolerance_m < CLIP_RING
    pushed = target + np.array([0.0, 0.9 * CLIP_RING, 0.0])
    assert near_enough(target, start, pushed, SCENE, GRIPPER)
    beyond = target + np.array([0.0, 1.1 * CLIP_RING, 0.0])
    assert not near_enough(target, start, beyond, SCENE, GRIPPER)


def test_far_from_any_solid_only_the_fraction_of_the_way_counts() -> None:
    target = np.array([0.40, 0.25, 0.10])
    start = target - np.array([0.05, 0.0, 0.0])
    assert near_enough(target, start, target + np.array([0.0, 0.014, 0.0]), SCENE, GRIPPER)
    assert not near_enough(target, start, target + np.array([0.0, 0.016, 0.0]), SCENE, GRIPPER)


def test_a_path_that_did_not_get_closer_or_is_missing_is_not_taken() -> None:
    target = POST + np.array([0.0, 0.031, -0.02])
    start = target - np.array([0.004, 0.0, 0.0])
    assert not near_enough(target, start, start, SCENE, GRIPPER)  # missed == wanted
    assert not near_enough(target, start, None, SCENE, GRIPPER)


def test_beside_a_tall_post_the_region_reaches_as_far_past_the_palms_core() -> None:
    """The same post made taller than the palm's bottom: O_T at the palm's core edge, past
    the post's own d_h, still lies in its region (d_h measured from the grown core), and the
    ring keeps its width."""
    data = SCENE.model_dump(mode="json")
    data["obstacles"][0]["top_m"][2] = 0.17  # the tube at 10 cm: the palm's bottom at 15
    tall = type(SCENE).model_validate(data)
    d_h, r = tall.obstacle_falloff_m(0), tall.obstacles[0].radius_m
    edge = r + GRIPPER.palm.reach_m + 0.001
    assert edge > d_h
    target = POST + np.array([0.0, edge, 0.0])
    target[2] = 0.10
    assert ring_slack_m(target, tall, GRIPPER) == pytest.approx(d_h - r - REACH)
    assert ring_slack_m(target, SCENE, GRIPPER) == 0.0  # the short post's region ends at d_h
