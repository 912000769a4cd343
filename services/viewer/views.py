"""What the views draw, as plain shapes in metres: the pure half of the Foxglove transcoder.

Frames: `world` (the scene's frame) and `tcp` ({E}: x along the cable, y across the
fingers, z up to the wrist). Every shape here is a frozen value; `drivers/foxglove_sink.py`
turns them into Foxglove's well-known messages.

- a clip is its enclosing vertical cylinder (radius r_i, from the board z = 0 up to its point
  p_i) with its axis u_i drawn through p_i over the held length; an obstacle is its vertical
  cylinder (radius r_k, from z = 0 up to its top p_k); each has its repulsive region, a
  circle of radius d_h around its axis at its top;
- paths (the hose, S_F, planned, commanded, executed) are line strips through (n, 3) points;
- the gripper's pads and fingers are boxes in `tcp` (`gripper_bodies`);
- the tactile image puts both pads side by side, one block of pixels per taxel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np
import numpy.typing as npt

from shared import tactile_layout as layout
from shared.arrays import F64Array
from shared.gripper import GripperGeometry
from shared.scene import Scene

WORLD = "world"
TCP = "tcp"

Vec3 = tuple[float, float, float]
RGBA = tuple[float, float, float, float]

CLIP_RGBA: RGBA = (0.6, 0.6, 0.6, 0.5)
CLIP_AXIS_RGBA: RGBA = (0.0, 0.0, 0.0, 1.0)
OBSTACLE_RGBA: RGBA = (0.8, 0.3, 0.1, 0.7)
REPULSIVE_RGBA: RGBA = (1.0, 1.0, 1.0, 0.8)
HOSE_RGBA: RGBA = (0.1, 0.8, 0.8, 1.0)
ESTIMATE_RGBA: RGBA = (0.1, 0.5, 1.0, 1.0)
PLANNED_RGBA: RGBA = (1.0, 0.2, 0.2, 1.0)
STEPS_RGBA: RGBA = (1.0, 0.8, 0.2, 1.0)
COMMANDED_RGBA: RGBA = (0.9, 0.3, 0.9, 1.0)
EXECUTED_RGBA: RGBA = (0.2, 0.9, 0.3, 1.0)
PAD_RGBA: RGBA = (0.1, 0.8, 0.1, 1.0)
FINGER_RGBA: RGBA = (0.3, 0.3, 0.3, 1.0)
TARGET_RGBA: dict[str, RGBA] = {
    "O_T": (1.0, 0.1, 0.1, 1.0),
    "O_L": (1.0, 0.6, 0.0, 1.0),
    "O_G": (0.2, 0.4, 1.0, 1.0),
}

AXIS_LINE_M = 0.004
REPULSIVE_LINE_M = 0.001
CIRCLE_SEGMENTS = 48
MIN_HEIGHT_M = 1e-3  # a cylinder standing on the board at z = 0 is drawn this tall
TARGET_DIAMETER_M = 0.008


@dataclass(frozen=True)
class Cylinder:
    """A vertical cylinder: its centre, diameter and height (m)."""

    centre_m: Vec3
    diameter_m: float
    height_m: float
    rgba: RGBA


@dataclass(frozen=True)
class Box:
    """An axis-aligned box in its entity's frame: centre and edge lengths (m)."""

    centre_m: Vec3
    size_m: Vec3
    rgba: RGBA


@dataclass(frozen=True)
class Sphere:
    """A sphere: its centre and diameter (m)."""

    centre_m: Vec3
    diameter_m: float
    rgba: RGBA


@dataclass(frozen=True)
class Line:
    """A line strip through (n, 3) points (m), `thickness_m` wide."""

    points_m: F64Array
    thickness_m: float
    rgba: RGBA


@dataclass(frozen=True)
class Entity:
    """One named thing of a view; `frame_locked` ones move with their frame."""

    id: str
    frame: str = WORLD
    cylinders: tuple[Cylinder, ...] = ()
    boxes: tuple[Box, ...] = ()
    spheres: tuple[Sphere, ...] = ()
    lines: tuple[Line, ...] = ()
    frame_locked: bool = False


def circle_m(centre_m: Vec3, radius_m: float, n: int = CIRCLE_SEGMENTS) -> F64Array:
    """(n + 1, 3) points of a closed horizontal circle around `centre_m`."""
    t = np.linspace(0.0, 2.0 * math.pi, n + 1)
    x, y, z = centre_m
    return np.stack([x + radius_m * np.cos(t), y + radius_m * np.sin(t), np.full_like(t, z)], 1)


def standing_cylinder(top_m: Vec3, radius_m: float, rgba: RGBA) -> Cylinder:
    """The vertical cylinder of radius `radius_m` from the board (z = 0) up to `top_m`."""
    x, y, z = top_m
    height = max(z, MIN_HEIGHT_M)
    return Cylinder((x, y, height / 2.0), 2.0 * radius_m, height, rgba)


