"""The transcoder's Foxglove messages, written to an MCAP file and decoded as the app does."""

from __future__ import annotations

import base64
from pathlib import Path
from typing import Any

import foxglove
import numpy as np
import pytest

from services.viewer import views as v
from services.viewer.drivers.foxglove_sink import (
    CHANNELS,
    EXECUTED_CHUNK_POINTS,
    GRIPPER_REDRAW_M,
    FoxgloveViews,
)
from shared.abort_reasons import AbortReason
from shared.gripper import GripperGeometry
from shared.messages import (
    PlanResult,
    Pose,
    RobotState,
    RouteSummary,
    RoutingEvent,
    SceneAnnouncement,
    SimTruth,
    TactileFrame,
)
from shared.messages.robot import MotionStatus
from shared.testing import two_clip_scene
from shared.testing_foxglove import Received, read_mcap

T0 = 1_700_000_000_000_000_000
TOPICS = [c.topic for c in CHANNELS]


def _state(position: list[float], opening_m: float) -> RobotState:
    q = [np.cos(0.2), 0.0, 0.0, np.sin(0.2)]  # a yaw of 0.4 rad
    return RobotState(
        tcp=Pose.of(position, q), status=MotionStatus.MOVING, gripper_opening_m=opening_m
    )


def _export(tmp_path: Path, messages: list[Any]) -> tuple[dict[str, list[Received]], FoxgloveViews]:
    path = tmp_path / "views.mcap"
    context = foxglove.Context()
    writer = foxglove.open_mcap(str(path), context=context)
    views = FoxgloveViews(context)
    for i, msg in enumerate(messages):
        views.add(msg, T0 + i * 1_000_000)
    writer.close()
    return read_mcap(path, TOPICS), views


def test_the_scene_replaces_what_was_drawn_with_its_clips_and_obstacles(tmp_path: Path) -> None:
    scene = two_clip_scene()
    got, _ = _export(tmp_path, [SceneAnnouncement(scene=scene, route_id="r")])
    (update,) = (r.message for r in got["/scene"])
    assert [d["type"] for d in update["deletions"]] == ["ALL"]
    entities = {e["id"]: e for e in update["entities"]}
    assert set(entities) == {
        "clip1", "clip1.repulsive", "clip2", "clip2.repulsive",
        "obstacle1", "obstacle1.repulsive",
    }  # fmt: skip
    (cylinder,) = entities["clip1"]["cylinders"]
    x, y, z = scene.clips[0].position_m
    r = scene.clips[0].radius_m
    assert cylinder["pose"]["position"] == {"x": x, "y": y, "z": z / 2}
    assert cylinder["size"] == {"x": 2 * r, "y": 2 * r, "z": z}
    assert entities["clip1"]["frameId"] == v.WORLD


def test_robot_state_moves_tcp_and_draws_the_gripper_once_a_scene_says_its_size(
    tmp_path: Path,
) -> None:
    scene = two_clip_scene()
    opening = 0.01
    messages = [
        _state([0.4, 0.1, 0.2], opening),  # before the scene: no gripper geometry yet
        SceneAnnouncement(scene=scene, route_id="r"),
        _state([0.4, 0.1, 0.2], opening),
        _state([0.41, 0.1, 0.2], opening + GRIPPER_REDRAW_M / 2),  # too small to redraw
        _state([0.42, 0.1, 0.2], opening + 1.5 * GRIPPER_REDRAW_M),
    ]
    got, _ = _export(tmp_path, messages)
    tf = [r.message for r in got["/tf"]]
    assert len(tf) == 4
    assert (tf[0]["parentFrameId"], tf[0]["childFrameId"]) == (v.WORLD, v.TCP)
    assert tf[0]["translation"] == {"x": 0.4, "y": 0.1, "z": 0.2}
    assert tf[0]["rotation"] == pytest.approx(
        {"x": 0.0, "y": 0.0, "z": np.sin(0.2), "w": np.cos(0.2)}
    )
    drawn = [r.message["entities"][0] for r in got["/gripper"]]
    assert len(drawn) == 2
    gripper = drawn[1]
    assert (gripper["frameId"], gripper["frameLocked"]) == (v.TCP, True)
    wanted = v.gripper_bodies(GripperGeometry(), opening + 1.5 * GRIPPER_REDRAW_M)
    assert len(gripper["cubes"]) == len(wanted)
    for cube, (_, box) in zip(gripper["cubes"], wanted, strict=True):
        p = cube["pose"]["position"]
        assert (p["x"], p["y"], p["z"]) == pytest.approx(box.centre_m, abs=1e-15)
        s = cube["size"]
        assert (s["x"], s["y"], s["z"]) == pytest.approx(box.size_m, abs=1e-15)


