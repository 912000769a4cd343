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

Lean (`Lean`): the fingers keep x_E along the cable, so the approach axis pitches and rolls
with it. A point of a body at (x, y, h) in {E} lies, seen from above, at the projection of
x·x_E + y·y_E (within ρ_b of the TCP's axis) plus h·(z_E)_xy. With a and c the largest
horizontal components of z_E along x̂ and ŷ during the step (x̂ the horizontal direction of
x_E, ŷ across it; a = sin θ_p for a pure pitch, c = sin θ_r for a pure roll), the footprint
lies in the disc ρ_b swept over the rectangle [±L·a] × [±L·c], L the reach along z_E of the
part of the body that can meet the solid: max(|lo_b|, min(hi_b, (z_h + r_h − z +
ρ_b·sin θ)/cos θ)), sin θ = |(a, c)| bounding the axis' tilt (a point h up stands at least
h·cos θ − ρ_b·sin θ above the TCP, and a bottom as low as min(lo_b, lo_b·cos θ) − ρ_b·sin θ).
The gap to a solid is then the distance from its axis to that rectangle, less r_b + ρ_b; a
round core seen from a point in direction u (unit, from the axis) is r_b + ρ_b +
L·(a·|u·x̂| + c·|u·ŷ|). A body reaching up without end (`BodyStack.disc`, the paper's
point) does not lean.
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

    def widened(self, margin_m: float) -> BodyStack:
        """The same bodies, every reach grown by `margin_m` (≥ 0)."""
        if not (math.isfinite(margin_m) and margin_m >= 0):
            raise ValueError(f"margin_m must be finite and >= 0, got {margin_m}")
        return BodyStack(self.names, self.bottoms_m, self.tops_m, self.reaches_m + margin_m)


