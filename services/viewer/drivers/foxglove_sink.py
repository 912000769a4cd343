"""The views as Foxglove channels on a `foxglove.Context`: the one transcoder of the project.

The live view puts a WebSocket server on the context, `recording export --foxglove` an MCAP
writer; both feed it the same messages through `FoxgloveViews.add`. Channels (`CHANNELS`),
every one a well-known Foxglove schema:

| topic | schema | from |
|---|---|---|
| /scene | SceneUpdate | SceneAnnouncement: clips, obstacles, repulsive regions |
| /sim/hose | SceneUpdate | SimTruth: the simulated hose's centreline |
| /cable/estimate | SceneUpdate | CableShape: S_F |
| /plan/targets | SceneUpdate | PlanResult: O_T, O_L, O_G |
| /path/planned | SceneUpdate | PlanResult: the planned TCP path and the planner's steps |
| /path/commanded | SceneUpdate | MotionRequest: the goal poses |
| /path/executed | SceneUpdate | RobotState: the measured TCP path of the route |
| /gripper | SceneUpdate | RobotState + the cell's gripper: pads, fingers, blocks in `tcp` |
| /tf | FrameTransform | RobotState: `tcp` in `world` |
| /tactile/image | RawImage | TactileFrame: both pads' loads, mono8 |
| /routing/log | Log | RoutingEvent, RouteSummary |
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from foxglove import Context
from foxglove import channels as fc
from foxglove import messages as fm

from services.viewer import views as v
from shared.gripper import GripperGeometry
from shared.messages import (
    CableShape,
    Message,
    MotionRequest,
    PlanResult,
    RobotState,
    RouteSummary,
    RoutingEvent,
    SceneAnnouncement,
    SimTruth,
    TactileFrame,
)
from shared.scene import Scene

HOSE_DEFAULT_M = 0.008  # the hose's drawn thickness before a scene gives its diameter
ESTIMATE_LINE_M = 0.006
PLANNED_LINE_M = 0.003
STEPS_LINE_M = 0.0015
COMMANDED_LINE_M = 0.002
EXECUTED_LINE_M = 0.002
GRIPPER_REDRAW_M = 1e-4  # the gripper is drawn again when its opening changed this much
LOG_NAME = "routing"
TACTILE_FULL_SCALE_N = 2.0  # taxel load drawn white: the touch processing's max_taxel_force_n
TAXEL_PX = 16  # pixels per taxel edge
EXECUTED_SPACING_M = 0.001  # the executed path keeps a point every millimetre the TCP moved
EXECUTED_PERIOD_NS = 200_000_000  # and is drawn again at most at 5 Hz
EXECUTED_CHUNK_POINTS = 100  # in chunks of 10 cm: one draw costs ~1 ms however long the path


@dataclass(frozen=True)
class ChannelSpec:
    """One channel of the views."""

    topic: str
    schema: str
    about: str


CHANNELS: tuple[ChannelSpec, ...] = (
    ChannelSpec("/scene", "foxglove.SceneUpdate", "clips, obstacles, repulsive regions"),
    ChannelSpec("/sim/hose", "foxglove.SceneUpdate", "the simulated hose (ground truth)"),
    ChannelSpec("/cable/estimate", "foxglove.SceneUpdate", "the estimated shape S_F"),
    ChannelSpec("/plan/targets", "foxglove.SceneUpdate", "O_T, O_L and O_G of the last plan"),
    ChannelSpec("/path/planned", "foxglove.SceneUpdate", "the planned TCP path and steps"),
    ChannelSpec("/path/commanded", "foxglove.SceneUpdate", "the goal poses sent to the robot"),
    ChannelSpec("/path/executed", "foxglove.SceneUpdate", "the measured TCP path"),
    ChannelSpec("/gripper", "foxglove.SceneUpdate", "the gripper's bodies, locked to tcp"),
    ChannelSpec("/tf", "foxglove.FrameTransform", "the TCP frame tcp in world"),
    ChannelSpec("/tactile/image", "foxglove.RawImage", "both pads' taxel loads"),
    ChannelSpec("/routing/log", "foxglove.Log", "routing events and how the route ended"),
)

_CHANNEL_TYPES = {
    "foxglove.SceneUpdate": fc.SceneUpdateChannel,
    "foxglove.FrameTransform": fc.FrameTransformChannel,
    "foxglove.RawImage": fc.RawImageChannel,
    "foxglove.Log": fc.LogChannel,
}


_LEVELS = {
    v.Severity.INFO: fm.LogLevel.Info,
    v.Severity.WARNING: fm.LogLevel.Warning,
    v.Severity.ERROR: fm.LogLevel.Error,
}


def _stamp(ns: int) -> fm.Timestamp:
    return fm.Timestamp(ns // 1_000_000_000, ns % 1_000_000_000)


def _color(rgba: v.RGBA) -> fm.Color:
    return fm.Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


def _pose(centre_m: v.Vec3) -> fm.Pose:
    x, y, z = centre_m
    return fm.Pose(
        position=fm.Vector3(x=x, y=y, z=z),
        orientation=fm.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
    )


def _line(line: v.Line) -> fm.LinePrimitive:
    return fm.LinePrimitive(
        type=fm.LinePrimitiveLineType.LineStrip,
        pose=_pose((0.0, 0.0, 0.0)),
        thickness=line.thickness_m,
        points=[fm.Point3(x=float(x), y=float(y), z=float(z)) for x, y, z in line.points_m],
        color=_color(line.rgba),
    )


def entity_message(entity: v.Entity, log_ns: int) -> fm.SceneEntity:
    """A view entity as Foxglove's SceneEntity."""
    return fm.SceneEntity(
        timestamp=_stamp(log_ns),
        frame_id=entity.frame,
        id=entity.id,
        frame_locked=entity.frame_locked,
        cylinders=[
            fm.CylinderPrimitive(
                pose=_pose(c.centre_m),
                size=fm.Vector3(x=c.diameter_m, y=c.diameter_m, z=c.height_m),
                bottom_scale=1.0,
                top_scale=1.0,
                color=_color(c.rgba),
            )
            for c in entity.cylinders
        ],
        cubes=[
            fm.CubePrimitive(
                pose=_pose(b.centre_m),
                size=fm.Vector3(x=b.size_m[0], y=b.size_m[1], z=b.size_m[2]),
                color=_color(b.rgba),
            )
            for b in entity.boxes
        ],
        spheres=[
            fm.SpherePrimitive(
                pose=_pose(s.centre_m),
                size=fm.Vector3(x=s.diameter_m, y=s.diameter_m, z=s.diameter_m),
                color=_color(s.rgba),
            )
            for s in entity.spheres
        ],
        lines=[_line(line) for line in entity.lines],
    )


