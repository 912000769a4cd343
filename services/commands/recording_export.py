"""`cableroute recording export FILE --foxglove OUT.mcap`: a copy the Foxglove app opens.

Foxglove does not decode msgpack, so every recorded channel is transcoded to a JSON channel
on the same key (arrays become nested lists, NaN becomes null, other bytes base64). On top
of that, 3-D views with the well-known Foxglove schemas (`foxglove-sdk`):

- `/scene`: the clips (their cylinders and axes), the obstacles (vertical cylinders) and the
  repulsive region d_h around each, from every SceneAnnouncement;
- `/cable/estimate`: the estimated cable S_F (a line strip) from every CableShape;
- `/path/planned`: every planned TCP path (and the planner's steps) from PlanResult;
- `/path/commanded`: the goal poses of every MotionRequest;
- `/path/executed`: the measured TCP path so far (from RobotState; a point per mm, 5 Hz);
- `/tf`: the TCP frame `tcp` in `world` for every RobotState.
"""

from __future__ import annotations

import base64
import math
from pathlib import Path
from typing import Any

import msgpack
import numpy as np

from services.recorder.drivers.mcap_read import (
    Recorded,
    RecordingError,
    iter_recorded,
    read_summary,
)
from shared.errors import DecodeError
from shared.messages import (
    CableShape,
    MotionRequest,
    PlanResult,
    RobotState,
    SceneAnnouncement,
)
from shared.scene import Scene

WORLD = "world"
TCP = "tcp"
EXECUTED_PERIOD_NS = 200_000_000  # the executed path is re-sent at most at 5 Hz
EXECUTED_SPACING_M = 0.001  # with a point every millimetre the TCP moved
_ARRAY_KEYS = {"dtype", "shape", "data"}
_MSGPACK_ERRORS = (ValueError, TypeError, msgpack.ExtraData, msgpack.FormatError)


def jsonable(value: Any) -> Any:
    """A msgpack-decoded value as JSON-safe data (arrays as lists, NaN as None)."""
    if isinstance(value, dict):
        if set(value) == _ARRAY_KEYS and isinstance(value["data"], bytes):
            try:
                dtype = np.dtype(str(value["dtype"])).newbyteorder("<")
                array = np.frombuffer(value["data"], dtype=dtype).reshape(value["shape"])
            except (TypeError, ValueError):
                pass
            else:
                return jsonable(array.tolist())
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, bytes):
        return base64.b64encode(value).decode()
    return value


def _transcode(rec: Recorded) -> dict[str, Any]:
    try:
        data = msgpack.unpackb(rec.data, raw=False, strict_map_key=False)
    except _MSGPACK_ERRORS:
        return {"undecodable_base64": base64.b64encode(rec.data).decode()}
    converted = jsonable(data)
    return converted if isinstance(converted, dict) else {"value": converted}


