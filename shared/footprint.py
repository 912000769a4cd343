"""The gripper as bodies stacked along the approach axis z_E, and how each meets a solid (pure).

Body b spans the heights [z + lo_b, z + hi_b] for a TCP at height z (z_E vertical) and
reaches ρ_b from the TCP's axis seen from above: the circumradius of its horizontal
footprint, so the bound holds whatever the gripper's yaw. A solid h is the vertical cylinder
of radius r_h up to z_h capped by a hemisphere (apex z_h + r_h; method.md). A solid only
narrows upwards, so a body meets it where the body's bottom z_b = z + lo_b is; per body,
the paper's rules A/B/C at z_b:

- A) z_b ≤ z_h: H_b = z_h + r_h − z_b, section r_b = r_h;
- B) z_h < z_b < z_h + r_h: H_b = z_h + r_h − z_b, r_b = sqrt(r_h² − (z_b − z_h)²);
- C) z_b ≥ z_h + r_h: the body passes above the solid (H_b = 0, no section).

Seen from above, the TCP positions where body b touches the solid form the disc of radius
r_b + ρ_b round the solid's axis (the solid grown by the body's reach). The solid's grown
core is the largest of these over the bodies it meets, r_c = max_b (r_b + ρ_b). The lowest
body meets every solid any body meets, with the widest section: its H and r_b are the
solid's height H_h and section r_f as the field uses them (for a point gripper at the TCP,
lo = 0, the paper's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from shared.arrays import F64Array

I64Array = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class BodyStack:
    """B bodies along z_E: names, bottoms lo_b (B,) and tops hi_b (B,) above the TCP in m
    (negative: below it; a top may be +∞), horizontal reaches ρ_b (B,) in m."""

    names: tuple[str, ...]
    bottoms_m: F64Array
    tops_m: F64Array
    reaches_m: F64Array

    def __post_init__(self) -> None:
        lo = np.asarray(self.bottoms_m, dtype=np.float64).reshape(-1)
        hi = np.asarray(self.tops_m, dtype=np.float64).reshape(-1)
        reach = np.asarray(self.reaches_m, dtype=np.float64).reshape(-1)
        n = len(self.names)
        if n < 1 or not (len(lo) == len(hi) == len(reach) == n):
            raise ValueError(f"need one bottom, top and reach per body, got {n} names")
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(reach))):
            raise ValueError("body bottoms and reaches must be finite")
        if np.any(reach < 0) or np.any(~(hi > lo)):
            raise ValueError("every body needs reach >= 0 and top > bottom")
        object.__setattr__(self, "bottoms_m", lo)
        object.__setattr__(self, "tops_m", hi)
        object.__setattr__(self, "reaches_m", reach)

    @classmethod
    def disc(cls, reach_m: float = 0.0, name: str = "tcp") -> BodyStack:
        """One body from the TCP up, reaching `reach_m`: the paper's point gripper at 0."""
        return cls((name,), np.zeros(1), np.full(1, math.inf), np.full(1, float(reach_m)))

    @property
    def lowest(self) -> int:
        """Index of the body with the lowest bottom (the first of equals)."""
        return int(np.argmin(self.bottoms_m))

    def tilted(self, tilt_rad: float) -> BodyStack:
        """Bounds of the same bodies with the approach axis up to `tilt_rad` from vertical
        (rotated about a horizontal axis through the TCP): a point at height h and ρ from
        the axis moves to at most ρ·cos θ + |h|·sin θ from it and by ρ·sin θ up or down, so
        ρ_b' = ρ_b·cos θ + max(|lo_b|, |hi_b|)·sin θ, lo_b' = min(lo_b, lo_b·cos θ) − ρ_b·sin θ.
        A body reaching up without end (`disc`, the paper's point) keeps its reach."""
        if not (math.isfinite(tilt_rad) and 0.0 <= tilt_rad < 0.5 * math.pi):
            raise ValueError(f"tilt_rad must be in [0, π/2), got {tilt_rad}")
        if tilt_rad == 0.0:
            return self
        c, s = math.cos(tilt_rad), math.sin(tilt_rad)
        lo, hi, reach = self.bottoms_m, self.tops_m, self.reaches_m
        bounded = np.isfinite(hi)
        height = np.where(bounded, np.maximum(np.abs(lo), np.abs(np.where(bounded, hi, 0.0))), 0.0)
        return BodyStack(
            self.names,
            np.where(bounded, np.minimum(lo, lo * c) - reach * s, lo),
            np.where(bounded, np.maximum(hi, hi * c) + reach * s, hi),
            np.where(bounded, reach * c + height * s, reach),
        )

    def widened(self, margin_m: float) -> BodyStack:
        """The same bodies, every reach grown by `margin_m` (≥ 0)."""
        if not (math.isfinite(margin_m) and margin_m >= 0):
            raise ValueError(f"margin_m must be finite and >= 0, got {margin_m}")
        return BodyStack(self.names, self.bottoms_m, self.tops_m, self.reaches_m + margin_m)


