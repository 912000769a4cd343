"""Events of the simulated cell: the gripper touching fixtures, clips taking or losing the hose,
a test pushing the hose."""

from __future__ import annotations

from dataclasses import dataclass

from shared.arrays import F64Array
from shared.messages.codes import GripperPart, SolidKind


@dataclass(frozen=True)
class Contact:
    """A gripper part touching a clip or an obstacle (its index in the scene) now: where
    (3,) m, depth m, normal force N."""

    gripper_part: GripperPart
    solid: SolidKind
    solid_index: int
    position_m: F64Array
    depth_m: float
    force_n: float


@dataclass(frozen=True)
class Collision:
    """A touch of the gripper against a clip or an obstacle: one event per touch (a gripper
    geom, fixture pair at distance < 0), sent when the touch ends or 20 ms after it began,
    whichever comes first, with the deepest point and largest normal force seen until then."""

    time_s: float
    gripper_part: GripperPart
    solid: SolidKind
    solid_index: int
    position_m: F64Array
    depth_m: float
    force_n: float


@dataclass(frozen=True)
class CableCaptured:
    """A clip took the hose; ``error_m`` is how far the hose was from the clip point, and
    ``arc_offset_m`` how far along the hose from s_i the stretch it took is centred."""

    time_s: float
    clip_index: int
    error_m: float
    arc_offset_m: float = 0.0


@dataclass(frozen=True)
class CableLeftClip:
    """The hose was pulled out of a clip's slot by ``force_n`` (filtered, upwards), more than
    the clip's retention force."""

    time_s: float
    clip_index: int
    force_n: float


@dataclass(frozen=True)
class HoseDisturbed:
    """A test pushed the hose between the pads (``disturbance.Push``): by ``displacement_e_m``
    (3,) m in {E}, centred at rest arc ``arc_m``, ``moved`` vertices, fading out over
    ``reach_m`` of arc before and after the pads."""

    time_s: float
    displacement_e_m: F64Array
    arc_m: float
    moved: int
    reach_m: tuple[float, float]


Event = Collision | CableCaptured | CableLeftClip | HoseDisturbed