def scene_update(entities: tuple[v.Entity, ...], log_ns: int, *, replace: bool) -> fm.SceneUpdate:
    """The entities as one SceneUpdate; `replace` deletes the channel's other entities first."""
    deletions = (
        [fm.SceneEntityDeletion(timestamp=_stamp(log_ns), type=fm.SceneEntityDeletionType.All)]
        if replace
        else []
    )
    return fm.SceneUpdate(
        deletions=deletions, entities=[entity_message(e, log_ns) for e in entities]
    )


def tcp_transform(state: RobotState, log_ns: int) -> fm.FrameTransform:
    """`tcp` in `world` from the measured TCP pose."""
    p, q = state.tcp.position_m, state.tcp.orientation_wxyz
    return fm.FrameTransform(
        timestamp=_stamp(log_ns),
        parent_frame_id=v.WORLD,
        child_frame_id=v.TCP,
        translation=fm.Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
        rotation=fm.Quaternion(x=float(q[1]), y=float(q[2]), z=float(q[3]), w=float(q[0])),
    )


def tactile_message(
    frame: TactileFrame, log_ns: int, full_scale_n: float, taxel_px: int
) -> fm.RawImage:
    """Both pads' loads as a mono8 RawImage (`views.tactile_image`)."""
    image = v.tactile_image(frame.forces_n, full_scale_n, taxel_px)
    height, width = image.shape
    return fm.RawImage(
        timestamp=_stamp(log_ns),
        frame_id="tactile",
        width=width,
        height=height,
        encoding="mono8",
        step=width,
        data=image.tobytes(),
    )


