"""Clips, obstacles and the table as MJCF, and the clips' capture equalities.

A clip is a post from the table up to just under the hose seat and two jaws beside it; its
geometry collides with the gripper only (``bits``). Intermediate clips capture the hose at
run time through inactive ``connect`` equalities, one per candidate vertex (solref 2e-4:
the held point sits 0.003 mm from the clip, and the routed shape is within 0.54 mm of the
same clip as pinned vertices; 2e-3 gave 0.24 and 0.89 mm).
"""

from __future__ import annotations

import numpy as np

from services.sim_cell.mjcf.bits import CLIP_BIT, FIXTURE_BIT, GRIPPER_BIT, HOSE_BIT
from services.sim_cell.mjcf.fmt import num, vec
from services.sim_cell.mjcf.layout import CaptureSite
from shared import rotations
from shared.scene import Clip, Obstacle


def capture_xml(sites: tuple[CaptureSite, ...]) -> str:
    return "".join(
        f'<connect name="cap{s.clip_index}_{v}" body1="hv{v}" body2="world" anchor="0 0 0" '
        'active="false" solref="0.0002 1" solimp="0.99 0.999 0.001"/>'
        for s in sites
        for v in s.vertices
    )


def clip_box_half_m(clip: Clip) -> tuple[float, float]:
    """Half-sizes (along the clip axis, across it) of a clip's body; its corners lie on r_i."""
    return 0.6 * clip.radius_m, 0.8 * clip.radius_m


def clip_xml(i: int, clip: Clip, cable_radius_m: float) -> str:
    """A clip: a post from the table up to just under the hose seat and two jaws beside it.

    The jaws leave a channel of the hose's diameter and reach 5 mm above the clip point.
    """
    hx, hy = clip_box_half_m(clip)
    px, py, pz = clip.position_m
    seat = pz - cable_radius_m - 0.001
    top = pz + 0.005
    jaw_hy = max(0.5 * (hy - cable_radius_m - 0.0005), 0.0005)
    jaw_y = hy - jaw_hy
    bits = f'contype="{CLIP_BIT}" conaffinity="{GRIPPER_BIT}"'
    rgba = 'rgba="0.2 0.4 0.9 1"'
    quat = vec(rotations.from_zyx(np.array([clip.heading_rad, 0.0, 0.0])))
    geoms = []
    if seat > 0.0:
        geoms.append(
            f'<geom name="clip{i}_post" type="box" size="{vec([hx, hy, 0.5 * seat])}" '
            f'pos="0 0 {num(0.5 * seat - pz)}" {bits} {rgba}/>'
        )
    half_jaw_z = 0.5 * (top - max(seat, 0.0))
    jaw_z = max(seat, 0.0) + half_jaw_z - pz
    for side, sign in (("a", -1.0), ("b", 1.0)):
        geoms.append(
            f'<geom name="clip{i}_jaw{side}" type="box" size="{vec([hx, jaw_hy, half_jaw_z])}" '
            f'pos="0 {num(sign * jaw_y)} {num(jaw_z)}" {bits} {rgba}/>'
        )
    return (
        f'<body name="clip{i}" pos="{vec([px, py, pz])}" quat="{quat}">{"".join(geoms)}'
        f'<site name="clip{i}_point" size="0.002" rgba="1 1 0 1"/></body>'
    )


def obstacle_xml(k: int, obstacle: Obstacle) -> str:
    x, y, top = obstacle.top_m
    r = obstacle.radius_m
    bits = f'contype="{FIXTURE_BIT}" conaffinity="{HOSE_BIT | GRIPPER_BIT}"'
    rgba = 'rgba="0.6 0.6 0.6 1"'
    parts = [f'<geom name="obstacle{k}_cap" type="sphere" size="{num(r)}" {bits} {rgba}/>']
    if top > 0.0:
        parts.append(
            f'<geom name="obstacle{k}_body" type="cylinder" size="{num(r)} {num(0.5 * top)}" '
            f'pos="0 0 {num(-0.5 * top)}" {bits} {rgba}/>'
        )
    return f'<body name="obstacle{k}" pos="{vec([x, y, top])}">{"".join(parts)}</body>'


def table_xml() -> str:
    """The table: the plane z = 0, touched by the hose and the gripper."""
    return (
        f'<geom name="table" type="plane" size="2 2 0.01" contype="{FIXTURE_BIT}" '
        f'conaffinity="{HOSE_BIT | GRIPPER_BIT}" rgba="0.8 0.8 0.75 1"/>'
    )
