"""Does a route of a scene keep the TCP inside the cell's workspace box?

Pure. It checks every point the routing supervisor sends the TCP to or along, with the
supervisor's own geometry (`TcpMoves`), on the cable's shape at each stage of the route
(`scene_shapes.stage_shapes`): for each clip k it works at (clips 1 … N − 1; clip N only
holds the cable's end, the TCP never goes there):

- clip k's point;
- the corridor to clip k (k ≥ 2): S_F of stage k − 2 from `start_arc_m` (after clip 1) or
  `clear_after_clip_m` (after the others) past clip k − 1 to the grasp point,
  `clipping.grasp_before_m` before clip k;
- the grasp before clip k, and every pose of the clipping skill from it
  (`clipping.clipping_poses`: lift, approach, insert, the presses, centre);
- the regrasp `clear_after_clip_m` past clip k on the next stage's S_F.

Each problem names its clip (1-based) and the point: "clip 3 at (0.8000, 0.1000, 0.1000) m
is outside the workspace box (x above 0.7500 m)".
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from services.commands.scene_shapes import Stage
from services.routing_supervisor.clipping import ClippingParams, clipping_poses, grasp_before_m
from services.routing_supervisor.pose import TcpPose
from shared.arrays import F64Array
from shared.gripper import GripperGeometry
from shared.scene import Scene

_UP = np.array([0.0, 0.0, 1.0])
_AXES = "xyz"


@dataclass(frozen=True)
class Box:
    """An axis-aligned box in the world frame, corners `min_m` and `max_m` (m)."""

    min_m: tuple[float, float, float]
    max_m: tuple[float, float, float]

    def __post_init__(self) -> None:
        if not all(lo < hi for lo, hi in zip(self.min_m, self.max_m, strict=True)):
            raise ValueError(f"box min_m {self.min_m} must be below max_m {self.max_m}")

    def outside(self, points_m: F64Array) -> str | None:
        """Why the first of `points_m` (k, 3) outside the box is (None: all inside)."""
        pts = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
        lo, hi = np.asarray(self.min_m), np.asarray(self.max_m)
        bad = np.flatnonzero(np.any((pts < lo) | (pts > hi), axis=1))
        if not len(bad):
            return None
        p = pts[int(bad[0])]
        axis = int(np.argmax(np.maximum(lo - p, p - hi)))
        side = f"below {lo[axis]:.4f}" if p[axis] < lo[axis] else f"above {hi[axis]:.4f}"
        where = ", ".join(f"{v:.4f}" for v in p)
        return f"({where}) m is outside the workspace box ({_AXES[axis]} {side} m)"


@dataclass(frozen=True)
class TcpMoves:
    """The routing supervisor's geometry: where it closes on the cable past clip 1, where
    it closes again past a clip it filled, the grasp's clearance from the next clip, and
    the clipping skill's parameters (its `grasp_before_m` is replaced clip by clip), and
    the cell's gripper."""

    start_arc_m: float
    clear_after_clip_m: float
    grasp_clearance_m: float
    clipping: ClippingParams
    gripper: GripperGeometry


def _horizontal(v: F64Array) -> F64Array:
    flat = np.array([v[0], v[1], 0.0], dtype=np.float64)
    out: F64Array = flat / float(np.linalg.norm(flat))
    return out


def _pose_on(stage: Stage, arc_m: float) -> TcpPose:
    """The TCP on S_F at `arc_m`: x along the cable's horizontal tangent, z up."""
    return TcpPose.from_axes(stage.curve.point(arc_m), _horizontal(stage.curve.tangent(arc_m)), _UP)


def workspace_problems(
    scene: Scene, stages: tuple[Stage, ...], box: Box, moves: TcpMoves
) -> list[str]:
    """Every place, clip by clip, where a route of `scene` (world frame; `stages` from
    `stage_shapes`) would take the TCP out of `box`; empty when it stays inside."""
    n = len(scene.clips)
    if len(stages) != n - 1:
        raise ValueError(f"{n} clips need {n - 1} stages, got {len(stages)}")
    problems: list[str] = []

    def check(label: str, points: F64Array) -> None:
        why = box.outside(points)
        if why is not None:
            problems.append(f"{label} at {why}")

    check("clip 1", np.asarray(scene.clips[0].position_m))
    gripper = moves.gripper
    for k in range(1, n - 1):
        clip = scene.clips[k]
        name = f"clip {k + 1}"
        check(name, np.asarray(clip.position_m))
        stage = stages[k - 1]
        before = grasp_before_m(clip, gripper, moves.grasp_clearance_m)
        past = moves.start_arc_m if k == 1 else moves.clear_after_clip_m
        start = stage.clip_arcs_m[k - 1] + past
        grasp = stage.clip_arcs_m[k] - before
        if grasp > start:
            check(f"the cable's shape on the way to {name}", stage.samples(start, grasp))
        grasp_pose = _pose_on(stage, grasp)
        check(f"the grasp before {name}", grasp_pose.position_m)
        params = dataclasses.replace(moves.clipping, grasp_before_m=before)
        for step in clipping_poses(clip, grasp_pose, params):
            check(f"{name}'s clipping ({step.name})", step.pose.position_m)
        after = stages[k]
        regrasp = after.clip_arcs_m[k] + moves.clear_after_clip_m
        check(f"the regrasp past {name}", after.curve.point(regrasp))
    return problems
