"""Elliptical reshaping of overlapping repulsive regions (paper Section V, Figure 7).

The paper: where two or more bumps overlap and the TCP is near them, their horizontal
sections become ellipses with major axis Γ_1h = 2r_h along φ, the direction from the TCP
to O_T, and minor axis Γ_2h = 2r_h²/|p_E − p_h| (kept ≥ Γ_min) across it, which opens a
valley between close obstacles along the way the cable goes. Γ_min = 2r_h means no
reshaping (method.md).

Which r_h. The paper uses r_h for two things: the solid's radius (rules A/B/C) and, in
Figure 7 and Section VI, the repulsive region's radius: its Configuration III sweeps Γ_min
from 10 cm (the green path of Figure 9f, stuck: not reshaped) down to 5 cm, with repulsive
regions of radius 5 cm (Configuration II states it; III keeps the defaults). So Γ_min =
2r_h = 10 cm is "no reshaping" only if r_h there is the falloff distance d_h. We take it
so: Γ_1h = 2·d_h, Γ_2h = max(2·d_h²/|p_E − p_h|, Γ_min), capped at Γ_1h (an ellipse never
widens across φ), |p_E − p_h| the 3-D distance to the top point. The stretch is
k = Γ_1h/Γ_2h ≥ 1, and the repulsive region's outline becomes an oval of half-axes d_h
along φ and Γ_2h/2 across it.

What is never squeezed. The solid's section r_f, grown by the gripper's reach into the
core r_c (`repulsive.py`), stays round: squeezing it would let the gripper into the solid.
Here Γ_2h/2 is kept ≥ r_f; `repulsive.Bumps` keeps the outline across φ at least a tenth
of the ring's width outside the core, so only the falloff ring is thinned. A valley opens
between two obstacles once their outlines across φ fall below half their distance, and the
fingers still cannot reach either solid.

Our definitions of the paper's two conditions:
- overlap: the repulsive discs of two active bumps intersect, |p_h − p_j|_xy < d_h + d_j
  (2·d_h when they share the field's d_h);
- near: the bump can be met during this planning step, |p_E − p_h|_xy < |O_T − p_E|_xy + d_h
  (the TCP travels about |O_T − p_E|_xy and a bump reaches d_h from its axis).
A bump is reshaped when it is near and overlaps another near bump.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from shared.arrays import F64Array

BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class Reshaping:
    """Per bump: k = Γ_1/Γ_2 ≥ 1 (1 = round), Γ_2/2 in m, and which bumps were reshaped."""

    stretch: F64Array
    half_gamma2_m: F64Array
    reshaped: BoolArray


def motion_direction(
    tcp_position_m: F64Array, target_m: F64Array, fallback_xy: F64Array
) -> F64Array:
    """φ as a horizontal unit vector from p_E to O_T; `fallback_xy` when O_T is straight above."""
    d = np.asarray(target_m[:2] - tcp_position_m[:2], dtype=np.float64)
    n = float(np.linalg.norm(d))
    if n > 1e-9:
        return d / n
    f = np.asarray(fallback_xy, dtype=np.float64)
    nf = float(np.linalg.norm(f))
    return f / nf if nf > 1e-9 else np.array([1.0, 0.0])


def reshape(
    centres_xy_m: F64Array,
    tops_m: F64Array,
    sections_m: F64Array,
    tcp_position_m: F64Array,
    target_m: F64Array,
    falloff_m: float | F64Array,
    gamma_min_m: float,
    enabled: bool,
) -> Reshaping:
    """Figure 7 for M active bumps: centres (M, 2), tops (M, 3), section radii r_f (M,),
    falloff distances d_h (one for all, or (M,)).

    r_h of the paper's ellipse is the falloff d_h (module docstring); Γ_2/2 ≥ r_f.
    """
    m = len(sections_m)
    d_h = np.broadcast_to(np.asarray(falloff_m, dtype=np.float64), (m,))
    round_half = d_h.copy()
    if not enabled or m < 2:
        return Reshaping(np.ones(m), round_half, np.zeros(m, dtype=bool))
    reach = float(np.linalg.norm(target_m[:2] - tcp_position_m[:2])) + d_h
    near = np.linalg.norm(centres_xy_m - tcp_position_m[:2], axis=1) < reach
    gap = np.linalg.norm(centres_xy_m[:, None, :] - centres_xy_m[None, :, :], axis=2)
    overlap = (gap < d_h[:, None] + d_h[None, :]) & near[None, :] & ~np.eye(m, dtype=bool)
    reshaped = near & overlap.any(axis=1)
    distance = np.maximum(np.linalg.norm(tops_m - tcp_position_m, axis=1), 1e-9)
    half_gamma2 = np.maximum(d_h**2 / distance, gamma_min_m / 2.0)  # Γ_2/2
    half_gamma2 = np.clip(half_gamma2, sections_m, d_h)  # r_f ≤ Γ_2/2 ≤ Γ_1/2
    half_gamma2 = np.where(reshaped, half_gamma2, round_half)
    return Reshaping(d_h / half_gamma2, half_gamma2, reshaped)