class _Views:
    """The 3-D views, built from the decoded messages."""

    def __init__(self, ctx: Any) -> None:
        from foxglove import channels

        self.scene = channels.SceneUpdateChannel("/scene", context=ctx)
        self.cable = channels.SceneUpdateChannel("/cable/estimate", context=ctx)
        self.planned = channels.SceneUpdateChannel("/path/planned", context=ctx)
        self.commanded = channels.SceneUpdateChannel("/path/commanded", context=ctx)
        self.executed = channels.SceneUpdateChannel("/path/executed", context=ctx)
        self.tf = channels.FrameTransformChannel("/tf", context=ctx)
        self.tcp_path: list[tuple[float, float, float]] = []
        self.last_executed_ns = -EXECUTED_PERIOD_NS
        self.counts: dict[str, int] = {}

    def _count(self, name: str) -> None:
        self.counts[name] = self.counts.get(name, 0) + 1

    def add(self, msg: object, log_ns: int) -> None:
        if isinstance(msg, SceneAnnouncement):
            self.scene.log(scene_update(msg.scene, log_ns), log_time=log_ns)
            self._count("/scene")
        elif isinstance(msg, CableShape):
            line = line_entity("cable", msg.nodes_m, (0.1, 0.5, 1.0, 1.0), log_ns, 0.006)
            self.cable.log(_update([line]), log_time=log_ns)
            self._count("/cable/estimate")
        elif isinstance(msg, PlanResult):
            path = line_entity("planned", msg.path_m, (1.0, 0.2, 0.2, 1.0), log_ns, 0.003)
            steps = line_entity("steps", msg.steps_m, (1.0, 0.8, 0.2, 1.0), log_ns, 0.0015)
            self.planned.log(_update([path, steps]), log_time=log_ns)
            self._count("/path/planned")
        elif isinstance(msg, MotionRequest):
            goals = line_entity("commanded", msg.positions_m, (0.9, 0.3, 0.9, 1.0), log_ns, 0.002)
            self.commanded.log(_update([goals]), log_time=log_ns)
            self._count("/path/commanded")
        elif isinstance(msg, RobotState):
            self._robot(msg, log_ns)

    def _robot(self, msg: RobotState, log_ns: int) -> None:
        from foxglove.messages import FrameTransform, Quaternion, Vector3

        p, q = msg.tcp.position_m, msg.tcp.orientation_wxyz
        self.tf.log(
            FrameTransform(
                timestamp=_stamp(log_ns),
                parent_frame_id=WORLD,
                child_frame_id=TCP,
                translation=Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                rotation=Quaternion(x=float(q[1]), y=float(q[2]), z=float(q[3]), w=float(q[0])),
            ),
            log_time=log_ns,
        )
        self._count("/tf")
        point = (float(p[0]), float(p[1]), float(p[2]))
        if not self.tcp_path or math.dist(point, self.tcp_path[-1]) >= EXECUTED_SPACING_M:
            self.tcp_path.append(point)
        if log_ns - self.last_executed_ns >= EXECUTED_PERIOD_NS:
            self.last_executed_ns = log_ns
            points = np.array(self.tcp_path)
            line = line_entity("executed", points, (0.2, 0.9, 0.3, 1.0), log_ns, 0.002)
            self.executed.log(_update([line]), log_time=log_ns)
            self._count("/path/executed")


