"""Rotations as unit quaternions (w, x, y, z), computed by scipy.spatial.transform.Rotation.

The project writes quaternions scalar first, q and −q being the same rotation; Euler angles
are (yaw, pitch, roll) in rad with R = Rz(yaw)·Ry(pitch)·Rx(roll), scipy's intrinsic "ZYX".
Every function takes one quaternion (4,) or a stack (..., 4) and broadcasts like numpy,
except ``slerp_pair``: the same interpolation for one pair and one fraction in closed form,
for loops that run per packet (a scipy call costs tens of µs; the EGM loops run at 250 Hz).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from shared.arrays import F64Array


def rotation(q_wxyz: F64Array) -> Rotation:
    """The scipy Rotation of quaternions (..., 4) wxyz (normalised by scipy)."""
    return Rotation.from_quat(np.asarray(q_wxyz, dtype=np.float64), scalar_first=True)


def quat(rot: Rotation) -> F64Array:
    """Quaternions (..., 4) wxyz of a Rotation, with w ≥ 0."""
    return np.asarray(rot.as_quat(canonical=True, scalar_first=True), dtype=np.float64)


def from_matrix(rot_m: F64Array) -> F64Array:
    """Quaternion (..., 4) wxyz, w ≥ 0, of rotation matrices (..., 3, 3) (orthonormal)."""
    return quat(Rotation.from_matrix(np.asarray(rot_m, dtype=np.float64), assume_valid=True))


def matrix(q_wxyz: F64Array) -> F64Array:
    """Rotation matrices (..., 3, 3) of quaternions (..., 4): columns are the frame's x, y, z."""
    return np.asarray(rotation(q_wxyz).as_matrix(), dtype=np.float64)


def from_zyx(yaw_pitch_roll_rad: F64Array) -> F64Array:
    """Quaternion (..., 4) wxyz, w ≥ 0, of R = Rz(yaw)·Ry(pitch)·Rx(roll); angles (..., 3)."""
    angles = np.asarray(yaw_pitch_roll_rad, dtype=np.float64)
    return quat(Rotation.from_euler("ZYX", angles))


def to_zyx(q_wxyz: F64Array) -> F64Array:
    """(yaw, pitch, roll) (..., 3) in rad of quaternions (..., 4); pitch in [−π/2, π/2].

    At pitch ±π/2 (gimbal lock) only yaw − roll (or yaw + roll) is defined: roll is 0 there.
    """
    angles = rotation(q_wxyz).as_euler("ZYX", suppress_warnings=True)
    return np.asarray(angles, dtype=np.float64)


def angle_between(q0_wxyz: F64Array, q1_wxyz: F64Array) -> F64Array:
    """Angle (...,) in rad, in [0, π], of the rotation taking q0 to q1."""
    turn = rotation(q0_wxyz).inv() * rotation(q1_wxyz)
    return np.asarray(turn.magnitude(), dtype=np.float64)


def slerp(q0_wxyz: F64Array, q1_wxyz: F64Array, fractions: F64Array) -> F64Array:
    """Spherical linear interpolation q0·(q0⁻¹q1)^u the shorter way round: (..., 4) wxyz.

    q0, q1 (..., 4) and u (...,) broadcast together (e.g. one pair and (g,) fractions, or
    (m, 4), (m, 4), (m,) row by row). The result lies on q0's hemisphere (q·q0 ≥ 0), so a
    path through quaternions of one hemisphere stays continuous in sign.
    """
    q0 = np.asarray(q0_wxyz, dtype=np.float64)
    q1 = np.asarray(q1_wxyz, dtype=np.float64)
    u = np.asarray(fractions, dtype=np.float64)
    shape = np.broadcast_shapes(q0.shape[:-1], q1.shape[:-1], u.shape)
    if q0.ndim == 1 and q1.ndim == 1:  # one pair: one turn, scaled (fewer scipy calls)
        r0 = rotation(q0)
        turn = (r0.inv() * rotation(q1)).as_rotvec()  # angle in [0, π]: the shorter way
        steps = u.reshape(-1, 1) * turn
    else:
        r0 = rotation(np.broadcast_to(q0, (*shape, 4)).reshape(-1, 4))
        r1 = rotation(np.broadcast_to(q1, (*shape, 4)).reshape(-1, 4))
        steps = np.broadcast_to(u, shape).reshape(-1, 1) * (r0.inv() * r1).as_rotvec()
    out = np.asarray((r0 * Rotation.from_rotvec(steps)).as_quat(scalar_first=True))
    out = out.reshape(*shape, 4)
    out *= np.where(np.sum(out * q0, axis=-1, keepdims=True) < 0.0, -1.0, 1.0)
    return out


_LINEAR_BELOW = 1e-9
"""sin φ below this: the two quaternions coincide and the linear blend is exact."""


def slerp_pair(q0_wxyz: F64Array, q1_wxyz: F64Array, u: float) -> F64Array:
    """``slerp`` for one pair (4,) and one fraction: (4,) wxyz on q0's hemisphere.

    Shoemake: q = sin((1 − u)φ)/sin φ · q0 + sin(uφ)/sin φ · q1, cos φ = q0·q1, with q1
    flipped onto q0's hemisphere first (the shorter way round); q0, q1 are normalised.
    """
    q0 = np.asarray(q0_wxyz, dtype=np.float64)
    q1 = np.asarray(q1_wxyz, dtype=np.float64)
    q0 = q0 / math.sqrt(float(q0 @ q0))
    q1 = q1 / math.sqrt(float(q1 @ q1))
    cos_phi = float(q0 @ q1)
    if cos_phi < 0.0:
        q1, cos_phi = -q1, -cos_phi
    phi = math.acos(min(cos_phi, 1.0))
    sin_phi = math.sin(phi)
    if sin_phi < _LINEAR_BELOW:
        w0, w1 = 1.0 - u, u
    else:
        w0, w1 = math.sin((1.0 - u) * phi) / sin_phi, math.sin(u * phi) / sin_phi
    q = w0 * q0 + w1 * q1
    out: F64Array = q / math.sqrt(float(q @ q))
    return out
