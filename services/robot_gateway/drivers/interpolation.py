"""TCP targets along a planned path at the commanded speed: what the EGM loop streams.

A path is a start pose and n goal poses joined by linear moves. Each segment i takes

    T_i = max(L_i / v, θ_i / ω)                                   (1)

where L_i is its length in m, v the commanded speed in m/s, θ_i = 2·acos(|q_i · q_i+1|) the
rotation between its end orientations in rad and ω the rotation-speed limit in rad/s, so a
segment that mostly turns the tool does not spin it arbitrarily fast. Within a segment the
position moves linearly and the orientation by slerp (Shoemake 1985),

    p(u) = p_i + u (p_i+1 − p_i),
    q(u) = sin((1 − u) φ) / sin φ · q_i + sin(u φ) / sin φ · q_i+1,   cos φ = q_i · q_i+1   (2)

with u = (t − t_i) / T_i ∈ [0, 1] (`shared.rotations.slerp`). Before 0 the start pose, after
the end the last pose. The speed is constant along the whole path (the controller's EGM
filter smooths the corners); positions in m, quaternions (w, x, y, z), times in s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shared import rotations
from shared.arrays import F64Array


@dataclass(frozen=True)
class Trajectory:
    """A timed path: knots (n+1, 3) m, orientations (n+1, 4) wxyz, knot times (n+1,) s."""

    knots_m: F64Array
    quats_wxyz: F64Array
    knot_times_s: F64Array

    @property
    def duration_s(self) -> float:
        """Time from the start pose to the last goal pose."""
        return float(self.knot_times_s[-1])

    @property
    def goal_m(self) -> F64Array:
        """The last position, (3,) m."""
        goal: F64Array = self.knots_m[-1]
        return goal


def _unit_quats(q: F64Array) -> F64Array:
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(norm < 1e-9) or not np.all(np.isfinite(q)):
        raise ValueError("orientations must be finite non-zero quaternions")
    unit: F64Array = q / norm
    return unit


def plan_trajectory(
    start_m: F64Array,
    start_wxyz: F64Array,
    positions_m: F64Array,
    orientations_wxyz: F64Array,
    speed_m_s: float,
    max_rotation_rad_s: float,
) -> Trajectory:
    """Time the path from the start pose through `positions_m` (n, 3) with eq. (1)."""
    if not speed_m_s > 0.0 or not np.isfinite(speed_m_s):
        raise ValueError(f"speed_m_s must be > 0, got {speed_m_s}")
    if not max_rotation_rad_s > 0.0 or not np.isfinite(max_rotation_rad_s):
        raise ValueError(f"max_rotation_rad_s must be > 0, got {max_rotation_rad_s}")
    goals = np.asarray(positions_m, dtype=np.float64)
    goal_q = np.asarray(orientations_wxyz, dtype=np.float64)
    if goals.ndim != 2 or goals.shape[1] != 3 or goals.shape[0] < 1:
        raise ValueError(f"positions_m must be (n, 3) with n >= 1, got {goals.shape}")
    if goal_q.shape != (goals.shape[0], 4):
        raise ValueError(f"orientations_wxyz must be ({goals.shape[0]}, 4), got {goal_q.shape}")
    if not np.all(np.isfinite(goals)):
        raise ValueError("positions_m must be finite")
    knots = np.vstack([np.asarray(start_m, dtype=np.float64).reshape(1, 3), goals])
    quats = _unit_quats(np.vstack([np.asarray(start_wxyz, dtype=np.float64).reshape(1, 4), goal_q]))
    # q and −q are the same rotation: flip each one onto the hemisphere of its predecessor
    # so slerp takes the short way round.
    for i in range(1, quats.shape[0]):
        if float(np.dot(quats[i - 1], quats[i])) < 0.0:
            quats[i] = -quats[i]
    lengths = np.linalg.norm(np.diff(knots, axis=0), axis=1)
    angles = rotations.angle_between(quats[:-1], quats[1:])
    durations = np.maximum(lengths / speed_m_s, angles / max_rotation_rad_s)  # eq. (1)
    times = np.concatenate([[0.0], np.cumsum(durations)])
    return Trajectory(knots_m=knots, quats_wxyz=quats, knot_times_s=times)


def poses_at(traj: Trajectory, t_s: F64Array) -> tuple[F64Array, F64Array]:
    """Positions (m, 3) m and orientations (m, 4) wxyz at times `t_s` (m,) s, eq. (2)."""
    t = np.clip(np.asarray(t_s, dtype=np.float64).reshape(-1), 0.0, traj.duration_s)
    times = traj.knot_times_s
    n_seg = times.shape[0] - 1
    seg = np.clip(np.searchsorted(times, t, side="right") - 1, 0, n_seg - 1)
    span = times[seg + 1] - times[seg]
    u = np.where(span > 0.0, (t - times[seg]) / np.where(span > 0.0, span, 1.0), 1.0)
    u = np.clip(u, 0.0, 1.0)
    p0, p1 = traj.knots_m[seg], traj.knots_m[seg + 1]
    pos = p0 + u[:, None] * (p1 - p0)
    quat = rotations.slerp(traj.quats_wxyz[seg], traj.quats_wxyz[seg + 1], u)
    return pos, quat


def pose_at(traj: Trajectory, t_s: float) -> tuple[F64Array, F64Array]:
    """Position (3,) m and orientation (4,) wxyz at time `t_s` s: eq. (2) for one time.

    The same numbers as `poses_at` (to rounding), written for a single time because the
    EGM thread calls it on every packet.
    """
    times = traj.knot_times_s
    t = min(max(float(t_s), 0.0), traj.duration_s)
    n_seg = times.shape[0] - 1
    seg = min(max(int(np.searchsorted(times, t, side="right")) - 1, 0), n_seg - 1)
    t0, t1 = float(times[seg]), float(times[seg + 1])
    u = min(max((t - t0) / (t1 - t0), 0.0), 1.0) if t1 > t0 else 1.0
    p0, p1 = traj.knots_m[seg], traj.knots_m[seg + 1]
    pos: F64Array = p0 + u * (p1 - p0)
    quat = rotations.slerp_pair(traj.quats_wxyz[seg], traj.quats_wxyz[seg + 1], u)
    return pos, quat