def line_entity(name: str, points_m: npt.ArrayLike, rgba: RGBA, thickness_m: float) -> Entity:
    """An entity holding one line strip through (n, 3) points in `world`."""
    pts = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    return Entity(name, lines=(Line(pts, thickness_m, rgba),))


def scene_entities(scene: Scene) -> tuple[Entity, ...]:
    """Clips (cylinder and axis), obstacles (cylinder) and the repulsive region of each."""
    d_h = scene.planner.field.falloff_m
    entities: list[Entity] = []
    for i, clip in enumerate(scene.clips):
        p = np.asarray(clip.position_m)
        half = 0.5 * clip.held_length_m * np.asarray(clip.axis)
        axis = Line(np.stack([p - half, p + half]), AXIS_LINE_M, CLIP_AXIS_RGBA)
        cylinder = standing_cylinder(clip.position_m, clip.radius_m, CLIP_RGBA)
        entities.append(Entity(f"clip{i + 1}", cylinders=(cylinder,), lines=(axis,)))
        region = circle_m(clip.position_m, d_h)
        entities.append(
            line_entity(f"clip{i + 1}.repulsive", region, REPULSIVE_RGBA, REPULSIVE_LINE_M)
        )
    for k, ob in enumerate(scene.obstacles):
        cylinder = standing_cylinder(ob.top_m, ob.radius_m, OBSTACLE_RGBA)
        entities.append(Entity(f"obstacle{k + 1}", cylinders=(cylinder,)))
        region = circle_m(ob.top_m, scene.obstacle_falloff_m(k))
        entities.append(
            line_entity(f"obstacle{k + 1}.repulsive", region, REPULSIVE_RGBA, REPULSIVE_LINE_M)
        )
    return tuple(entities)


def target_entities(points: dict[str, F64Array | None]) -> tuple[Entity, ...]:
    """O_T, O_L and O_G (those given) as spheres in `world`, one entity each."""
    return tuple(
        Entity(
            name,
            spheres=(Sphere(_vec3(p), TARGET_DIAMETER_M, TARGET_RGBA.get(name, PLANNED_RGBA)),),
        )
        for name, p in points.items()
        if p is not None
    )


def gripper_bodies(geometry: GripperGeometry, opening_m: float) -> tuple[tuple[str, Box], ...]:
    """The pads, fingers and box blocks as (name, box) in {E} for an opening between the
    pads (m).

    Pad k lies at y = ∓(opening/2 + t_pad/2) (pad 0 on −y), its finger behind it at
    y = ∓(opening/2 + t_pad + t_finger/2), reaching from `finger_bottom_m` up to the palm;
    then every block of the gripper that is a box (the cylinders: `gripper_cylinders`).
    """
    if opening_m < 0:
        raise ValueError(f"opening_m must be >= 0, got {opening_m}")
    g = geometry
    bottom = g.finger_bottom_m
    finger_height = g.palm.bottom_m - bottom
    bodies: list[tuple[str, Box]] = []
    for k, side in enumerate(layout.pad_side_y()):
        pad_y = float(side) * (0.5 * opening_m + 0.5 * g.pad_thickness_m)
        finger_y = float(side) * (0.5 * opening_m + g.pad_thickness_m + 0.5 * g.finger_thickness_m)
        pad = Box((0.0, pad_y, 0.0), (g.pad_length_m, g.pad_thickness_m, g.pad_height_m), PAD_RGBA)
        finger = Box(
            (0.0, finger_y, bottom + 0.5 * finger_height),
            (g.finger_width_m, g.finger_thickness_m, finger_height),
            FINGER_RGBA,
        )
        bodies += [(f"pad{k}", pad), (f"finger{k}", finger)]
    for b in g.blocks:
        if b.half_x_m is not None and b.half_y_m is not None:
            size = (2.0 * b.half_x_m, 2.0 * b.half_y_m, b.top_m - b.bottom_m)
            bodies.append(
                (b.name, Box((0.0, 0.0, 0.5 * (b.bottom_m + b.top_m)), size, FINGER_RGBA))
            )
    return tuple(bodies)


def gripper_cylinders(geometry: GripperGeometry) -> tuple[tuple[str, Cylinder], ...]:
    """The gripper's cylindrical blocks (a wrist, a flange) as (name, cylinder) in {E}."""
    return tuple(
        (
            b.name,
            Cylinder(
                (0.0, 0.0, 0.5 * (b.bottom_m + b.top_m)),
                2.0 * b.radius_m,
                b.top_m - b.bottom_m,
                FINGER_RGBA,
            ),
        )
        for b in geometry.blocks
        if b.radius_m is not None
    )


def gripper_entity(geometry: GripperGeometry, opening_m: float) -> Entity:
    """The gripper's bodies as one entity locked to the `tcp` frame."""
    boxes = tuple(box for _, box in gripper_bodies(geometry, opening_m))
    cylinders = tuple(c for _, c in gripper_cylinders(geometry))
    return Entity("gripper", frame=TCP, boxes=boxes, cylinders=cylinders, frame_locked=True)


