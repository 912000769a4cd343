"""The scripted clipping skill's poses (paper §V): approach above the clip, then insert.

Clipping runs without the potential field. The fingers have closed firmly on the cable
`grasp_before_m` of arc before the clip (the field brings them to within a short slide of
there: a clip's repulsion keeps the TCP out of its neighbourhood, so the gripper cannot
reach past a clip the cable runs close to). The stretch ahead of the fingers is then laid
into the clip: the TCP goes through

1. `lift` (only when the TCP is below the approach height and `lift_first` is set): straight
   up to the approach height, orientation unchanged, so that the move over to the clip
   does not sweep through it;
2. `approach`: `approach_height_m` above the insertion point, in the clipping orientation;
   the insertion point is p_i − grasp_before_m·x_E, so that the held stretch, running on
   along x_E, reaches the clip point after the `grasp_before_m` of cable between them;
3. `insert`: down to the insertion point, at the clip's height (with a zig-zag, both this
   and `approach` `sweep_bias_m` beside the clip's axis: see below);
4. `press 1` … `press n` (`sweep_passes` of them), then `centre`, with the fingers back
   at D (`loose`: no longer squeezing it, the cable slips between the pads below a clip's
   retention force, so once the clip has taken it the moves on cannot pull it out again;
   squeezed, they did, in the simulated cell; the supervisor's force limit at D,
   `press_force_n`, is above what the free stretch springing back pushes with, since at
   2.2 N it pushed them open and slipped out from between them): on down to
   `press_depth_m` below the clip's height in a zig-zag across the clip's axis, ∓`sweep_m`
   to either side in turn, and back to the axis at the bottom. The TCP goes below the
   clip's height because the free stretch leaves the pads pitched up (they hold it between
   two flat faces, which resist turning in their plane only by friction); it zig-zags
   because where the free stretch lands across the clip is known to a few millimetres only
   (the pads' compliance lets it turn, and it bends back towards where it lay): a channel
   catches a cable pressed down into it and moved across its mouth, as when a person clips
   a hose. The zig-zag, and the approach and insertion poses above it, are centred
   `sweep_bias_m` off the axis, away from the side the TCP grasped the cable on: the free
   stretch springs back towards where it lay (by 2 to 9 mm in the simulated cell), and the
   more so with the fingers loose. (Inserted on the axis, the firmly held stretch came down
   to the clip's height 4 to 9 mm to the side it had lain on, outside the simulated clip's
   4 mm, and the zig-zag after it dragged it on below the clip.) `centre` is back on
   the axis, so that the fingers, opened, lift clear of the jaws either side. With
   `sweep_passes` = 0, `insert` goes straight to the bottom, on the axis.

Clipping orientation: x_E along the clip's axis (cos θ_i, sin θ_i, 0), so that the held
stretch of cable lies in the clip; z_E straight up (the wrist above the fingertips,
inserting from above onto a horizontal clip); y_E = z_E × x_E. Of the two headings ±u_i,
the one that keeps y_E on the same side as the current y_E is used (y_E·y_E,now ≥ 0), so
the fingers do not swap sides and the cable is not twisted; with a level TCP sliding
forwards, that is also the heading closest to the current x_E. If the current y_E is
vertical (no side to keep), the heading closest to the current x_E is used.

The supervisor sets `grasp_before_m` so that the fingers' front edge, half a finger ahead of
the TCP, stays a few millimetres outside the clip's enclosing cylinder of radius r_i,
whichever way the clip turns (30 mm for the scenes' 1.5 cm clips); ΔS's error of a few
millimetres then cannot put a finger on the clip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from services.routing_supervisor.pose import TcpPose
from shared.arrays import F64Array
from shared.gripper import GripperGeometry
from shared.scene import Clip

_UP = np.array([0.0, 0.0, 1.0])
_SIDE_UNDECIDED = 1e-6
GRASP_CLEARANCE_M = 0.005
"""Default gap between the fingers' front edge and the next clip's enclosing cylinder."""


def grasp_before_m(
    clip: Clip, gripper: GripperGeometry, clearance_m: float = GRASP_CLEARANCE_M
) -> float:
    """Arc (m) from the grasp point to `clip`: the fingers' front edge, half a finger (or
    pad) ahead of the TCP, stays `clearance_m` outside the clip's enclosing cylinder,
    whatever way the clip turns (24 mm, 5 mm from the jaws along the axis, was less than
    ΔS's error: a pad touched a clip turned 19° to the cable)."""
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
