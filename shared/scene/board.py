"""A board's pose in the cell and the move of a scene drawn on it into the world frame."""

from __future__ import annotations

import math

from pydantic import ValidationError

from shared.errors import SceneError
from shared.scene.model import FrozenModel, Scene, Vec3, format_validation_error


class BoardPose(FrozenModel):
    """Where a board lies in the cell: its origin in the world frame (m) and its yaw about
    the world z axis (rad, counter-clockwise seen from above). A point b drawn on the board
    is at p = position_m + Rz(yaw_rad)·b in the world; a heading θ becomes θ + yaw_rad."""

    position_m: Vec3
    yaw_rad: float = 0.0


_QUARTER_TURNS = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))


def _cos_sin(yaw_rad: float) -> tuple[float, float]:
    """cos and sin of the yaw; exact for a whole number of quarter turns (k·π/2 as floats)."""
    quarters = yaw_rad / (0.5 * math.pi)
    if quarters == round(quarters):
        return _QUARTER_TURNS[round(quarters) % 4]
    return math.cos(yaw_rad), math.sin(yaw_rad)


def board_to_world(scene: Scene, pose: BoardPose) -> Scene:
    """`scene`, drawn in its board's frame, moved into the world frame by the board's pose:
    p_W = t + Rz(ψ)·p_B for clip points and obstacle tops, θ_W = remainder(θ_B + ψ, 2π)
    for clip headings (in [−π, π]). Arcs, radii, cable and parameters are unchanged."""
    c, s = _cos_sin(pose.yaw_rad)
    tx, ty, tz = pose.position_m

    def moved(p: Vec3) -> Vec3:
        x, y, z = p
        return (tx + (c * x - s * y), ty + (s * x + c * y), tz + z)

    data = scene.model_dump()
    for clip in data["clips"]:
        clip["position_m"] = moved(clip["position_m"])
        clip["heading_rad"] = math.remainder(clip["heading_rad"] + pose.yaw_rad, 2.0 * math.pi)
    for obstacle in data["obstacles"]:
        obstacle["top_m"] = moved(obstacle["top_m"])
    try:
        return Scene.model_validate(data)
    except ValidationError as exc:  # a span drawn taut to the last digit, turned
        detail = format_validation_error(exc)
        raise SceneError(f"{scene.name}: invalid once placed by its board\n{detail}") from None