def _stamp(ns: int) -> Any:
    from foxglove.messages import Timestamp

    return Timestamp(ns // 1_000_000_000, ns % 1_000_000_000)


def _color(rgba: tuple[float, float, float, float]) -> Any:
    from foxglove.messages import Color

    return Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


def _pose(x: float, y: float, z: float, yaw_rad: float = 0.0) -> Any:
    from foxglove.messages import Pose, Quaternion, Vector3

    half = yaw_rad / 2.0
    return Pose(
        position=Vector3(x=x, y=y, z=z),
        orientation=Quaternion(x=0.0, y=0.0, z=math.sin(half), w=math.cos(half)),
    )


def _update(entities: list[Any]) -> Any:
    from foxglove.messages import SceneUpdate

    return SceneUpdate(entities=entities)


def _line(points_m: Any, rgba: tuple[float, float, float, float], thickness_m: float) -> Any:
    from foxglove.messages import LinePrimitive, LinePrimitiveLineType, Point3

    pts = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    return LinePrimitive(
        type=LinePrimitiveLineType.LineStrip,
        pose=_pose(0.0, 0.0, 0.0),
        thickness=thickness_m,
        points=[Point3(x=float(x), y=float(y), z=float(z)) for x, y, z in pts],
        color=_color(rgba),
    )


def line_entity(
    name: str,
    points_m: Any,
    rgba: tuple[float, float, float, float],
    log_ns: int,
    thickness_m: float,
) -> Any:
    """A scene entity holding one line strip through (n, 3) points."""
    from foxglove.messages import SceneEntity

    return SceneEntity(
        timestamp=_stamp(log_ns),
        frame_id=WORLD,
        id=name,
        lines=[_line(points_m, rgba, thickness_m)],
    )


def _circle(cx: float, cy: float, z: float, r: float, n: int = 48) -> Any:
    t = np.linspace(0.0, 2.0 * math.pi, n + 1)
    return np.stack([cx + r * np.cos(t), cy + r * np.sin(t), np.full_like(t, z)], axis=1)


def scene_update(scene: Scene, log_ns: int) -> Any:
    """Clips, obstacles and their repulsive regions (radius d_h) as scene entities."""
    from foxglove.messages import CylinderPrimitive, SceneEntity, Vector3

    d_h = scene.planner.field.falloff_m
    entities = []
    for i, clip in enumerate(scene.clips):
        x, y, z = clip.position_m
        ux, uy, _ = clip.axis
        half = clip.held_length_m / 2.0
        axis = np.array([[x - ux * half, y - uy * half, z], [x + ux * half, y + uy * half, z]])
        cylinder = CylinderPrimitive(
            pose=_pose(x, y, z / 2.0),
            size=Vector3(x=2 * clip.radius_m, y=2 * clip.radius_m, z=max(z, 1e-3)),
            bottom_scale=1.0,
            top_scale=1.0,
            color=_color((0.6, 0.6, 0.6, 0.5)),
        )
        entities.append(
            SceneEntity(
                timestamp=_stamp(log_ns),
                frame_id=WORLD,
                id=f"clip{i + 1}",
                cylinders=[cylinder],
                lines=[_line(axis, (0.0, 0.0, 0.0, 1.0), 0.004)],
            )
        )
        entities.append(
            line_entity(
                f"clip{i + 1}.repulsive", _circle(x, y, z, d_h), (1.0, 1.0, 1.0, 0.8), log_ns, 0.001
            )
        )
    for k, ob in enumerate(scene.obstacles):
        x, y, top = ob.top_m
        cylinder = CylinderPrimitive(
            pose=_pose(x, y, top / 2.0),
            size=Vector3(x=2 * ob.radius_m, y=2 * ob.radius_m, z=max(top, 1e-3)),
            bottom_scale=1.0,
            top_scale=1.0,
            color=_color((0.8, 0.3, 0.1, 0.7)),
        )
        entities.append(
            SceneEntity(
                timestamp=_stamp(log_ns),
                frame_id=WORLD,
                id=f"obstacle{k + 1}",
                cylinders=[cylinder],
            )
        )
        entities.append(
            line_entity(
                f"obstacle{k + 1}.repulsive",
                _circle(x, y, top, scene.obstacle_falloff_m(k)),
                (1.0, 1.0, 1.0, 0.8),
                log_ns,
                0.001,
            )
        )
    return _update(entities)


def export_foxglove(source: Path, target: Path) -> dict[str, int]:
    """Write the Foxglove copy of `source` to `target`; messages written per topic."""
    import foxglove

    if target.exists():
        raise RecordingError(f"{target}: exists; export into a new file")
    read_summary(source)  # a source that is not a finished MCAP file leaves no target behind
    ctx = foxglove.Context()  # our own: nothing else logged in this process reaches the file
    channels: dict[str, Any] = {}
    counts: dict[str, int] = {}
    writer = foxglove.open_mcap(str(target), context=ctx)
    try:
        views = _Views(ctx)
        for rec in iter_recorded(source):
            channel = channels.get(rec.key)
            if channel is None:
                channel = foxglove.Channel(
                    rec.key,
                    schema={"type": "object", "title": rec.schema_name or rec.encoding},
                    context=ctx,
                    metadata={"zenoh_encoding": rec.encoding, "schema": rec.schema_name},
                )
                channels[rec.key] = channel
            channel.log(_transcode(rec), log_time=rec.log_time_ns)
            counts[rec.key] = counts.get(rec.key, 0) + 1
            if rec.schema_name:
                try:
                    views.add(rec.decode(), rec.log_time_ns)
                except DecodeError:
                    counts["(undecodable, no view)"] = counts.get("(undecodable, no view)", 0) + 1
    finally:
        writer.close()
    return {**counts, **views.counts}
