"""The scripted clipping skill's poses (paper §V): approach above the clip, then insert.

From the grasp `grasp_before_m` of arc before clip i, the TCP goes through `lift` (up to
the approach height, if below it), `approach` (`approach_height_m` above the insertion
point p_i − grasp_before_m·x_E), `insert` (down to it), `press 1` … `press n` (a zig-zag
±`sweep_m` across the axis down to `press_depth_m` below the clip, fingers `loose` at D)
and `centre` (back on the axis at the bottom); the zig-zag and the poses above it are
centred `sweep_bias_m` off the axis, away from the side the cable was grasped on.
Clipping orientation: x_E = ±u_i (the sign that keeps y_E on its side), z_E up.
Why each pose is so: docs/routing-supervisor.md, the clipping skill.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from services.routing_supervisor.pose import TcpPose
from shared.arrays import F64Array
from shared.curve import CableCurve
from shared.gripper import GripperGeometry
from shared.scene import Clip

_UP = np.array([0.0, 0.0, 1.0])
_SIDE_UNDECIDED = 1e-6
GRASP_CLEARANCE_M = 0.005
"""Default gap between the fingers' front edge and the next clip's enclosing cylinder."""


def grasp_before_m(
    clip: Clip, gripper: GripperGeometry, clearance_m: float = GRASP_CLEARANCE_M
) -> float:
    """Arc (m) from the grasp point to `clip`: r_i + half a finger (or pad) + `clearance_m`,
    so the fingers' front edge stays outside the clip's enclosing cylinder whatever way the
    clip turns."""
    half = 0.5 * max(gripper.finger_width_m, gripper.pad_length_m)
    return clip.radius_m + half + clearance_m


@dataclass(frozen=True)
class ClippingParams:
    """Geometry of the scripted clipping skill (m)."""

    approach_height_m: float = 0.015
    """Height of the approach pose above the clip point."""
    press_depth_m: float = 0.02
    """How far below the clip point the insertion pose goes."""
    grasp_before_m: float = 0.03
    """Arc of cable between the fingers' centre and the clip point when inserting."""
    sweep_m: float = 0.008
    """How far across the clip's axis the zig-zag goes to either side."""
    sweep_passes: int = 10
    """Legs of the zig-zag down from the clip's height to the bottom (0: straight down)."""
    sweep_bias_m: float = 0.004
    """How far off the axis the zig-zag is centred, against the side the cable lay on."""
    lift_first: bool = True
    """Lift to the approach height before moving over the clip."""

    def __post_init__(self) -> None:
        for name, low, strict in (
            ("approach_height_m", 0.0, True),
            ("press_depth_m", 0.0, False),
            ("grasp_before_m", 0.0, False),
            ("sweep_m", 0.0, False),
            ("sweep_bias_m", 0.0, False),
        ):
            value = getattr(self, name)
            if not math.isfinite(value) or value < low or (strict and value == low):
                bound = ">" if strict else ">="
                raise ValueError(f"{name} must be finite and {bound} 0, got {value}")
        if self.sweep_passes < 0:
            raise ValueError(f"sweep_passes must be >= 0, got {self.sweep_passes}")


@dataclass(frozen=True)
class ClipStep:
    """One pose of the skill, named `lift`, `approach`, `insert`, `press k` or `centre`,
    and whether the fingers hold the cable firmly for it or only at D (`loose`)."""

    name: str
    pose: TcpPose
    loose: bool = False


def clipping_x_axis(clip: Clip, current: TcpPose) -> F64Array:
    """x_E (3,) of the clipping orientation: ±u_i, keeping y_E on the current side."""
    heading = np.array(clip.axis, dtype=np.float64)
    y_plus = np.cross(_UP, heading)
    side = float(y_plus @ current.y_axis)
    if abs(side) > _SIDE_UNDECIDED:
        return heading if side > 0.0 else -heading
    return heading if float(heading @ current.x_axis) >= 0.0 else -heading


