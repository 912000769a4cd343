"""The repulsive bumps R_h of clips and obstacles (paper Section V, rules A, B, C).

Every clip and obstacle h is the solid of method.md: a vertical cylinder of radius r_h up
to the height z_h of its top point p_h, capped by a hemisphere of radius r_h (apex at
z_h + r_h). The gripper hangs from the wrist above the TCP, so what it can hit is the part
of the solid above the TCP's height z_E. Seen from above, that part is a disc of radius
r_f (its section at z_E) carrying a solid of height H_h:

- A) z_E ≤ z_h: the cylinder from z_E to z_h plus the whole hemisphere:
  H_h = z_h + r_h − z_E, r_f = r_h.
- B) z_h < z_E ≤ z_h + r_h: only the hemisphere's cap above z_E:
  H_h = z_h + r_h − z_E (< r_h), r_f = sqrt(r_h² − (z_E − z_h)²).
- C) z_E > z_h + r_h: nothing is above the TCP: no repulsion (H_h = 0).

So in every case H_h = max(z_h + r_h − z_E, 0): the height of the solid above the TCP.

The TCP is a point but the gripper is not: the field keeps the TCP out of the solid grown
by the reach of every gripper body that meets it, the core r_c = max_b (r_b + ρ_b)
(`shared.footprint`: the configuration-space obstacle; a point gripper gives the bare
section r_f). The falloff distance d_h must exceed r_c (`field.build_field` measures it
from there). Each solid may have its own d_h (the paper indexes it by h: a tall fixture
may want a wider region than a clip); without one it takes the field's.

The bump R_h is H_h (times `repulsive_gain`) times a profile g:

- inside the core (ρ < r_c, ρ the horizontal distance to the axis):
  g = 1 − κ + κ·(1 − (ρ/r_c)²)², a low dome with its peak g = 1 on the axis, so that the
  gradient never vanishes inside the solid and pushes a point that got in back out;
- in the falloff ring: g = (1 − κ)·(1 − S(t)), S(t) = 3t² − 2t³ the cubic smoothstep,
  t = (ρ − r_c)·m/(d_h − r_c);
- where t ≥ 1: g = 0.

g is C¹ everywhere (its slope is zero at the core's edge and at t = 1), so the analytic
gradient is continuous. κ = `DOME` = 0.2.

m is 1 for a round bump. A reshaped one (`reshape.py`) comes with k = Γ_1/Γ_2 ≥ 1, Γ_1 =
2·d_h: its repulsive region's outline is to be an oval of half-axes d_h along φ (the unit
direction from the TCP to O_T) and Γ_2/2 = d_h/k across it. The core itself stays round:
it is the solid grown by the gripper, and squeezing it would let the gripper into it. So only the
ring is thinned, and never below a tenth of its width (`MIN_RING`): the outline across φ
is o = max(d_h/k, r_c + MIN_RING·(d_h − r_c)), and the ring's own stretch is
k_r = (d_h − r_c)/(o − r_c) ≥ 1. Then m = |(u·φ, k_r·u·φ⊥)|/|u|, u = (x, y) − p_h: the
ring keeps its width d_h − r_c along φ and is k_r times thinner across it, so its outer
edge is the oval of half-axes d_h and o. (See `reshape.py` for how this departs from the
paper's Figure 7.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from shared.arrays import F64Array

DOME = 0.2
"""κ: the fraction of a bump's height spent on the dome inside its core."""

MIN_RING = 0.1
"""Across φ a reshaped ring keeps at least this fraction of its width d_h − r_c."""


@dataclass(frozen=True)
class Obstruction:
    """A clip or an obstacle: the top point p_h of its cylinder's axis, its radius r_h and
    its own falloff distance d_h (None: the field's `FieldParams.falloff_m`)."""

    top_m: F64Array
    radius_m: float
    falloff_m: float | None = None

    def __post_init__(self) -> None:
        top = np.asarray(self.top_m, dtype=np.float64)
        if top.shape != (3,) or not np.all(np.isfinite(top)):
            raise ValueError(f"top_m must be a finite (3,) point, got {self.top_m!r}")
        if not (np.isfinite(self.radius_m) and self.radius_m > 0):
            raise ValueError(f"radius_m must be finite and > 0, got {self.radius_m}")
        if self.falloff_m is not None and not (
            np.isfinite(self.falloff_m) and self.falloff_m > self.radius_m
        ):
            raise ValueError(
                f"falloff_m must be finite and > radius_m ({self.radius_m}), got {self.falloff_m}"
            )
        object.__setattr__(self, "top_m", top)

    def falloff_or(self, default_m: float) -> float:
        """d_h: this solid's own, or `default_m`."""
        return default_m if self.falloff_m is None else self.falloff_m


