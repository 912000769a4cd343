"""EGM pose targets as moves of the simulated robot: one straight move per EGM cycle.

In pose mode the controller takes each target the PC answers with and servos the TCP to
it within about a cycle. The simulated robot instead moves its setpoint along straight
lines at a commanded speed (`sim/cmd` kind "follow"; a new follow replaces the running
move and starts from the setpoint). Forwarding every target as a one-pose follow whose
speed covers, within one EGM cycle T, the larger of the distances from the previous target
(where the setpoint is once it kept up) and from the measured TCP (near where it is when it
fell behind, e.g. two targets applied in one simulation cycle),

    v = clip(max(|p_k − p_{k−1}|, |p_k − p_meas|) / T, v_min, v_max)            (1)

makes the setpoint reach each target within the cycle, and catch up within a cycle when it
lagged, as the controller's servo would (its filter aside). v_min only keeps the speed
positive for a target that does not move; v_max is the simulated robot's limit.
"""

from __future__ import annotations

import numpy as np

from shared.arrays import F64Array


def follow_speed_m_s(
    target_m: F64Array,
    previous_target_m: F64Array,
    measured_m: F64Array,
    period_s: float,
    *,
    min_speed_m_s: float = 1e-3,
    max_speed_m_s: float = 0.5,
) -> float:
    """Eq. (1): the speed that reaches `target_m` (3,) m within one cycle of `period_s` s."""
    if not period_s > 0.0:
        raise ValueError(f"period_s must be > 0, got {period_s}")
    if not 0.0 < min_speed_m_s <= max_speed_m_s:
        raise ValueError(
            f"need 0 < min_speed_m_s ({min_speed_m_s}) <= max_speed_m_s ({max_speed_m_s})"
        )
    target = np.asarray(target_m, dtype=np.float64)
    reach_m = max(
        float(np.linalg.norm(target - np.asarray(previous_target_m, dtype=np.float64))),
        float(np.linalg.norm(target - np.asarray(measured_m, dtype=np.float64))),
    )
    if not np.isfinite(reach_m):
        raise ValueError("target, previous target and measured position must be finite")
    return min(max(reach_m / period_s, min_speed_m_s), max_speed_m_s)
