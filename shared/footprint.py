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
with it. In the horizontal frame of the gripper (x̂ along x_E's horizontal direction, ŷ
across), z_E's horizontal part is (a, c) (a = sin θ_p for a pure pitch, c = sin θ_r for a
pure roll), y_E's is (c·a/√(1 − c²), ·) and x_E's (·, 0). A point (x, y, h) of a body lies,
seen from above, within the box body's half sizes (h_x + h_y·a·c/√(1 − c²) + L·a,
h_y + L·c), L the reach along z_E of the part of the body that can meet the solid:
max(|lo_b|, min(hi_b, (z_h + r_h − z + ρ_b·sin θ)/cos θ)), sin θ = |(a, c)| the axis'
tilt (a point h up stands at least h·cos θ − ρ_b·sin θ above the TCP). The leaning reach
ρ_b' is that box's corner, whatever the yaw (a round body: ρ_b + L·sin θ), and the body's
bottom lies as low as min(lo_b, lo_b·cos θ) − ρ_b·sin θ. With a and c the largest over a
step, gaps and cores use ρ_b' for ρ_b. A body reaching up without end (`BodyStack.disc`,
the paper's point) does not lean.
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
    (negative: below it; a top may be +∞), horizontal reaches ρ_b (B,) in m; `boxes_m`
    (B, 2): a box body's half sizes along x_E and y_E (NaN for a round one, the default
    for all); `margin_m`: how much every reach has been widened by (`widened`)."""

    names: tuple[str, ...]
    bottoms_m: F64Array
    tops_m: F64Array
    reaches_m: F64Array
    boxes_m: F64Array | None = None
    margin_m: float = 0.0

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
        boxes = np.full((n, 2), np.nan) if self.boxes_m is None else np.asarray(self.boxes_m)
        if boxes.shape != (n, 2) or np.any(boxes <= 0):
            raise ValueError(f"boxes_m must be (B, 2) positive half sizes or NaN, got {boxes}")
        object.__setattr__(self, "bottoms_m", lo)
        object.__setattr__(self, "tops_m", hi)
        object.__setattr__(self, "reaches_m", reach)
        object.__setattr__(self, "boxes_m", boxes.astype(np.float64))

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
        return BodyStack(
            self.names,
            self.bottoms_m,
            self.tops_m,
            self.reaches_m + margin_m,
            self.boxes_m,
            self.margin_m + margin_m,
        )


@dataclass(frozen=True)
class Lean:
    """The largest lean of the approach axis during a step (module docstring): the largest
    horizontal components a of z_E along x_E's horizontal direction and c across it."""

    pitch_sin: float = 0.0
    roll_sin: float = 0.0

    def __post_init__(self) -> None:
        for name, value in (("pitch_sin", self.pitch_sin), ("roll_sin", self.roll_sin)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be finite and >= 0, got {value}")
        if self.pitch_sin**2 + self.roll_sin**2 >= 1.0:
            raise ValueError(
                f"the lean ({self.pitch_sin}, {self.roll_sin}) must tilt the axis less than 90°"
            )

    @property
    def tilt_sin(self) -> float:
        """sin θ of the axis' tilt from vertical: |(a, c)|."""
        return math.hypot(self.pitch_sin, self.roll_sin)

    @property
    def tilt_cos(self) -> float:
        """cos θ."""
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


def leaning_reaches(stack: BodyStack, heights_m: F64Array, lean: Lean) -> F64Array:
    """ρ_b' per (…, B) for lean heights L (…, B) (module docstring): a box's
    |(h_x + h_y·a·c/√(1 − c²) + L·a, h_y + L·c)|, a round body's ρ_b + L·|(a, c)|."""
    a, c = lean.pitch_sin, lean.roll_sin
    if a == 0.0 and c == 0.0:
        return np.broadcast_to(stack.reaches_m, np.shape(heights_m)).astype(np.float64)
    boxes = np.full((len(stack.names), 2), np.nan) if stack.boxes_m is None else stack.boxes_m
    hx, hy = boxes[:, 0], boxes[:, 1]
    bare = stack.reaches_m - stack.margin_m
    cross = np.nan_to_num(hy) * a * c / math.sqrt(1.0 - c * c)
    box = np.hypot(np.nan_to_num(hx) + cross + heights_m * a, np.nan_to_num(hy) + heights_m * c)
    round_ = bare + heights_m * lean.tilt_sin
    return np.asarray(np.where(np.isnan(hx), round_, box) + stack.margin_m, dtype=np.float64)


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
    z_body = z_m + lowest_bottoms(stack, lean)  # (B,)
    z_top = tops[:, 2, None]
    height = np.maximum(z_top + radii[:, None] - z_body[None, :], 0.0)
    above_cylinder = np.clip(z_body[None, :] - z_top, 0.0, None)  # 0 under rule A
    section = np.sqrt(np.clip(radii[:, None] ** 2 - above_cylinder**2, 0.0, None))
    return height, np.where(height > 0.0, section, 0.0)


def lowest_bottoms(stack: BodyStack, lean: Lean) -> F64Array:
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
) -> Growth:
    """Every solid's grown core against the whole gripper at TCP height z_m (`Growth`),
    each body leaning by up to `lean`."""
    tops = np.asarray(tops_m, dtype=np.float64).reshape(-1, 3)
    radii = np.asarray(radii_m, dtype=np.float64).reshape(-1)
    height, section = meet(tops, radii, z_m, stack, lean)
    met = height > 0.0
    leaning = _lean_heights(stack, tops[:, 2] + radii, np.full((1, 1), z_m), lean)  # (M, B)
    per_body = np.where(met, section + leaning_reaches(stack, leaning, lean), np.nan)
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
    points_m: F64Array,
    tops_m: F64Array,
    radii_m: F64Array,
    stack: BodyStack,
    lean: Lean = UPRIGHT,
) -> F64Array:
    """Horizontal gap between each body and each solid, (n, M, B) in m, for (n, 3) TCP
    points: |p − p_h|_xy − r_b(z) − ρ_b' (ρ_b upright), +∞ where body b passes above h."""
    pts = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    tops = np.asarray(tops_m, dtype=np.float64).reshape(-1, 3)
    radii = np.asarray(radii_m, dtype=np.float64).reshape(-1)
    z_tcp = pts[:, None, None, 2]
    z_body = z_tcp + lowest_bottoms(stack, lean)[None, None, :]  # (n, 1, B)
    z_top = tops[None, :, None, 2]
    above = np.clip(z_body - z_top, 0.0, None)
    section2 = radii[None, :, None] ** 2 - above**2
    section = np.sqrt(np.clip(section2, 0.0, None))
    dxy = np.linalg.norm(pts[:, None, :2] - tops[None, :, :2], axis=2)[:, :, None]
    leaning = _lean_heights(stack, tops[:, 2] + radii, z_tcp, lean)  # (n, M, B)
    gap = dxy - section - leaning_reaches(stack, leaning, lean)
    return np.asarray(np.where(section2 > 0.0, gap, np.inf), dtype=np.float64)
