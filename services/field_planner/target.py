"""The stationary point O_T of the attractive field (paper Section V; method.md).

- O_L = p_E + Δχ·x_E: Δχ ahead along the TCP's x axis (the local shape's prediction).
- O_G = the first point of S_F past the TCP (by arc length) whose coordinate along x_E,
  measured from p_E, is Δχ (`CableCurve.ahead`). When S_F ends before getting Δχ ahead,
  O_G is the end of S_F and `Target.global_at_curve_end` says so.
- O_T = (W_L·O_L + W_G·O_G)/(W_L + W_G). Without a global shape (curve None), O_T = O_L
  whatever the weights. The μ rule is applied later, by the field (`attractive.mu_rule`).
- `out_of_cores`: where the cable runs within the gripper's reach of a solid (the fingers'
  for a low solid, the palm's for one taller than the palm's bottom), O_T on it lies
  inside that solid's grown core, where the TCP may never be; the planner would stop at the
  edge of the core, short of a target it cannot reach, and report no progress. O_T is
  moved straight out of the core, to its edge, instead: the gripper goes as near the
  cable's predicted point as it may and pushes the cable aside, away from the solid
  (method.md leaves the case open; the paper's Configuration I has the cable enter a
  clip's region; docs/gripper-in-the-field.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from services.field_planner.repulsive import Obstruction
from shared.arrays import F64Array
from shared.curve import CableCurve
from shared.footprint import UPRIGHT, BodyStack, Lean, grow

_OUT_OF_CORE_PASSES = 8


@dataclass(frozen=True)
class Target:
    """O_L, O_G (None without a curve) and its arc on S_F, and the blended O_T, all (3,) m."""

    local_m: F64Array
    global_m: F64Array | None
    global_arc_m: float | None
    global_at_curve_end: bool
    target_m: F64Array


def find_target(
    tcp_position_m: F64Array,
    tcp_x_axis: F64Array,
    lookahead_m: float,
    curve: CableCurve | None,
    tcp_arc_m: float,
    w_local: float,
    w_global: float,
) -> Target:
    """O_L, O_G and O_T for a TCP at p_E (3,) with unit x axis x_E (3,) and look-ahead Δχ."""
    if not (np.isfinite(lookahead_m) and lookahead_m > 0):
        raise ValueError(f"lookahead_m must be finite and > 0, got {lookahead_m}")
    if not (w_local >= 0 and w_global >= 0 and w_local + w_global > 0):
        raise ValueError(f"weights must be >= 0 with a positive sum, got {w_local}, {w_global}")
    p_e = np.asarray(tcp_position_m, dtype=np.float64)
    x_e = np.asarray(tcp_x_axis, dtype=np.float64)
    o_l = p_e + lookahead_m * x_e
    if curve is None:
        return Target(o_l, None, None, False, o_l.copy())
    found = curve.ahead(p_e, x_e, lookahead_m, tcp_arc_m)
    if found is None:
        arc, at_end = curve.length_m, True
        o_g = curve.point(arc)
    else:
        o_g, arc = found
        at_end = False
    o_t = (w_local * o_l + w_global * o_g) / (w_local + w_global)
    return Target(o_l, np.asarray(o_g, dtype=np.float64), float(arc), at_end, o_t)


def out_of_cores(
    target_m: F64Array,
    tcp_position_m: F64Array,
    obstructions: Sequence[Obstruction],
    gripper: BodyStack,
    lean: Lean = UPRIGHT,
) -> F64Array:
    """O_T (3,) moved horizontally out of every solid's grown core, to its edge.

    A core is the solid grown by every body of `gripper`, leaning by up to `lean`, that
    meets it at the lower of the TCP's and the target's heights (`shared.footprint.grow`,
    as the field decides it; the reaches include the field's margin). O_T is pushed
    radially away from the solid's axis (away from the TCP if it sits on the axis); a push
    out of one core can land in another, so this repeats a few times; a target that stays
    inside (between overlapping cores) is returned where the last push left it, and the
    planner reports no progress towards it. The height is unchanged.
    """
    o_t = np.array(target_m, dtype=np.float64)
    if not obstructions:
        return o_t
    p_e = np.asarray(tcp_position_m, dtype=np.float64)
    tops = np.array([ob.top_m for ob in obstructions])
    radii = np.array([ob.radius_m for ob in obstructions])
    cores = grow(tops, radii, min(float(p_e[2]), float(o_t[2])), gripper, lean).cores_m
    for _ in range(_OUT_OF_CORE_PASSES):
        offsets = o_t[None, :2] - tops[:, :2]
        dist = np.linalg.norm(offsets, axis=1)
        inside = np.flatnonzero(dist < cores)
        if inside.size == 0:
            break
        h = int(inside[np.argmax(cores[inside] - dist[inside])])  # the deepest first
        away = offsets[h] if dist[h] > 1e-9 else p_e[:2] - tops[h, :2]
        norm = float(np.linalg.norm(away))
        away = away / norm if norm > 1e-9 else np.array([1.0, 0.0])
        # a hair past the edge, so the point tests outside on the next pass
        o_t[:2] = tops[h, :2] + away * cores[h] * (1.0 + 1e-9)
    return o_t