def test_the_hose_is_a_line_through_the_truth_as_thick_as_the_cable(
    tmp_path: Path, rng: np.random.Generator
) -> None:
    scene = two_clip_scene()
    centreline = rng.normal(size=(9, 3))
    truth = SimTruth(
        sim_time_s=1.0,
        centreline_m=centreline,
        captured=(True, True),
        clip_forces_n=np.zeros((0, 3)),
    )
    got, _ = _export(tmp_path, [SceneAnnouncement(scene=scene, route_id="r"), truth])
    (line,) = got["/sim/hose"][0].message["entities"][0]["lines"]
    assert line["type"] == "LINE_STRIP"
    assert line["thickness"] == scene.cable.outer_diameter_m
    points = np.array([[p["x"], p["y"], p["z"]] for p in line["points"]])
    np.testing.assert_array_equal(points, centreline)


def test_the_tactile_frame_becomes_a_mono8_image(tmp_path: Path, rng: np.random.Generator) -> None:
    forces = rng.random((2, 5, 4))
    frame = TactileFrame(
        frame_seq=1,
        sensor_stamp_ns=1,
        forces_n=forces,
        counts=np.zeros((2, 5, 4), dtype=np.int32),
    )
    got, views = _export(tmp_path, [frame])
    (image,) = (r.message for r in got["/tactile/image"])
    expected = v.tactile_image(forces, views.tactile_full_scale_n, views.taxel_px)
    assert (image["height"], image["width"]) == expected.shape
    assert (image["encoding"], image["step"]) == ("mono8", expected.shape[1])
    assert base64.b64decode(image["data"]) == expected.tobytes()


def test_a_plan_draws_its_path_and_targets_and_an_abort_logs_an_error(tmp_path: Path) -> None:
    path = np.array([[0.3, 0.0, 0.2], [0.35, 0.01, 0.18]])
    plan = PlanResult(
        request_id=1,
        outcome="reached",
        steps_m=path,
        path_m=path,
        goal_positions_m=path,
        goal_orientations_wxyz=np.tile([1.0, 0, 0, 0], (2, 1)),
        target_m=np.array([0.35, 0.01, 0.18]),
        local_point_m=np.array([0.34, 0.0, 0.18]),
        ascending=False,
        plan_ms=1.0,
    )
    abort = RoutingEvent(kind="abort", to_state="aborted", step=5, detail="operator stop")
    got, _ = _export(tmp_path, [plan, abort])
    targets = {e["id"]: e for e in got["/plan/targets"][0].message["entities"]}
    assert set(targets) == {"O_T", "O_L"}  # no global point in this plan
    assert targets["O_T"]["spheres"][0]["pose"]["position"] == {"x": 0.35, "y": 0.01, "z": 0.18}
    assert [e["id"] for e in got["/path/planned"][0].message["entities"]] == ["planned", "steps"]
    (log,) = (r.message for r in got["/routing/log"])
    assert log["level"] == "ERROR"
    assert log["message"] == "step 5: abort: aborted (operator stop)"


def test_the_executed_path_goes_out_in_chunks_and_a_new_route_clears_it(tmp_path: Path) -> None:
    scene = two_clip_scene()
    path = tmp_path / "views.mcap"
    context = foxglove.Context()
    writer = foxglove.open_mcap(str(path), context=context)
    views = FoxgloveViews(context, executed_period_ns=0)
    views.add(SceneAnnouncement(scene=scene, route_id="r"), T0)
    n = EXECUTED_CHUNK_POINTS + 3
    for i in range(n):  # 2 mm apart: every state keeps its point
        views.add(_state([0.3 + 0.002 * i, 0.0, 0.2], 0.01), T0 + i + 1)
    views.add(SceneAnnouncement(scene=scene, route_id="r2"), T0 + n + 1)
    writer.close()
    updates = [r.message for r in read_mcap(path, ["/path/executed"])["/path/executed"]]
    assert [d["type"] for d in updates[0]["deletions"]] == ["ALL"]  # the first route starts
    assert updates[0]["entities"] == []
    last_of_route = updates[-2]
    assert [e["id"] for e in last_of_route["entities"]] == ["executed.1"]
    assert len(last_of_route["entities"][0]["lines"][0]["points"]) == 3  # points 100 … 102
    assert [e["id"] for e in updates[-3]["entities"]] == ["executed.0", "executed.1"]
    assert [d["type"] for d in updates[-1]["deletions"]] == ["ALL"]  # the next route starts


def test_a_route_summary_logs_how_the_route_ended(tmp_path: Path) -> None:
    common = {
        "collisions": 0,
        "max_bending_strain": 0.0,
        "steps": 7,
        "compute_s": 1.0,
        "motion_s": 2.0,
        "executed_path_m": np.zeros((2, 3)),
    }
    routed = RouteSummary(
        route_id="r1", outcome="routed", reason="routed", clips_inserted=(2, 3), **common
    )
    reason = f"{AbortReason.COLLISION}: pad0 touched clip 2"
    aborted = RouteSummary(
        route_id="r2",
        outcome="aborted",
        cause=AbortReason.COLLISION,
        reason=reason,
        clips_inserted=(),
        **common,
    )
    got, _ = _export(tmp_path, [routed, aborted])
    logs = [(r.message["level"], r.message["message"]) for r in got["/routing/log"]]
    assert logs == [
        ("INFO", "route r1 routed: clips inserted 2, 3"),
        ("ERROR", f"route r2 aborted: clips inserted none ({reason})"),
    ]
