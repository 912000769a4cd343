"""The views' shapes against the scene, the gripper and the taxels they come from, exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from services.viewer import views as v
from shared.gripper import GripperGeometry
from shared.scene import parse_scene
from shared.testing import two_clip_scene, two_clip_scene_data


def _by_id(entities: tuple[v.Entity, ...]) -> dict[str, v.Entity]:
    return {e.id: e for e in entities}


def test_a_clip_is_a_cylinder_of_its_radius_standing_under_its_point() -> None:
    scene = two_clip_scene()
    got = _by_id(v.scene_entities(scene))
    for i, clip in enumerate(scene.clips):
        (cylinder,) = got[f"clip{i + 1}"].cylinders
        x, y, z = clip.position_m
        assert cylinder.centre_m == (x, y, z / 2)
        assert cylinder.diameter_m == 2 * clip.radius_m
        assert cylinder.height_m == z
        assert got[f"clip{i + 1}"].frame == v.WORLD


def test_a_clip_axis_runs_along_its_heading_over_the_held_length() -> None:
    data = two_clip_scene_data()
    data["clips"][0]["heading_rad"] = math.pi / 6  # type: ignore[index]
    scene = parse_scene(data)
    (axis,) = _by_id(v.scene_entities(scene))["clip1"].lines
    start, end = axis.points_m
    clip = scene.clips[0]
    np.testing.assert_allclose((start + end) / 2, clip.position_m, atol=1e-15)
    np.testing.assert_allclose(end - start, clip.held_length_m * np.array(clip.axis), atol=1e-15)


def test_repulsive_regions_are_closed_circles_of_radius_d_h_at_the_top() -> None:
    scene = two_clip_scene()
    got = _by_id(v.scene_entities(scene))
    tops = {"clip1": (scene.clips[0].position_m, scene.planner.field.falloff_m)}
    tops["obstacle1"] = (scene.obstacles[0].top_m, scene.obstacle_falloff_m(0))
    for name, (top, d_h) in tops.items():
        (ring,) = got[f"{name}.repulsive"].lines
        pts = ring.points_m
        assert len(pts) == v.CIRCLE_SEGMENTS + 1
        np.testing.assert_allclose(pts[0], pts[-1], atol=1e-15)
        radii = np.hypot(pts[:, 0] - top[0], pts[:, 1] - top[1])
        np.testing.assert_allclose(radii, d_h, rtol=1e-12)
        np.testing.assert_array_equal(pts[:, 2], top[2])


def test_an_obstacle_is_its_vertical_cylinder_and_a_board_level_one_stays_visible() -> None:
    scene = two_clip_scene()
    (cylinder,) = _by_id(v.scene_entities(scene))["obstacle1"].cylinders
    ob = scene.obstacles[0]
    assert cylinder.centre_m == (ob.top_m[0], ob.top_m[1], ob.top_m[2] / 2)
    assert (cylinder.diameter_m, cylinder.height_m) == (2 * ob.radius_m, ob.top_m[2])
    flat = v.standing_cylinder((0.1, 0.2, 0.0), 0.01, v.CLIP_RGBA)
    assert flat.height_m == v.MIN_HEIGHT_M
    assert flat.centre_m == (0.1, 0.2, v.MIN_HEIGHT_M / 2)


def test_pads_face_each_other_an_opening_apart_with_their_fingers_behind() -> None:
    g = GripperGeometry(pad_thickness_m=0.003, finger_thickness_m=0.006)
    bodies = dict(v.gripper_bodies(g, 0.012))
    pad0, pad1 = bodies["pad0"], bodies["pad1"]
    assert pad0.centre_m[1] < 0 < pad1.centre_m[1]  # pad 0 on −y of {E}
    inner0 = pad0.centre_m[1] + pad0.size_m[1] / 2
    inner1 = pad1.centre_m[1] - pad1.size_m[1] / 2
    assert inner1 - inner0 == pytest.approx(0.012, abs=1e-15)
    assert pad0.size_m == (g.pad_length_m, g.pad_thickness_m, g.pad_height_m)
    assert pad0.centre_m[0] == pad0.centre_m[2] == 0.0  # the TCP at the pads' centre
    for k, pad in ((0, pad0), (1, pad1)):
        finger = bodies[f"finger{k}"]
        side = -1 if k == 0 else 1
        pad_outer = pad.centre_m[1] + side * pad.size_m[1] / 2
        finger_inner = finger.centre_m[1] - side * finger.size_m[1] / 2
        assert finger_inner == pytest.approx(pad_outer, abs=1e-15)
        assert finger.size_m[:2] == (g.finger_width_m, g.finger_thickness_m)
        bottom = finger.centre_m[2] - finger.size_m[2] / 2
        top = finger.centre_m[2] + finger.size_m[2] / 2
        assert bottom == pytest.approx(g.finger_bottom_m, abs=1e-15)
        assert top == pytest.approx(g.palm.bottom_m, abs=1e-15)
    for block in g.blocks:  # the palm and the housing are boxes, the wrist a cylinder
        drawn = bodies.get(block.name) or dict(v.gripper_cylinders(g))[block.name]
        low = drawn.centre_m[2] - 0.5 * (
            drawn.size_m[2] if isinstance(drawn, v.Box) else drawn.height_m
        )
        assert low == pytest.approx(block.bottom_m, abs=1e-15)
    entity = v.gripper_entity(g, 0.012)
    boxes = len(g.blocks) - len(entity.cylinders)
    assert (entity.frame, entity.frame_locked, len(entity.boxes)) == (v.TCP, True, 4 + boxes)
    with pytest.raises(ValueError, match="opening_m"):
        v.gripper_bodies(g, -0.001)


def test_the_tactile_image_puts_each_taxel_in_its_own_block() -> None:
    px = 3
    forces = np.zeros((2, 5, 4))
    forces[1, 4, 3] = 2.0  # pad 1, front column, wrist row: full scale
    forces[0, 0, 0] = 1.0  # pad 0, rear column, fingertip row: half scale
    forces[0, 2, 1] = 9.0  # beyond full scale: clipped to white
    forces[1, 0, 0] = -0.5  # below zero: black
    image = v.tactile_image(forces, 2.0, px)
    assert image.shape == (4 * px, 11 * px)
    assert image.dtype == np.uint8

    def block(row: int, col: int) -> np.ndarray:
        return image[row * px : (row + 1) * px, col * px : (col + 1) * px]

    assert np.all(block(0, 6 + 4) == 255)  # wrist row on top, pad 1 right of the gap
    assert np.all(block(3, 0) == 128)  # rint(127.5)
    assert np.all(block(2, 2) == 255)
    assert np.all(block(3, 6) == 0)
    assert np.all(image[:, 5 * px : 6 * px] == 0)  # the gap
    assert int(image.astype(np.int64).sum()) == (2 * 255 + 128) * px * px


@pytest.mark.parametrize(
    ("forces", "full_scale", "px", "match"),
    [
        (np.zeros((2, 4, 5)), 1.0, 4, "shape"),
        (np.zeros((2, 5, 4)), 0.0, 4, "full_scale_n"),
        (np.zeros((2, 5, 4)), 1.0, 0, "taxel_px"),
    ],
)
def test_a_bad_tactile_image_request_is_refused(
    forces: np.ndarray, full_scale: float, px: int, match: str
) -> None:
    with pytest.raises(ValueError, match=match):
        v.tactile_image(forces, full_scale, px)


def test_the_path_trace_keeps_a_point_per_spacing_and_draws_per_period() -> None:
    trace = v.PathTrace(spacing_m=0.001, period_ns=100, chunk_points=10)
    assert list(trace.add([0.0, 0.0, 0.0], 0)) == [0]
    np.testing.assert_array_equal(trace.chunk(0), [[0, 0, 0]])
    assert list(trace.add([0.0005, 0.0, 0.0], 50)) == []  # too close and too soon
    assert list(trace.add([0.002, 0.0, 0.0], 99)) == []  # kept, but not yet due
    assert list(trace.add([0.0025, 0.0, 0.0], 100)) == [0]
    np.testing.assert_array_equal(trace.chunk(0), [[0, 0, 0], [0.002, 0, 0]])
    trace.clear()
    assert list(trace.add([1.0, 0.0, 0.0], 101)) == [0]
    np.testing.assert_array_equal(trace.chunk(0), [[1.0, 0, 0]])


def test_the_path_trace_redraws_only_the_chunks_that_changed() -> None:
    trace = v.PathTrace(spacing_m=0.001, period_ns=1, chunk_points=10)
    for i in range(10):  # 10 points: chunk 0 holds 0 … 9, not yet full
        trace.add([0.002 * i, 0.0, 0.0], i)
    assert trace.n_chunks() == 1
    assert list(trace.add([0.020, 0.0, 0.0], 10)) == [0]  # point 10 closes chunk 0
    assert list(trace.add([0.022, 0.0, 0.0], 11)) == [0, 1]  # 0 was open at the last draw
    assert list(trace.add([0.024, 0.0, 0.0], 12)) == [1]
    chunks = [trace.chunk(k) for k in range(trace.n_chunks())]
    assert [len(c) for c in chunks] == [11, 3]
    np.testing.assert_array_equal(chunks[0][-1], chunks[1][0])  # they join
    np.testing.assert_array_equal(np.concatenate([chunks[0], chunks[1][1:]]), trace.points)
    with pytest.raises(ValueError, match="chunk_points"):
        v.PathTrace(0.001, 1, 0)


def test_targets_are_spheres_where_the_planner_put_them() -> None:
    got = _by_id(v.target_entities({"O_T": np.array([0.1, 0.2, 0.3]), "O_G": None}))
    assert set(got) == {"O_T"}
    (sphere,) = got["O_T"].spheres
    assert sphere.centre_m == (0.1, 0.2, 0.3)
    assert sphere.diameter_m == v.TARGET_DIAMETER_M


def test_routing_lines_and_their_severity() -> None:
    assert v.event_line("transition", "sense", "align", 3, "") == "step 3: sense → align"
    assert v.event_line("abort", "", "aborted", 4, "stop") == "step 4: abort: aborted (stop)"
    assert v.event_severity("abort") is v.Severity.ERROR
    assert v.event_severity("transition") is v.Severity.INFO
    assert v.summary_line("r1", "routed", (2, 3), "") == (
        "route r1 routed: clips inserted 2, 3",
        v.Severity.INFO,
    )
    text, severity = v.summary_line("r1", "aborted", (), "collision")
    assert (text, severity) == (
        "route r1 aborted: clips inserted none (collision)",
        v.Severity.ERROR,
    )