class FoxgloveViews:
    """Every channel of `CHANNELS` on `context`; `add` draws a message on its channels."""

    def __init__(
        self,
        context: Context,
        *,
        tactile_full_scale_n: float = TACTILE_FULL_SCALE_N,
        taxel_px: int = TAXEL_PX,
        executed_spacing_m: float = EXECUTED_SPACING_M,
        executed_period_ns: int = EXECUTED_PERIOD_NS,
        gripper: GripperGeometry | None = None,
    ) -> None:
        self.gripper = gripper if gripper is not None else GripperGeometry()
        self.channels: dict[str, Any] = {
            c.topic: _CHANNEL_TYPES[c.schema](c.topic, context=context) for c in CHANNELS
        }
        self.tactile_full_scale_n = tactile_full_scale_n
        self.taxel_px = taxel_px
        self.executed = v.PathTrace(executed_spacing_m, executed_period_ns, EXECUTED_CHUNK_POINTS)
        self.scene: Scene | None = None
        self.drawn_opening_m: float | None = None
        self.last: dict[str, tuple[Any, int]] = {}
        self.counts: dict[str, int] = {}

    def _log(self, topic: str, message: Any, log_ns: int) -> None:
        self.channels[topic].log(message, log_time=log_ns)
        self.last[topic] = (message, log_ns)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def _scene(self, topic: str, entities: tuple[v.Entity, ...], log_ns: int) -> None:
        self._log(topic, scene_update(entities, log_ns, replace=True), log_ns)

    def resend(self, topic: str) -> None:
        """Log what `topic` shows again (a client subscribed after it was sent)."""
        if topic == "/path/executed" and self.executed.points:
            _, log_ns = self.last[topic]
            chunks = range(self.executed.n_chunks())
            update = scene_update(self._executed(chunks), log_ns, replace=True)
            self.channels[topic].log(update, log_time=log_ns)
        elif topic in self.last and topic != "/routing/log":
            message, log_ns = self.last[topic]
            self.channels[topic].log(message, log_time=log_ns)

    def _executed(self, chunks: Iterable[int]) -> tuple[v.Entity, ...]:
        return tuple(
            v.line_entity(f"executed.{k}", self.executed.chunk(k), v.EXECUTED_RGBA, EXECUTED_LINE_M)
            for k in chunks
        )

    def add(self, msg: Message, log_ns: int) -> None:
        """Draw `msg` (received or recorded at `log_ns`) on its channels; others are ignored."""
        if isinstance(msg, SceneAnnouncement):
            self._announce(msg.scene, log_ns)
        elif isinstance(msg, SimTruth):
            thick = HOSE_DEFAULT_M if self.scene is None else self.scene.cable.outer_diameter_m
            hose = v.line_entity("hose", msg.centreline_m, v.HOSE_RGBA, thick)
            self._scene("/sim/hose", (hose,), log_ns)
        elif isinstance(msg, CableShape):
            line = v.line_entity("S_F", msg.nodes_m, v.ESTIMATE_RGBA, ESTIMATE_LINE_M)
            self._scene("/cable/estimate", (line,), log_ns)
        elif isinstance(msg, PlanResult):
            self._plan(msg, log_ns)
        elif isinstance(msg, MotionRequest):
            goals = v.line_entity("commanded", msg.positions_m, v.COMMANDED_RGBA, COMMANDED_LINE_M)
            self._scene("/path/commanded", (goals,), log_ns)
        elif isinstance(msg, RobotState):
            self._robot(msg, log_ns)
        elif isinstance(msg, TactileFrame):
            image = tactile_message(msg, log_ns, self.tactile_full_scale_n, self.taxel_px)
            self._log("/tactile/image", image, log_ns)
        elif isinstance(msg, RoutingEvent):
            text = v.event_line(msg.kind, msg.from_state, msg.to_state, msg.step, msg.detail)
            self._text(text, v.event_severity(msg.kind), log_ns)
        elif isinstance(msg, RouteSummary):
            self._text(
                *v.summary_line(msg.route_id, msg.outcome, msg.clips_inserted, msg.reason), log_ns
            )

    def _announce(self, scene: Scene, log_ns: int) -> None:
        self.scene = scene
        self.executed.clear()
        self.drawn_opening_m = None
        self._scene("/scene", v.scene_entities(scene), log_ns)
        self._scene("/path/executed", (), log_ns)  # a new route: the old path goes

    def _plan(self, plan: PlanResult, log_ns: int) -> None:
        path = v.line_entity("planned", plan.path_m, v.PLANNED_RGBA, PLANNED_LINE_M)
        steps = v.line_entity("steps", plan.steps_m, v.STEPS_RGBA, STEPS_LINE_M)
        self._scene("/path/planned", (path, steps), log_ns)
        points = {"O_T": plan.target_m, "O_L": plan.local_point_m, "O_G": plan.global_point_m}
        self._scene("/plan/targets", v.target_entities(points), log_ns)

    def _robot(self, state: RobotState, log_ns: int) -> None:
        self._log("/tf", tcp_transform(state, log_ns), log_ns)
        changed = self.executed.add(state.tcp.position_m, log_ns)
        if changed:
            entities = self._executed(changed)
            self._log("/path/executed", scene_update(entities, log_ns, replace=False), log_ns)
        if self.scene is not None:
            self._gripper(self.gripper, state.gripper_opening_m, log_ns)

    def _gripper(self, geometry: GripperGeometry, opening_m: float, log_ns: int) -> None:
        drawn = self.drawn_opening_m
        if drawn is not None and abs(opening_m - drawn) < GRIPPER_REDRAW_M:
            return
        self.drawn_opening_m = opening_m
        self._scene("/gripper", (v.gripper_entity(geometry, opening_m),), log_ns)

    def _text(self, text: str, severity: v.Severity, log_ns: int) -> None:
        message = fm.Log(
            timestamp=_stamp(log_ns),
            level=_LEVELS[severity],
            message=text,
            name=LOG_NAME,
        )
        self._log("/routing/log", message, log_ns)
