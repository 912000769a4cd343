"""A one-shot push of the hose between the pads, for tests of recovery (docs/faults.md).

The stretch between the pads, ``pad_length_m`` of arc centred where the hose passes
closest to the TCP, is moved by the whole displacement d. On each side the push fades
out over the free hose up to the nearest vertex something holds (an end clip's pinned
vertices, a capturing clip's connected ones) with w(t) = 3t² − 2t³, t = 1 at the pads,
0 at the hold: the shape of an elastic beam clamped at the hold whose other end is moved
by d with its slope kept (Euler–Bernoulli, w'''' = 0). A side with no hold (a free hose
end) moves rigidly (w = 1). The moved vertices' velocities are zeroed; physics then
resolves the rest (contacts push back what went into a solid, the edge equality the arc
length). A push may not carry the hose's centre past a pad's face while it is still beside
the fingers: MuJoCo would resolve that overlap to whichever side is nearer, through the pad.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import numpy.typing as npt

from services.sim_cell.hose_truth import HoseTruth
from shared import rotations
from shared.arrays import F64Array
from shared.gripper import GripperGeometry

BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class Push:
    """What a disturbance did: the hose's arc between the pads (m), the displacement (3,)
    in {W} and in {E} (m), and how many vertices it moved (weight > 0)."""

    arc_m: float
    displacement_w_m: F64Array
    displacement_e_m: F64Array
    moved: int
    reach_m: tuple[float, float]
    """Arc length over which the push fades out before and after the pads (m)."""
    qpos_index: npt.NDArray[np.intp]
    """The qpos entries of the moved vertices (3 per vertex): what a hold keeps in place."""
    dof_index: npt.NDArray[np.intp]
    """Their qvel entries, in the same order."""


def out_of_fingers_m(gripper: GripperGeometry, cable_radius_m: float) -> F64Array:
    """The push (3,) in {E}, m, that takes the hose out of the fingers: straight down by
    h_pad/2 − z_fingertips + 2·r_cable, so a hose whose centre lay anywhere up to the pads'
    top edge ends with its top at least r_cable below the fingertips."""
    drop = 0.5 * gripper.pad_height_m - gripper.finger_bottom_m + 2.0 * cable_radius_m
    return np.array([0.0, 0.0, -drop])


def nearest_arc_m(points_m: F64Array, arcs_m: F64Array, target_m: F64Array) -> float:
    """Rest arc length (m) of the polyline point (n+1, 3) closest to ``target_m`` (3,)."""
    a, e = points_m[:-1], np.diff(points_m, axis=0)
    t = np.clip(np.einsum("ij,ij->i", target_m - a, e) / np.einsum("ij,ij->i", e, e), 0.0, 1.0)
    gaps = np.linalg.norm(a + t[:, None] * e - target_m, axis=1)
    k = int(np.argmin(gaps))
    return float(arcs_m[k] + t[k] * (arcs_m[k + 1] - arcs_m[k]))


def push_weights(
    arcs_m: F64Array, held: BoolArray, centre_arc_m: float, half_length_m: float
) -> tuple[F64Array, tuple[float, float]]:
    """Share (n+1,) of the push each vertex takes, and the fade length (m) on each side.

    1 within ``half_length_m`` of arc of ``centre_arc_m``, then 3t² − 2t³ down to 0 at the
    nearest held vertex on each side (``held`` (n+1,) bool), 1 up to a free end. ValueError
    when a held vertex lies between the pads.
    """
    lo, hi = centre_arc_m - half_length_m, centre_arc_m + half_length_m
    core = (arcs_m >= lo) & (arcs_m <= hi)
    if np.any(core & held):
        raise ValueError("the hose between the pads is held by a clip")
    w = core.astype(np.float64)
    reach = []
    for side, edge in ((arcs_m < lo, lo), (arcs_m > hi, hi)):
        holds = arcs_m[side & held]
        if len(holds) == 0:
            w[side] = 1.0
            reach.append(float(np.abs(arcs_m[side] - edge).max()) if np.any(side) else 0.0)
            continue
        support = float(holds.max() if edge == lo else holds.min())
        length = abs(edge - support)
        t = np.clip(1.0 - np.abs(arcs_m - edge) / length, 0.0, 1.0)
        between = side & ((arcs_m - support) * (edge - support) > 0)
        w[between] = 3.0 * t[between] ** 2 - 2.0 * t[between] ** 3
        reach.append(length)
    return w, (reach[0], reach[1])


def push_hose(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    hose: HoseTruth,
    held: BoolArray,
    tcp: tuple[F64Array, F64Array],
    gripper: GripperGeometry,
    opening_m: float,
    displacement_e_m: F64Array,
) -> Push:
    """Move the hose between the pads by ``displacement_e_m`` (3,) m in {E} (module doc).

    ``tcp`` is the TCP pose (position (3,) m, orientation (4,) wxyz), ``held`` (n+1,) the
    vertices that cannot move, ``opening_m`` the pads' distance. ValueError when no hose lies
    between the pads (its nearest point farther than r_cable from the pads' box), a held
    vertex does, or the push would carry it through a pad (module doc).
    """
    d_e = np.asarray(displacement_e_m, dtype=np.float64)
    if d_e.shape != (3,) or not np.all(np.isfinite(d_e)):
        raise ValueError(f"the displacement must be 3 finite numbers, got {d_e}")
    layout = hose.layout
    arcs, r = layout.arcs_m, layout.radius_m
    local = hose.in_frame(*tcp)
    centre = nearest_arc_m(local, arcs, np.zeros(3))
    nearest = np.array([np.interp(centre, arcs, local[:, a]) for a in range(3)])
    box = np.array(
        [0.5 * gripper.pad_length_m, 0.5 * max(opening_m, 0.0), 0.5 * gripper.pad_height_m]
    )
    if np.any(np.abs(nearest) > box + r):
        mm = np.round(nearest * 1000.0, 1).tolist()
        raise ValueError(f"no hose between the pads: its nearest point is at {mm} mm in {{E}}")
    moved_to = nearest + d_e
    if abs(moved_to[1]) >= box[1] and moved_to[2] >= gripper.finger_bottom_m - r:
        pad = 1 if moved_to[1] > 0 else 0
        raise ValueError(
            f"the push would carry the hose's centre through pad {pad} (to y = "
            f"{moved_to[1] * 1000:.1f} mm, its face at {box[1] * 1000:.1f} mm); out of the "
            "fingers is down, past the fingertips"
        )
    weights, reach = push_weights(arcs, held, centre, 0.5 * gripper.pad_length_m)
    d_w = rotations.matrix(tcp[1]) @ d_e
    free = hose.free_vertices
    moved = weights[free] > 0.0
    qpos = data.qpos[hose.free_qpos].reshape(-1, 3)
    qpos += weights[free][:, None] * d_w
    data.qpos[hose.free_qpos] = qpos.ravel()
    qvel = data.qvel[hose.free_dofs].reshape(-1, 3)
    qvel[moved] = 0.0
    data.qvel[hose.free_dofs] = qvel.ravel()
    mujoco.mj_forward(model, data)
    index = np.asarray(hose.free_qpos, dtype=np.intp).reshape(-1, 3)[moved].ravel()
    dofs = np.asarray(hose.free_dofs, dtype=np.intp).reshape(-1, 3)[moved].ravel()
    count = int(np.count_nonzero(weights > 0.0))
    return Push(centre, d_w, d_e.copy(), count, reach, index, dofs)
