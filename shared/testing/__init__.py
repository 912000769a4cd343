"""Test doubles and example data shared by the test suites (never used in production).

Free ports for test servers: `shared.deployment.launcher.free_port`.
"""

from __future__ import annotations

import numpy as np

from shared.gripper import GripperGeometry
from shared.messages import (
    CableShape,
    CollisionEvent,
    Empty,
    ErrorReply,
    GripperCommand,
    Health,
    LocalShapeEstimate,
    Message,
    MotionKeepAlive,
    MotionOutcome,
    MotionRequest,
    PlanRequest,
    PlanResult,
    Pose,
    RobotState,
    RouteStart,
    RouteSummary,
    RoutingEvent,
    RoutingStatus,
    SceneAnnouncement,
    ShapeRequest,
    SimCommand,
    SimContact,
    SimDisturbance,
    SimEvent,
    SimFaults,
    SimPadForces,
    SimRobotState,
    SimTruth,
    StopCommand,
    StreamFaults,
    TactileFrame,
    TactileRaw,
)
from shared.messages.codes import ErrorCode, OutcomeCause, SolidKind
from shared.messages.robot import CommandStatus, MotionStatus
from shared.params import FieldParams
from shared.scene import Scene, parse_scene

PAPER_CABLE = {
    "length_m": 0.73,
    "mass_kg": 0.018,
    "outer_diameter_m": 0.008,
    "inner_diameter_m": 0.006,
    "youngs_modulus_pa": 1.0e9,
    "poisson_ratio": 0.4,
}


def two_clip_scene_data() -> dict[str, object]:
    """A minimal valid scene as plain data (tests mutate copies of it)."""
    return {
        "name": "two-clips",
        "cable": dict(PAPER_CABLE),
        "clips": [
            {
                "position_m": [0.3, 0.0, 0.1],
                "heading_rad": 0.0,
                "arc_to_next_m": 0.6,
                "radius_m": 0.015,
            },
            {"position_m": [0.8, 0.0, 0.1], "heading_rad": 0.0, "radius_m": 0.015},
        ],
        "obstacles": [{"top_m": [0.55, 0.15, 0.12], "radius_m": 0.02}],
    }


def two_clip_scene() -> Scene:
    """The minimal valid scene."""
    return parse_scene(two_clip_scene_data())


def example_messages(rng: np.random.Generator) -> list[Message]:
    """One valid instance of every message type, with random arrays."""
    pose = Pose.of(rng.normal(size=3), [np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)])
    scene = two_clip_scene()
    path = rng.normal(size=(7, 3))
    quats = np.tile([1.0, 0.0, 0.0, 0.0], (7, 1))
    counts = rng.integers(0, 4096, size=(2, 5, 4)).astype(np.int32)
    return [
        TactileRaw(frame_seq=3, sensor_stamp_ns=10, counts=counts),
        TactileFrame(
            frame_seq=3, sensor_stamp_ns=10, forces_n=rng.random((2, 5, 4)), counts=counts
        ),
        RobotState(
            tcp=pose,
            joints_rad=rng.normal(size=6),
            status=MotionStatus.MOVING,
            gripper_opening_m=0.01,
            motion_id=4,
        ),
        MotionRequest(
            motion_id=4,
            positions_m=path,
            orientations_wxyz=quats,
            speed_limit_m_s=0.15,
            data_stamp_ns=99,
            tactile_seq=12,
        ),
        MotionKeepAlive(motion_id=4),
        MotionOutcome(
            command_id=4,
            kind="motion",
            status=CommandStatus.COMPLETED,
            cause=OutcomeCause.COMPLETED,
            travelled_m=0.05,
            final_tcp=pose,
        ),
        GripperCommand(command_id=5, opening_m=0.008),
        StopCommand(reason="test", source="pytest"),
        CollisionEvent(
            body="pad0",
            solid=SolidKind.CLIP,
            solid_index=1,
            position_m=rng.normal(size=3),
            depth_m=0.001,
            force_n=2.0,
        ),
        ShapeRequest(request_id=1, scene=scene, clipped=(0, 1), tcp=pose, tcp_arc_m=0.2),
        CableShape(
            request_id=1,
            nodes_m=rng.normal(size=(20, 3)),
            clipped=(0, 1),
            clip_forces_n=rng.normal(size=(2, 3)),
            clip_moments_nm=rng.normal(size=(2, 3)),
            gripper_force_n=rng.normal(size=3),
            gripper_moment_nm=rng.normal(size=3),
            max_bending_strain=0.01,
            solver="fast",
            iterations=5,
            residual_n=1e-9,
            solve_ms=1.2,
        ),
        PlanRequest(
            request_id=2,
            scene=scene,
            tcp=pose,
            lookahead_m=0.05,
            local=LocalShapeEstimate(alpha_rad=0.01, q_m=0.001, gamma_rad=-0.02),
            shape_nodes_m=rng.normal(size=(20, 3)),
            field=FieldParams(),
            gripper=GripperGeometry(),
        ),
        PlanResult(
            request_id=2,
            outcome="reached",
            steps_m=path,
            path_m=path,
            goal_positions_m=path,
            goal_orientations_wxyz=quats,
            target_m=rng.normal(size=3),
            local_point_m=rng.normal(size=3),
            global_point_m=rng.normal(size=3),
            ascending=False,
            plan_ms=0.8,
        ),
        RoutingStatus(
            state="sense",
            strategy="field",
            next_clip=1,
            clipped=(0, 2),
            delta_s_m=0.1,
            lookahead_m=0.05,
            step=3,
        ),
        RoutingEvent(kind="transition", from_state="sense", to_state="align", step=3),
        SceneAnnouncement(scene=scene, route_id="r1"),
        RouteStart(route_id="r1", scene=scene, strategy="local-only"),
        RouteSummary(
            route_id="r1",
            outcome="routed",
            reason="",
            clips_inserted=(2, 3),
            collisions=0,
            max_bending_strain=0.01,
            steps=12,
            compute_s=0.5,
            motion_s=20.0,
            executed_path_m=path,
            planned_paths_m=(path, path),
        ),
        Health(
            service="x",
            pid=1,
            state="ready",
            healthy=True,
            uptime_s=1.0,
            counters={"decode_errors": 0},
        ),
        ErrorReply(code=ErrorCode.IMPOSSIBLE, detail="test", request_id=1),
        Empty(),
        SimCommand(
            kind="follow", motion_id=4, positions_m=path, orientations_wxyz=quats, speed_m_s=0.15
        ),
        SimRobotState(
            sim_time_s=1.0,
            tcp=pose,
            gripper_opening_m=0.01,
            moving=True,
            contacts=(
                SimContact(
                    body="palm",
                    solid=SolidKind.OBSTACLE,
                    solid_index=0,
                    position_m=rng.normal(size=3),
                    depth_m=0.001,
                    force_n=1.0,
                ),
            ),
        ),
        SimPadForces(sim_time_s=1.0, forces_n=rng.random((2, 5, 4))),
        SimTruth(
            sim_time_s=1.0,
            centreline_m=rng.normal(size=(81, 3)),
            captured=(True, False),
            clip_forces_n=rng.normal(size=(2, 3)),
        ),
        SimEvent(sim_time_s=1.0, kind="captured", clip=1),
        SimFaults(robot=StreamFaults(drop=0.1, jitter_s=0.05), robot_fault="motor overheated"),
        SimDisturbance(displace_cable_m=np.array([0.0, 0.002, -0.01])),
    ]