def meet(
    tops_m: F64Array, radii_m: F64Array, z_m: float, stack: BodyStack
) -> tuple[F64Array, F64Array]:
    """Rules A/B/C per body: (H_b, r_b), both (M, B) in m, 0 where body b clears solid h.

    tops_m (M, 3) the solids' top points p_h, radii_m (M,), z_m the TCP's height.
    """
    tops = np.asarray(tops_m, dtype=np.float64).reshape(-1, 3)
    radii = np.asarray(radii_m, dtype=np.float64).reshape(-1)
    z_body = z_m + stack.bottoms_m  # (B,)
    z_top = tops[:, 2, None]
    height = np.maximum(z_top + radii[:, None] - z_body[None, :], 0.0)
    above_cylinder = np.clip(z_body[None, :] - z_top, 0.0, None)  # 0 under rule A
    section = np.sqrt(np.clip(radii[:, None] ** 2 - above_cylinder**2, 0.0, None))
    return height, np.where(height > 0.0, section, 0.0)


@dataclass(frozen=True)
class Growth:
    """Each solid against the whole gripper (module docstring), arrays (M,) in m.

    heights_m: H_h (the lowest body's H_b); sections_m: r_f (its r_b); cores_m: r_c =
    max_b (r_b + ρ_b) over the bodies met (0 where none is); extra_m: r_c less the lowest
    body's r_b + ρ_b (≥ 0: how much farther than the fingers a taller body reaches round
    the solid); governing: the index of the body that sets r_c (−1 where none);
    body_cores_m (M, B): r_b + ρ_b per body, NaN where body b clears the solid.
    """

    heights_m: F64Array
    sections_m: F64Array
    cores_m: F64Array
    extra_m: F64Array
    governing: I64Array
    body_cores_m: F64Array

    @property
    def active(self) -> BoolArray:
        """Solids met by some body (rules A/B for the lowest one), (M,)."""
        return np.asarray(self.heights_m > 0.0)


def grow(tops_m: F64Array, radii_m: F64Array, z_m: float, stack: BodyStack) -> Growth:
    """Every solid's grown core against the whole gripper at TCP height z_m (`Growth`)."""
    height, section = meet(tops_m, radii_m, z_m, stack)
    met = height > 0.0
    per_body = np.where(met, section + stack.reaches_m[None, :], np.nan)
    any_met = met.any(axis=1)
    filled = np.where(met, per_body, -np.inf)
    governing = np.where(any_met, np.argmax(filled, axis=1), -1).astype(np.int64)
    cores = np.where(any_met, filled.max(axis=1, initial=-np.inf), 0.0)
    low = stack.lowest
    base = section[:, low] + stack.reaches_m[low]
    extra = np.where(any_met, np.maximum(cores - base, 0.0), 0.0)
    return Growth(
        heights_m=np.asarray(height[:, low], dtype=np.float64),
        sections_m=np.asarray(section[:, low], dtype=np.float64),
        cores_m=np.asarray(cores, dtype=np.float64),
        extra_m=np.asarray(extra, dtype=np.float64),
        governing=governing,
        body_cores_m=np.asarray(per_body, dtype=np.float64),
    )


def gaps_by_body_m(
    points_m: F64Array, tops_m: F64Array, radii_m: F64Array, stack: BodyStack
) -> F64Array:
    """Horizontal gap between each body and each solid, (n, M, B) in m, for (n, 3) TCP
    points: |p − p_h|_xy − r_b(z) − ρ_b, +∞ where body b passes above solid h."""
    pts = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    tops = np.asarray(tops_m, dtype=np.float64).reshape(-1, 3)
    radii = np.asarray(radii_m, dtype=np.float64).reshape(-1)
    z_body = pts[:, None, None, 2] + stack.bottoms_m[None, None, :]  # (n, 1, B)
    z_top = tops[None, :, None, 2]
    above = np.clip(z_body - z_top, 0.0, None)
    section2 = radii[None, :, None] ** 2 - above**2
    section = np.sqrt(np.clip(section2, 0.0, None))
    dxy = np.linalg.norm(pts[:, None, :2] - tops[None, :, :2], axis=2)[:, :, None]
    gap = dxy - section - stack.reaches_m[None, None, :]
    return np.asarray(np.where(section2 > 0.0, gap, np.inf), dtype=np.float64)