def solid_above(tops_m: F64Array, radii_m: F64Array, z_e_m: float) -> tuple[F64Array, F64Array]:
    """Rules A/B/C: height H_h and section radius r_f of each solid's part above z_E.

    tops_m (M, 3), radii_m (M,); returns (H (M,), r_f (M,)) in m, both 0 under rule C.
    """
    z_top = tops_m[:, 2]
    height = np.maximum(z_top + radii_m - z_e_m, 0.0)
    above_cylinder = np.clip(z_e_m - z_top, 0.0, None)  # 0 under rule A
    section = np.sqrt(np.clip(radii_m**2 - above_cylinder**2, 0.0, None))
    section = np.where(height > 0.0, section, 0.0)
    return height, section


@dataclass(frozen=True)
class Bumps:
    """The active repulsive bumps (rules A/B; rule-C solids are left out), in arrays.

    centres_xy_m (M, 2), heights_m (M,) = gain·H_h, cores_m (M,) = r_c (the grown core),
    falloffs_m (M,) = d_h, major (2,) = φ, stretch (M,) = k = Γ_1/Γ_2 ≥ 1 (1 = round).
    """

    centres_xy_m: F64Array
    heights_m: F64Array
    cores_m: F64Array
    falloffs_m: F64Array
    major: F64Array
    stretch: F64Array

    @property
    def reach_m(self) -> float:
        """The largest d_h: no bump acts farther than this from its axis (0 without bumps)."""
        return float(self.falloffs_m.max()) if len(self.falloffs_m) else 0.0

    @property
    def minor(self) -> F64Array:
        """φ⊥, φ turned by +90°."""
        return np.array([-self.major[1], self.major[0]])

    @cached_property
    def ring_stretch(self) -> F64Array:
        """k_r (M,) ≥ 1: how much thinner each ring is across φ than along it."""
        width = self.falloffs_m - self.cores_m
        across = np.maximum(self.falloffs_m / self.stretch, self.cores_m + MIN_RING * width)
        return np.asarray(width / (across - self.cores_m), dtype=np.float64)

    def across_reach_m(self) -> F64Array:
        """How far each repulsive region reaches across φ: o = r_c + (d_h − r_c)/k_r, (M,)."""
        return np.asarray(
            self.cores_m + (self.falloffs_m - self.cores_m) / self.ring_stretch, dtype=np.float64
        )

    def _parts(self, xy_m: F64Array) -> tuple[F64Array, ...]:
        """For (N, 2) points against every bump, (N, M): along, across, ρ, N = |(a, k_r·c)|."""
        u = xy_m[:, None, :] - self.centres_xy_m[None, :, :]
        along = u @ self.major
        across = u @ self.minor
        rho = np.hypot(along, across)
        stretched = np.hypot(along, self.ring_stretch * across)
        return along, across, rho, stretched

    def each(self, xy_m: F64Array) -> F64Array:
        """R_h of every bump at (..., 2) points: (..., M) in m."""
        flat = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
        _, _, rho, stretched = self._parts(flat)
        r_c, width = self.cores_m, self.falloffs_m - self.cores_m
        dome = 1.0 - DOME + DOME * (1.0 - (rho / r_c) ** 2) ** 2
        m = stretched / np.maximum(rho, 1e-300)
        t = np.clip((rho - r_c) * m / width, 0.0, 1.0)
        ring = (1.0 - DOME) * (1.0 - t * t * (3.0 - 2.0 * t))
        out = np.where(rho < r_c, dome, ring) * self.heights_m
        return np.asarray(out.reshape((*np.shape(xy_m)[:-1], len(self.heights_m))))

    def value(self, xy_m: F64Array) -> F64Array:
        """Σ_h R_h at (..., 2) points, (...) in m."""
        return np.asarray(self.each(xy_m).sum(axis=-1), dtype=np.float64)

    def gradient(self, xy_m: F64Array) -> F64Array:
        """∇ Σ_h R_h at (..., 2) points, (..., 2), by the chain rule (see `gradient_at`)."""
        flat = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
        along, across, rho, stretched = self._parts(flat)
        r_c, width, k2 = self.cores_m, self.falloffs_m - self.cores_m, self.ring_stretch**2
        # dome: ∇g = −4κ(1 − ρ²/r_c²)/r_c² · u
        dome_w = -4.0 * DOME * (1.0 - (rho / r_c) ** 2) / r_c**2
        dome_a, dome_c = dome_w * along, dome_w * across
        # ring: t = e·m/W, e = ρ − r_c, m = N/ρ; ∇(e·m) = m·∇e + e·∇m
        safe = np.maximum(rho, r_c)
        m = stretched / safe
        e = rho - r_c
        t = np.clip(e * m / width, 0.0, 1.0)
        dg_dt = -(1.0 - DOME) * 6.0 * t * (1.0 - t) / width
        n_safe = np.maximum(stretched, 1e-300)
        dm_a = along / (n_safe * safe) - stretched * along / safe**3
        dm_c = k2 * across / (n_safe * safe) - stretched * across / safe**3
        ring_a = dg_dt * (m * along / safe + e * dm_a)
        ring_c = dg_dt * (m * across / safe + e * dm_c)
        inside = rho < r_c
        g_a = (np.where(inside, dome_a, ring_a) * self.heights_m).sum(axis=1)
        g_c = (np.where(inside, dome_c, ring_c) * self.heights_m).sum(axis=1)
        grad = g_a[:, None] * self.major + g_c[:, None] * self.minor
        return np.asarray(grad.reshape((*np.shape(xy_m)[:-1], 2)), dtype=np.float64)

    @cached_property
    def _columns(self) -> tuple[F64Array, F64Array]:
        c = self.centres_xy_m
        return np.ascontiguousarray(c[:, 0]), np.ascontiguousarray(c[:, 1])

    @cached_property
    def _lists(
        self,
    ) -> tuple[list[float], list[float], list[float], list[float], list[float], list[float]]:
        c = self.centres_xy_m
        return (
            c[:, 0].tolist(),
            c[:, 1].tolist(),
            self.heights_m.tolist(),
            self.cores_m.tolist(),
            self.ring_stretch.tolist(),
            self.falloffs_m.tolist(),
        )

    def nearby(self, x_m: float, y_m: float, radius_m: float) -> list[int]:
        """Indices of the bumps whose axis lies within radius_m of (x, y) (vectorised)."""
        if len(self.heights_m) == 0:
            return []
        cx_arr, cy_arr = self._columns
        dx = cx_arr - x_m
        dy = cy_arr - y_m
        return list(np.flatnonzero(dx * dx + dy * dy < radius_m**2).tolist())

    def gradient_at(
        self,
        x_m: float,
        y_m: float,
        candidates: list[int] | None = None,
        senses: dict[int, float] | None = None,
    ) -> tuple[float, float]:
        """∇ Σ_h R_h at one point, the same formulas as `gradient`, for the planner's loop.

        Only bumps within their d_h of the point contribute (m ≥ 1, so t ≥ (ρ − r_c)/(d_h −
        r_c)): `candidates` (default: `nearby(x, y, reach_m)`) must include every such bump;
        the few are summed as scalars. `senses` {h: s_h = ±1} adds the vortex to those
        bumps, ∇R_h + s_h·J·∇R_h, J the quarter turn about +z (`vortex.py`).
        """
        near = self.nearby(x_m, y_m, self.reach_m) if candidates is None else candidates
        if not near:
            return 0.0, 0.0
        cx, cy, heights, cores, ring, falloffs = self._lists
        mx, my = float(self.major[0]), float(self.major[1])
        gx = gy = 0.0
        for h in near:
            d_h = falloffs[h]
            ux, uy = x_m - cx[h], y_m - cy[h]
            a = ux * mx + uy * my
            b = -ux * my + uy * mx
            rho = math.hypot(a, b)
            if rho >= d_h:
                continue
            r_c = cores[h]
            if rho < r_c:
                w = -4.0 * DOME * (1.0 - (rho / r_c) ** 2) / r_c**2
                g_a, g_b = w * a, w * b
            else:
                k2 = ring[h] ** 2
                n = math.sqrt(a * a + k2 * b * b)
                m = n / rho
                width = d_h - r_c
                e = rho - r_c
                t = e * m / width
                if t >= 1.0:
                    continue
                dg_dt = -(1.0 - DOME) * 6.0 * t * (1.0 - t) / width
                g_a = dg_dt * (m * a / rho + e * (a / (n * rho) - n * a / rho**3))
                g_b = dg_dt * (m * b / rho + e * (k2 * b / (n * rho) - n * b / rho**3))
            g_a *= heights[h]
            g_b *= heights[h]
            if senses is not None and h in senses:  # J commutes with the turn to (φ, φ⊥)
                s = senses[h]
                g_a, g_b = g_a - s * g_b, g_b + s * g_a
            gx += g_a * mx - g_b * my
            gy += g_a * my + g_b * mx
        return gx, gy