def insertion_point(clip: Clip, current: TcpPose, params: ClippingParams | None = None) -> F64Array:
    """The insertion point (3,) m on the clip's axis, at its height: p_i − grasp_before_m·x_E
    (with a zig-zag the TCP inserts `sweep_bias_m` beside it)."""
    p = params if params is not None else ClippingParams()
    return np.array(clip.position_m, dtype=np.float64) - p.grasp_before_m * clipping_x_axis(
        clip, current
    )


def clipping_poses(
    clip: Clip, current: TcpPose, params: ClippingParams | None = None
) -> tuple[ClipStep, ...]:
    """The skill's poses from the current TCP pose to the insertion into `clip`."""
    p = params if params is not None else ClippingParams()
    x_axis = clipping_x_axis(clip, current)
    point = insertion_point(clip, current, p)
    approach_z = point[2] + p.approach_height_m
    steps: list[ClipStep] = []
    if p.lift_first and current.position_m[2] < approach_z:
        lifted = current.position_m.copy()
        lifted[2] = approach_z
        steps.append(ClipStep("lift", TcpPose(lifted, current.quat_wxyz)))

    def at(name: str, position: F64Array, loose: bool = False) -> ClipStep:
        return ClipStep(name, TcpPose.from_axes(position, x_axis, _UP), loose)

    bottom = point - p.press_depth_m * _UP
    if p.sweep_passes == 0:
        steps.append(at("approach", point + p.approach_height_m * _UP))
        steps.append(at("insert", bottom))
        return tuple(steps)
    across = np.cross(_UP, x_axis)
    lay = float((current.position_m - point) @ across)  # where the cable was grasped
    centre = 0.0 if abs(lay) < _SIDE_UNDECIDED else -math.copysign(p.sweep_bias_m, lay)
    aim = point + centre * across
    steps.append(at("approach", aim + p.approach_height_m * _UP))
    steps.append(at("insert", aim))
    for k in range(1, p.sweep_passes + 1):
        side = centre + (-1.0 if k % 2 else 1.0) * p.sweep_m
        depth = p.press_depth_m * k / p.sweep_passes
        steps.append(at(f"press {k}", point - depth * _UP + side * across, True))
    steps.append(at("centre", bottom, True))  # on the axis: the open fingers clear the jaws
    return tuple(steps)


def clearing_poses(
    clip: Clip,
    tcp: TcpPose,
    x_axis: F64Array,
    over_m: float,
    clear_after_m: float,
    curve: CableCurve | None = None,
) -> tuple[TcpPose, TcpPose, TcpPose]:
    """After an insertion, with the fingers open: `lift` to `over_m` above the clip point,
    on `above` the regrasp pose, down to `regrasp`, `clear_after_m` past the clip.

    Without `curve`, the regrasp pose is on the clip's axis along x_axis (3,), the clipping
    heading, in the current orientation; with S_F, on the cable `clear_after_m` of arc past
    its point closest to the clip, heading along it (the side of x_axis), z_E up.
    """
    clip_point = np.asarray(clip.position_m, dtype=np.float64)
    over = clip_point[2] + over_m
    lift = TcpPose(np.array([*tcp.position_m[:2], over]), tcp.quat_wxyz)
    regrasp = TcpPose(clip_point + clear_after_m * x_axis, tcp.quat_wxyz)
    if curve is not None:
        arc = curve.closest_arc(clip_point) + clear_after_m
        tangent = curve.tangent(arc)
        heading = np.array([tangent[0], tangent[1], 0.0])
        heading /= np.linalg.norm(heading)
        heading = heading if float(heading @ x_axis) >= 0.0 else -heading
        regrasp = TcpPose.from_axes(curve.point(arc), heading, _UP)
    above = TcpPose(np.array([*regrasp.position_m[:2], over]), regrasp.quat_wxyz)
    return lift, above, regrasp
