"""A scene's cell as one MJCF document, and the bookkeeping the world needs to pose it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from services.sim_cell.mjcf.fixtures import capture_xml, clip_xml, obstacle_xml, table_xml
from services.sim_cell.mjcf.fmt import num
from services.sim_cell.mjcf.gripper import FINGER_COUPLING, GripperSpec, gripper_xml
from services.sim_cell.mjcf.hose import hose_xml
from services.sim_cell.mjcf.layout import CaptureSite, Clamp, HoseLayout, held_vertices, make_layout
from services.sim_cell.mjcf.shape import initial_shape
from shared.arrays import F64Array
from shared.gripper import GripperGeometry
from shared.scene import Clip, Obstacle, Scene


def build_xml(
    layout: HoseLayout,
    *,
    clips: tuple[Clip, ...] = (),
    capture_sites: tuple[CaptureSite, ...] = (),
    obstacles: tuple[Obstacle, ...] = (),
    gripper: GripperSpec | None = None,
    table: bool = True,
    timestep_s: float = 0.001,
    model_name: str = "cell",
) -> str:
    """The MJCF of a cell: the hose from ``layout`` plus fixtures and an optional gripper."""
    if not 0.0 < timestep_s <= 0.002:
        raise ValueError(f"timestep_s must be in (0, 0.002], got {timestep_s}")
    hose_bodies, flex, hose_eq = hose_xml(layout)
    world = [hose_bodies]
    world += [clip_xml(i, c, layout.radius_m) for i, c in enumerate(clips)]
    world += [obstacle_xml(k, o) for k, o in enumerate(obstacles)]
    actuators = ""
    coupling = ""
    if gripper is not None:
        body, actuators = gripper_xml(gripper)
        world.append(body)
        coupling = FINGER_COUPLING
    if table:
        world.append(table_xml())
    light = '<light pos="0.6 -0.4 1.2" dir="0 0.3 -1" directional="true"/>'
    return (
        f'<mujoco model="{model_name}">'
        f'<option timestep="{num(timestep_s)}" integrator="discrete" solver="Newton" '
        'tolerance="1e-8" cone="elliptic" impratio="10" gravity="0 0 -9.81">'
        '<flag refsafe="disable"/></option>'
        '<visual><global offwidth="1280" offheight="960"/></visual>'
        f"<worldbody>{light}{''.join(world)}</worldbody>"
        f"<deformable>{flex}</deformable>"
        f"<equality>{hose_eq}{coupling}{capture_xml(capture_sites)}</equality>"
        f"{f'<actuator>{actuators}</actuator>' if actuators else ''}"
        "</mujoco>"
    )


@dataclass(frozen=True)
class CellModel:
    """A scene's MJCF plus what the world needs to pose it."""

    xml: str
    layout: HoseLayout
    capture_sites: tuple[CaptureSite, ...]
    initial_m: F64Array
    """Initial hose shape (n+1, 3) in m, through the end clamps."""
    gripper_start: tuple[tuple[float, float, float], float] | None = None
    """TCP start position (3,) in m and yaw in rad, when the model has a gripper."""


def scene_model(
    scene: Scene,
    gripper: GripperGeometry | None,
    *,
    n_edges: int = 80,
    timestep_s: float = 0.001,
    tcp_start_m: tuple[float, float, float] | None = None,
) -> CellModel:
    """Build a scene's cell: the hose held by clip 1 and clip N, the rest capturable.

    Initial shape: straight through each end clip along its axis, and between them the
    planar ``span_curve`` of the scene's arc length, bowed towards the side where the
    intermediate clips lie (gravity then settles it).
    """
    cable = scene.cable
    arcs_clip = scene.clip_arcs_m()
    tmp_arcs = np.linspace(0.0, cable.length_m, n_edges + 1)
    first, last = scene.clips[0], scene.clips[-1]
    clamps = (
        Clamp(
            "clip_first_hold",
            first.position_m,
            first.heading_rad,
            arcs_clip[0],
            held_vertices(tmp_arcs, arcs_clip[0], first.held_length_m),
        ),
        Clamp(
            "clip_last_hold",
            last.position_m,
            last.heading_rad,
            arcs_clip[-1],
            held_vertices(tmp_arcs, arcs_clip[-1], last.held_length_m),
        ),
    )
    if set(clamps[0].vertices) & set(clamps[1].vertices):
        raise ValueError("the end clips hold overlapping vertices; use more edges")
    p_first = np.asarray(first.position_m)
    layout = make_layout(cable, n_edges, clamps, p_first - np.array([arcs_clip[0], 0, 0]))
    sites = tuple(
        CaptureSite(i, arcs_clip[i], held_vertices(layout.arcs_m, arcs_clip[i], c.held_length_m))
        for i, c in enumerate(scene.clips)
        if 0 < i < len(scene.clips) - 1
    )
    for s in sites:
        if layout.pinned & set(s.vertices):
            raise ValueError(f"clip {s.clip_index + 1} is too close to an end clip")
    initial = initial_shape(scene, layout)
    if gripper is not None and tcp_start_m is None:
        mid = 0.5 * (p_first + np.asarray(scene.clips[1].position_m))
        top = max(c.position_m[2] for c in scene.clips) + 0.12
        tcp_start_m = (float(mid[0]), float(mid[1]), float(top))
    grip = None
    if gripper is not None and tcp_start_m is not None:
        grip = GripperSpec(gripper, tcp_start_m, first.heading_rad)
    xml = build_xml(
        layout,
        clips=scene.clips,
        capture_sites=sites,
        obstacles=scene.obstacles,
        gripper=grip,
        timestep_s=timestep_s,
        model_name=scene.name,
    )
    start = None if grip is None else (grip.start_m, grip.start_yaw_rad)
    return CellModel(xml, layout, sites, initial, start)
