"""Small scenes and hand-built cells for the sim_cell tests."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from services.sim_cell.mjcf.cell import CellModel, build_xml
from services.sim_cell.mjcf.layout import Clamp, make_layout
from services.sim_cell.world import SimWorld
from shared import rotations
from shared.gripper import GripperGeometry
from shared.scene import Cable, Scene, parse_scene

PAPER_CABLE: dict[str, Any] = {
    "length_m": 0.73,
    "mass_kg": 0.018,
    "outer_diameter_m": 0.008,
    "inner_diameter_m": 0.006,
    "youngs_modulus_pa": 1.0e9,
}
HOSE_Z_M = 0.2
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def paper_cable(length_m: float) -> Cable:
    """The paper's hose cut to ``length_m`` (same section, same mass per metre)."""
    return Cable(**{**PAPER_CABLE, "length_m": length_m, "mass_kg": 0.018 * length_m / 0.73})


def straight_scene(obstacles: list[dict[str, Any]] | None = None) -> Scene:
    """Two clips 0.6 m apart along x at z = 0.2 m holding the hose straight between them."""
    return parse_scene(
        {
            "cable": PAPER_CABLE,
            "clips": [
                {
                    "position_m": [0.0, 0.0, HOSE_Z_M],
                    "heading_rad": 0.0,
                    "arc_to_next_m": 0.6,
                    "radius_m": 0.015,
                },
                {"position_m": [0.6, 0.0, HOSE_Z_M], "heading_rad": 0.0, "radius_m": 0.015},
            ],
            "obstacles": obstacles or [],
        }
    )


CAPTURE_OFFSET_M = 0.04


def capture_scene(retention_force_n: float = 5.0) -> Scene:
    """Three clips at z = 0.2 m; the middle one 4 cm to the +y side of the outer two's line.

    Each span's arc is half the length of the clamped buckling mode w = (a/2)(1 − cos 2πx/L)
    of amplitude a = 4 cm over L = 0.6 m (excess π²a²/(4L)): the hose's slack makes it a
    bow that, lying on its +y side, passes through the middle clip with its tangent along
    x. Gravity swings the free bow down, 4 cm from that clip.
    """
    span, a = 0.6, CAPTURE_OFFSET_M
    arc = 0.5 * (span + math.pi**2 * a**2 / (4 * span))
    z = HOSE_Z_M
    return parse_scene(
        {
            "cable": PAPER_CABLE,
            "clips": [
                {
                    "position_m": [0.0, 0.0, z],
                    "heading_rad": 0.0,
                    "arc_to_next_m": arc,
                    "radius_m": 0.015,
                },
                {
                    "position_m": [0.3, a, z],
                    "heading_rad": 0.0,
                    "arc_to_next_m": arc,
                    "radius_m": 0.015,
                    "retention_force_n": retention_force_n,
                },
                {"position_m": [0.6, 0.0, z], "heading_rad": 0.0, "radius_m": 0.015},
            ],
        }
    )


def cantilever_world(length_m: float, n_edges: int, z_m: float = 0.5) -> SimWorld:
    """A horizontal cantilever: vertices 0 and 1 clamped at (0, 0, z), the rest free."""
    cable = paper_cable(length_m)
    clamp = Clamp("base", (0.0, 0.0, z_m), 0.0, 0.0, (0, 1))
    layout = make_layout(cable, n_edges, (clamp,), np.array([0.0, 0.0, z_m]))
    cell = CellModel(build_xml(layout, table=False), layout, (), layout.rest_m.copy())
    return SimWorld.from_cell(cell)


def clamped_world(length_m: float, n_edges: int, chord_m: float, z_m: float = 0.5) -> SimWorld:
    """Both end edges clamped horizontally, the clamps ``chord_m`` apart, hose straight."""
    cable = paper_cable(length_m)
    a = Clamp("a", (0.0, 0.0, z_m), 0.0, 0.0, (0, 1))
    b = Clamp("b", (chord_m, 0.0, z_m), 0.0, length_m, (n_edges - 1, n_edges))
    layout = make_layout(cable, n_edges, (a, b), np.array([0.0, 0.0, z_m]))
    initial = layout.rest_m.copy()
    initial[:, 0] *= chord_m / length_m
    cell = CellModel(build_xml(layout, table=False), layout, (), initial)
    return SimWorld.from_cell(cell)


def run_until_done(world: SimWorld, max_s: float = 5.0) -> None:
    """Step until the queued TCP moves are done; fail if they take longer than ``max_s``."""
    t0 = world.time_s
    while not world.motion_done:
        world.step(10)
        if world.time_s - t0 > max_s:
            raise AssertionError(f"motion not done after {max_s} s")


def yaw_quat(yaw_rad: float) -> np.ndarray[Any, np.dtype[np.float64]]:
    """Rotation by ``yaw_rad`` about world z, (w, x, y, z)."""
    return np.array([math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2)])


def grasp(
    world: SimWorld,
    arc_m: float,
    pinch_n: float = 1.0,
    offset_e: tuple[float, float, float] = (0.0, 0.0, 0.0),
    pitch_rad: float = 0.0,
) -> None:
    """Open, come down around the hose at ``arc_m`` (TCP offset in {E}), pinch."""
    point, tangent = world.hose_point(arc_m)
    yaw = math.atan2(tangent[1], tangent[0])
    q = rotations.from_zyx(np.array([yaw, pitch_rad, 0.0]))
    c, s = math.cos(yaw), math.sin(yaw)
    off = np.array(
        [c * offset_e[0] - s * offset_e[1], s * offset_e[0] + c * offset_e[1], offset_e[2]]
    )
    target = point + off
    world.set_gripper(opening_m=GripperGeometry().max_opening_m)
    world.move_linear(target + np.array([0.0, 0.0, 0.04]), q, 0.15)
    world.move_linear(target, q, 0.1)
    run_until_done(world)
    world.step(50)
    world.set_gripper(pinch_force_n=pinch_n)
    world.step(250)
