"""The parallel gripper as MJCF, built from the cell's `shared.gripper.GripperGeometry`.

The description the planner keeps clear, so the two cannot disagree. A body at the TCP with
slide x, y, z and hinges z, y, x (yaw, pitch, roll; the pose is T(p)·Rz·Ry·Rx), servos on
all six whose setpoints MuJoCo integrates from commanded rates (with velocity feed-forward),
gravity compensated, carrying every block (palm, housing, wrist: a box or a cylinder geom
named after the block, from its bottom to its top above the TCP); two fingers (from
`finger_bottom_m` up to the palm) on slide joints along the TCP's y axis, coupled by a joint
equality (q1 = q0, a parallel gripper's linkage), with actuators whose gains the world
switches between force and position control; pads (boxes, 20 × 16 mm in the simulated
cell) with their own contact solref ``0.004 2`` and solimp ``.95 .99 .001``, friction 0.5,
elliptic cones (../shared/docs/sim-notes.md).
"""

from __future__ import annotations

from dataclasses import dataclass

from services.sim_cell.mjcf.bits import CLIP_BIT, FIXTURE_BIT, GRIPPER_BIT, HOSE_BIT
from services.sim_cell.mjcf.fmt import num, vec
from services.sim_cell.mjcf.hose import HOSE_FRICTION
from shared.gripper import Block, GripperGeometry

PALM_MASS_KG = 0.5
FINGER_MASS_KG = 0.05
PALM_KP_N_PER_M = 2.0e4
PALM_KV_N_S_PER_M = 2.0e2
PALM_KP_N_M_PER_RAD = 40.0
PALM_KV_N_M_S_PER_RAD = 0.4
FINGER_KP_N_PER_M = 2.0e3
FINGER_KV_N_S_PER_M = 10.0


@dataclass(frozen=True)
class GripperSpec:
    """The gripper to build: its geometry and the TCP's start pose (position (3,) m, yaw rad)."""

    geometry: GripperGeometry
    start_m: tuple[float, float, float]
    start_yaw_rad: float = 0.0


FINGER_COUPLING = (
    '<joint name="finger_coupling" joint1="finger1" joint2="finger0" polycoef="0 1 0 0 0" '
    'solref="0.002 1" solimp="0.99 0.999 0.001"/>'
)
"""The fingers move together (q1 = q0), as a parallel gripper's linkage makes them: a load
across the fingers goes into the palm instead of pushing one finger open."""


def _block_xml(block: Block, bits: str) -> str:
    """One block of the gripper as a geom on the TCP body: a box or a vertical cylinder."""
    half_z = 0.5 * (block.top_m - block.bottom_m)
    pos = f'pos="0 0 {num(block.bottom_m + half_z)}"'
    if block.radius_m is not None:
        shape = f'type="cylinder" size="{num(block.radius_m)} {num(half_z)}"'
    else:
        shape = f'type="box" size="{vec([block.half_x_m or 0.0, block.half_y_m or 0.0, half_z])}"'
    return f'<geom name="{block.name}" {shape} {pos} {bits} rgba="0.3 0.3 0.3 1"/>'