@dataclass(frozen=True)
class Lean:
    """The largest lean of the approach axis during a step (module docstring): the largest
    horizontal components of z_E along x̂ (`pitch_sin`) and across it (`roll_sin`), and
    x̂, the horizontal direction of x_E that frames them (unit (2,))."""

    pitch_sin: float = 0.0
    roll_sin: float = 0.0
    x_dir: tuple[float, float] = (1.0, 0.0)

    def __post_init__(self) -> None:
        for name, value in (("pitch_sin", self.pitch_sin), ("roll_sin", self.roll_sin)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be finite and >= 0, got {value}")
        if self.pitch_sin**2 + self.roll_sin**2 >= 1.0:
            raise ValueError(
                f"the lean ({self.pitch_sin}, {self.roll_sin}) must tilt the axis less than 90°"
            )
        norm = math.hypot(*self.x_dir)
        if not (math.isfinite(norm) and norm > 1e-9):
            raise ValueError(f"x_dir must be a non-zero horizontal direction, got {self.x_dir}")
        object.__setattr__(self, "x_dir", (self.x_dir[0] / norm, self.x_dir[1] / norm))

    @property
    def frame(self) -> F64Array:
        """(2, 2): rows x̂ and ŷ (x̂ turned by +90°)."""
        x, y = self.x_dir
        return np.array([[x, y], [-y, x]])

    @property
    def tilt_sin(self) -> float:
        """A bound on sin θ, θ the axis' tilt from vertical: |(a, c)|."""
        return math.hypot(self.pitch_sin, self.roll_sin)

    @property
    def tilt_cos(self) -> float:
        """The matching bound on cos θ from below."""
        return math.sqrt(1.0 - self.tilt_sin**2)


UPRIGHT = Lean()
"""No lean: the approach axis vertical (the paper's)."""


def _lean_heights(stack: BodyStack, apex_m: F64Array, z_m: F64Array, lean: Lean) -> F64Array:
    """L per (…, M, B): how far from the TCP along z_E the part of each body reaches that can
    meet each solid (a point h up stands at least h·cos θ − ρ_b·sin θ above the TCP), 0 for
    a body without end; apex_m (M,) the solids' apexes, z_m (…, 1, 1) the TCP heights."""
    up = (apex_m[:, None] - z_m + stack.reaches_m * lean.tilt_sin) / lean.tilt_cos
    height = np.maximum(np.abs(stack.bottoms_m), np.clip(np.minimum(stack.tops_m, up), 0.0, None))
    return np.asarray(np.where(np.isfinite(stack.tops_m), height, 0.0), dtype=np.float64)


def meet(
    tops_m: F64Array,
    radii_m: F64Array,
    z_m: float,
    stack: BodyStack,
    lean: Lean = UPRIGHT,
) -> tuple[F64Array, F64Array]:
    """Rules A/B/C per body: (H_b, r_b), both (M, B) in m, 0 where body b clears solid h.

    tops_m (M, 3) the solids' top points p_h, radii_m (M,), z_m the TCP's height; each
    body's bottom as low as it can lean.
    """
    tops = np.asarray(tops_m, dtype=np.float64).reshape(-1, 3)
    radii = np.asarray(radii_m, dtype=np.float64).reshape(-1)
    z_body = z_m + _bottoms(stack, lean)  # (B,)
    z_top = tops[:, 2, None]
    height = np.maximum(z_top + radii[:, None] - z_body[None, :], 0.0)
    above_cylinder = np.clip(z_body[None, :] - z_top, 0.0, None)  # 0 under rule A
    section = np.sqrt(np.clip(radii[:, None] ** 2 - above_cylinder**2, 0.0, None))
    return height, np.where(height > 0.0, section, 0.0)


def _bottoms(stack: BodyStack, lean: Lean) -> F64Array:
    """The lowest a leaning body's bottom can be, min(lo_b, lo_b·cos θ) − ρ_b·sin θ, (B,);
    bodies without end do not lean."""
    lo = stack.bottoms_m
    dropped = np.minimum(lo, lo * lean.tilt_cos) - stack.reaches_m * lean.tilt_sin
    return np.asarray(np.where(np.isfinite(stack.tops_m), dropped, lo))


@dataclass(frozen=True)
class Growth:
    """Each solid against the whole gripper (module docstring), arrays (M,) in m.

    heights_m: H_h (the lowest body's H_b); sections_m: r_f (its r_b); cores_m: r_c =
    max_b (r_b + ρ_b + lean) over the bodies met (0 where none is); extra_m: r_c less the
    lowest body's upright r_b + ρ_b (≥ 0: how much farther than the fingers the gripper
    reaches round the solid); governing: the index of the body that sets r_c (−1 where
    none); body_cores_m (M, B): each body's core, NaN where body b clears the solid.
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


def grow(
    tops_m: F64Array,
    radii_m: F64Array,
    z_m: float,
    stack: BodyStack,
    lean: Lean = UPRIGHT,
    seen_from_xy_m: F64Array | None = None,
) -> Growth:
    """Every solid's grown core against the whole gripper at TCP height z_m (`Growth`).

    With a lean, a core is the footprint's extent towards the points `seen_from_xy_m`
    ((K, 2), or (M, K, 2) per solid; the largest over them; every direction when None).
    """
    tops = np.asarray(tops_m, dtype=np.float64).reshape(-1, 3)
    radii = np.asarray(radii_m, dtype=np.float64).reshape(-1)
    height, section = meet(tops, radii, z_m, stack, lean)
    met = height > 0.0
    leaning = _lean_heights(stack, tops[:, 2] + radii, np.full((1, 1), z_m), lean)  # (M, B)
    support = _support(tops[:, :2], lean, seen_from_xy_m)  # (M,)
    per_body = np.where(
        met, section + stack.reaches_m[None, :] + leaning * support[:, None], np.nan
    )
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


def _support(centres_xy_m: F64Array, lean: Lean, seen_from_xy_m: F64Array | None) -> F64Array:
    """a·|u·x̂| + c·|u·ŷ| per solid (M,), the largest over the directions u from its axis to
    the points ((K, 2) for every solid, or (M, K, 2) each its own); |(a, c)| (every
    direction) without points or for a point on the axis."""
    worst = lean.tilt_sin
    if seen_from_xy_m is None or worst == 0.0:
        return np.full(len(centres_xy_m), worst)
    pts = np.asarray(seen_from_xy_m, dtype=np.float64)
    pts = np.broadcast_to(pts, (len(centres_xy_m), *pts.shape[-2:]))
    u = pts - centres_xy_m[:, None, :]  # (M, K, 2)
    norm = np.linalg.norm(u, axis=2)
    local = u @ lean.frame.T  # (M, K, 2): along x̂, ŷ
    along = np.abs(local[..., 0]) * lean.pitch_sin + np.abs(local[..., 1]) * lean.roll_sin
    per = np.where(norm > 1e-9, along / np.maximum(norm, 1e-12), worst)
    return np.asarray(per.max(axis=1), dtype=np.float64)


def nearest_on_segment_xy(
    start_xy_m: F64Array, end_xy_m: F64Array, points_xy_m: F64Array
) -> F64Array:
    """The point of the segment start–end (2,) nearest each of the points (M, 2), (M, 2)."""
    a = np.asarray(start_xy_m, dtype=np.float64)
    d = np.asarray(end_xy_m, dtype=np.float64) - a
    length2 = float(d @ d)
    p = np.asarray(points_xy_m, dtype=np.float64).reshape(-1, 2)
    t = np.zeros(len(p)) if length2 < 1e-18 else np.clip((p - a) @ d / length2, 0.0, 1.0)
    return np.asarray(a + t[:, None] * d, dtype=np.float64)


def gaps_by_body_m(
    points_m: F64Array,
    tops_m: F64Array,
    radii_m: F64Array,
    stack: BodyStack,
    lean: Lean = UPRIGHT,
) -> F64Array:
    """Horizontal gap between each body and each solid, (n, M, B) in m, for (n, 3) TCP
    points: the distance from the solid's axis to the body's leaning footprint (module
    docstring; |p − p_h|_xy − r_b(z) − ρ_b upright), +∞ where body b passes above solid h."""
    pts = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    tops = np.asarray(tops_m, dtype=np.float64).reshape(-1, 3)
    radii = np.asarray(radii_m, dtype=np.float64).reshape(-1)
    z_tcp = pts[:, None, None, 2]
    z_body = z_tcp + _bottoms(stack, lean)[None, None, :]  # (n, 1, B)
    z_top = tops[None, :, None, 2]
    above = np.clip(z_body - z_top, 0.0, None)
    section2 = radii[None, :, None] ** 2 - above**2
    section = np.sqrt(np.clip(section2, 0.0, None))
    local = (tops[None, :, :2] - pts[:, None, :2]) @ lean.frame.T  # (n, M, 2)
    leaning = _lean_heights(stack, tops[:, 2] + radii, z_tcp, lean)  # (n, M, B)
    off_x = np.clip(np.abs(local[..., 0, None]) - leaning * lean.pitch_sin, 0.0, None)
    off_y = np.clip(np.abs(local[..., 1, None]) - leaning * lean.roll_sin, 0.0, None)
    gap = np.hypot(off_x, off_y) - section - stack.reaches_m[None, None, :]
    return np.asarray(np.where(section2 > 0.0, gap, np.inf), dtype=np.float64)