def tactile_image(
    forces_n: npt.ArrayLike, full_scale_n: float, taxel_px: int
) -> npt.NDArray[np.uint8]:
    """Both pads' loads (2, 5, 4) as one mono8 image, (4·px, 11·px), 255 at `full_scale_n`.

    Pads side by side (pad 0 left, a taxel-wide black gap, pad 1 right); columns run along
    +x of {E} (rear to front), rows down −z (the wrist row on top). Loads are clipped to
    [0, full_scale_n] and scaled linearly.
    """
    f = np.asarray(forces_n, dtype=np.float64)
    if f.shape != layout.SHAPE:
        raise ValueError(f"forces_n must have shape {layout.SHAPE}, got {f.shape}")
    if not full_scale_n > 0:
        raise ValueError(f"full_scale_n must be > 0, got {full_scale_n}")
    if taxel_px < 1:
        raise ValueError(f"taxel_px must be >= 1, got {taxel_px}")
    level = np.rint(np.clip(f / full_scale_n, 0.0, 1.0) * 255.0).astype(np.uint8)
    pads = level.transpose(0, 2, 1)[:, ::-1, :]  # [pad, row (z down), column (x)]
    gap = np.zeros((layout.N_ALONG_Z, 1), dtype=np.uint8)
    taxels = np.concatenate([pads[0], gap, pads[1]], axis=1)
    return np.kron(taxels, np.ones((taxel_px, taxel_px), dtype=np.uint8))


@dataclass
class PathTrace:
    """The path a point travelled, kept a point every `spacing_m`, drawn in chunks.

    Chunk k holds points k·c … (k + 1)·c (c = `chunk_points`; neighbours share their end
    point, so the chunks join). A draw, due every `period_ns`, sends only the chunks that
    changed since the last one: its cost stays bounded however long the path grows.
    """

    spacing_m: float
    period_ns: int
    chunk_points: int
    points: list[Vec3] = field(default_factory=list)
    last_drawn_ns: int | None = None
    open_chunk: int = 0

    def __post_init__(self) -> None:
        if self.chunk_points < 1:
            raise ValueError(f"chunk_points must be >= 1, got {self.chunk_points}")

    def add(self, point_m: npt.ArrayLike, t_ns: int) -> range:
        """Take the point at time `t_ns`; the chunks to draw now (empty when not due)."""
        p = _vec3(point_m)
        if not self.points or math.dist(p, self.points[-1]) >= self.spacing_m:
            self.points.append(p)
        if self.last_drawn_ns is not None and t_ns - self.last_drawn_ns < self.period_ns:
            return range(0)
        self.last_drawn_ns = t_ns
        last = self.n_chunks() - 1
        changed = range(min(self.open_chunk, last), last + 1)
        self.open_chunk = last
        return changed

    def n_chunks(self) -> int:
        """How many chunks the path has (one, for no or one point)."""
        return max(1, -(-(len(self.points) - 1) // self.chunk_points))

    def chunk(self, k: int) -> F64Array:
        """The (m, 3) points of chunk k."""
        c = self.chunk_points
        return np.array(self.points[k * c : (k + 1) * c + 1]).reshape(-1, 3)

    def clear(self) -> None:
        """Forget the path (a new route starts)."""
        self.points.clear()
        self.last_drawn_ns = None
        self.open_chunk = 0


class Severity(IntEnum):
    """How a log line is shown (Foxglove's Log levels)."""

    INFO = 2
    WARNING = 3
    ERROR = 4


def event_line(kind: str, from_state: str, to_state: str, step: int, detail: str) -> str:
    """One routing event as a line: `step 3: sense → align (detail)`."""
    what = f"{from_state} → {to_state}" if from_state else (to_state or kind)
    if kind != "transition":
        what = f"{kind}: {what}"
    return f"step {step}: {what}" + (f" ({detail})" if detail else "")


def event_severity(kind: str) -> Severity:
    """An abort is an error, a collision a warning, anything else information."""
    return {"abort": Severity.ERROR, "collision": Severity.WARNING}.get(kind, Severity.INFO)


def summary_line(
    route_id: str, outcome: str, clips_inserted: tuple[int, ...], reason: str
) -> tuple[str, Severity]:
    """How a route ended as a line: information when routed, an error when aborted."""
    clips = ", ".join(str(c) for c in clips_inserted) or "none"
    text = f"route {route_id} {outcome}: clips inserted {clips}"
    if outcome == "routed":
        return text, Severity.INFO
    return f"{text} ({reason})", Severity.ERROR


def _vec3(p: npt.ArrayLike) -> Vec3:
    a = np.asarray(p, dtype=np.float64).reshape(3)
    return (float(a[0]), float(a[1]), float(a[2]))