def gripper_xml(spec: GripperSpec) -> tuple[str, str]:
    """(worldbody part, actuator part) of the gripper."""
    g = spec.geometry
    bits = f'contype="{GRIPPER_BIT}" conaffinity="{HOSE_BIT | FIXTURE_BIT | CLIP_BIT}"'
    pad_contact = (
        'priority="1" solref="0.004 2" solimp="0.95 0.995 0.001" condim="3" '
        f'friction="{HOSE_FRICTION} 0.005 0.0001"'
    )
    half_open = 0.5 * g.max_opening_m
    finger_bottom = g.finger_bottom_m
    finger_half_z = 0.5 * (g.palm.bottom_m - finger_bottom)
    finger_cz = finger_bottom + finger_half_z
    palm_cz = 0.5 * (g.palm.bottom_m + g.palm.top_m)
    fingers = []
    for k, sign in ((0, -1.0), (1, 1.0)):
        pad_y = sign * 0.5 * g.pad_thickness_m
        fin_y = sign * (g.pad_thickness_m + 0.5 * g.finger_thickness_m)
        fingers.append(
            f'<body name="finger{k}" gravcomp="1">'
            f'<joint name="finger{k}" type="slide" axis="0 {num(sign)} 0" '
            f'range="0 {num(half_open)}" limited="true" damping="2"/>'
            f'<inertial pos="0 {num(fin_y)} {num(finger_cz)}" mass="{FINGER_MASS_KG}" '
            'diaginertia="2e-5 2e-5 2e-5"/>'
            f'<geom name="pad{k}" type="box" pos="0 {num(pad_y)} 0" '
            f'size="{vec([0.5 * g.pad_length_m, 0.5 * g.pad_thickness_m, 0.5 * g.pad_height_m])}" '
            f'{bits} {pad_contact} rgba="0.1 0.8 0.1 1"/>'
            f'<geom name="finger{k}_body" type="box" pos="0 {num(fin_y)} {num(finger_cz)}" '
            f'size="{vec([0.5 * g.finger_width_m, 0.5 * g.finger_thickness_m, finger_half_z])}" '
            f'{bits} friction="{HOSE_FRICTION} 0.005 0.0001" rgba="0.3 0.3 0.3 1"/>'
            "</body>"
        )
    joints = "".join(
        f'<joint name="tcp_{n}" type="{t}" axis="{a}" damping="{d}"/>'
        for n, t, a, d in (
            ("x", "slide", "1 0 0", 0),
            ("y", "slide", "0 1 0", 0),
            ("z", "slide", "0 0 1", 0),
            ("yaw", "hinge", "0 0 1", 0),
            ("pitch", "hinge", "0 1 0", 0),
            ("roll", "hinge", "1 0 0", 0),
        )
    )
    body = (
        f'<body name="tcp" pos="0 0 0" gravcomp="1">{joints}'
        f'<inertial pos="0 0 {num(palm_cz)}" mass="{PALM_MASS_KG}" diaginertia="1e-3 1e-3 1e-3"/>'
        f"{''.join(_block_xml(b, bits) for b in g.blocks)}"
        '<site name="tcp" size="0.002" rgba="1 0 0 1"/>'
        f"{''.join(fingers)}</body>"
    )
    # Palm: per joint a servo whose setpoint is its own activation, integrated from the
    # commanded rate (dyntype integrator: act' = ctrl), force kp·(act − q) − kv·q', plus
    # a velocity feed-forward kv·ctrl. Both controls stay constant along a linear move,
    # so MuJoCo advances the setpoint itself and the world can step in chunks.
    gains = {"x": (PALM_KP_N_PER_M, PALM_KV_N_S_PER_M)}
    gains["y"] = gains["z"] = gains["x"]
    gains["yaw"] = gains["pitch"] = gains["roll"] = (PALM_KP_N_M_PER_RAD, PALM_KV_N_M_S_PER_RAD)
    act = []
    for n, (kp, kv) in gains.items():
        act.append(
            f'<general name="tcp_{n}" joint="tcp_{n}" dyntype="integrator" gainprm="{kp}" '
            f'biasprm="0 {-kp} {-kv}" biastype="affine"/>'
        )
    for k in (0, 1):
        act.append(
            f'<general name="finger{k}" joint="finger{k}" gainprm="{FINGER_KP_N_PER_M}" '
            f'biasprm="0 {-FINGER_KP_N_PER_M} {-FINGER_KV_N_S_PER_M}" biastype="affine" '
            'forcelimited="true" forcerange="-20 20"/>'
        )
    for n, (_, kv) in gains.items():
        act.append(f'<general name="tcp_{n}_ff" joint="tcp_{n}" gainprm="{kv}"/>')
    return body, "".join(act)
