"""The total potential field P of paper Section V: attraction plus (mirrored) repulsion.

P = A + Σ_h R_h when A has a minimum at O_T (z_OT < z_E): the planner descends.
When A has a maximum (z_OT > z_E) the bumps are mirrored about the plane z = z_E into pits,
P = A − Σ_h R_h, and the planner climbs. Either way a bump pushes the planner away.

Which part of a solid counts (rules A/B/C) is decided at the lowest height the TCP takes
during the step, min(z_E, z_OT): the paper's z_E when climbing, and, when descending, the
height the TCP ends at, so that a solid the TCP would sink next to is not missed. The
mirror plane stays z = z_E, as in the paper.

The whole gripper (`shared.footprint`, method.md "The whole gripper"): the rules are judged
for every body of the stack at its own height. A solid's bump has the height H_h of the
solid above the gripper's lowest point and the grown core r_c = max_b (r_b + ρ_b) over the
bodies it meets (the palm's reach for a solid taller than the palm's bottom, the fingers'
below it). The falloff d_h is the scene's for the lowest body (the fingers) and is measured
from the grown core: a taller body that reaches e = r_c − (r_f + ρ_fingers) farther round
the solid moves the whole profile out by e, d_h' = d_h + e, so the ring keeps the width
d_h − r_f − ρ_fingers the scene chose (docs/gripper-in-the-field.md). A point gripper
(`BodyStack.disc()`) is the paper's field.

The TCP's height along the path is not P itself: the bumps are a device to steer the
horizontal motion, and following them up (or, mirrored, down into pits) would drive the
gripper into the table or the cable off its clips. The TCP height follows the attractive
part alone, remapped so it starts at z_E and ends at z_OT:
z(x, y) = z_E + (z_OT − z_E)·clip((G(x, y) − G(p_E)) / (1 − G(p_E)), 0, 1),
G the Gaussian factor of equation (3). This is the field's value along the path with the
repulsion taken out and the Gaussian's offset at p_E removed (A(p_E) ≠ z_E in general).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from services.field_planner.attractive import AttractiveField, attractive_field, mu_rule
from services.field_planner.repulsive import Bumps, Obstruction
from services.field_planner.reshape import BoolArray, motion_direction, reshape
from shared.arrays import F64Array
from shared.footprint import UPRIGHT, BodyStack, Lean, grow
from shared.params import FieldParams


@dataclass(frozen=True)
class PotentialField:
    """P over the horizontal plane; every method takes (..., 2) or (..., 3) points in m.

    `active` (len(obstructions),) marks the solids with a bump (rules A/B for some body);
    `sections_m` and `reshaped` (one per active bump) are their r_f and whether they were
    reshaped; `body_cores_m` (one row per active bump, one column per body of `gripper`)
    is each body's r_b + ρ_b (NaN where the body passes above the solid).
    """

    attractive: AttractiveField
    bumps: Bumps
    tcp_position_m: F64Array
    target_m: F64Array
    obstructions: tuple[Obstruction, ...]
    active: BoolArray
    sections_m: F64Array
    reshaped: BoolArray
    gripper: BodyStack
    body_cores_m: F64Array

    @property
    def ascending(self) -> bool:
        """True when A has a maximum at O_T (z_OT > z_E): bumps become pits, the planner climbs."""
        return self.attractive.depth_m > 0

    @property
    def repulsion_sign(self) -> float:
        """+1 for bumps, −1 for the mirrored pits."""
        return -1.0 if self.ascending else 1.0

    def value(self, points_m: F64Array) -> F64Array:
        """P = A ± Σ R_h at the points' (x, y), shape (...), in m."""
        xy = _xy(points_m)
        return self.attractive.value(xy) + self.repulsion_sign * self.bumps.value(xy)

    def gradient(self, points_m: F64Array) -> F64Array:
        """∇P (analytic) at the points' (x, y), shape (..., 2)."""
        xy = _xy(points_m)
        return self.attractive.gradient(xy) + self.repulsion_sign * self.bumps.gradient(xy)

    def repulsive(self, points_m: F64Array) -> F64Array:
        """The (mirrored) repulsive part ± Σ R_h alone, shape (...), in m."""
        return self.repulsion_sign * self.bumps.value(_xy(points_m))

    def uphill(self, points_m: F64Array) -> F64Array:
        """The planner's direction field before normalising: −∇P descending, +∇P ascending."""
        return (1.0 if self.ascending else -1.0) * self.gradient(points_m)

    def uphill_at(
        self,
        x_m: float,
        y_m: float,
        candidates: list[int] | None = None,
        senses: dict[int, float] | None = None,
    ) -> tuple[float, float]:
        """`uphill` at one point from the scalar gradients (the planner's inner loop).

        `candidates`: bump indices that include every bump within d_h; `senses`: the bumps
        turned by the vortex (`Bumps.gradient_at`).
        """
        ax, ay = self.attractive.gradient_at(x_m, y_m)
        rx, ry = self.bumps.gradient_at(x_m, y_m, candidates, senses)
        if self.attractive.z_ot_m > self.attractive.z_e_m:  # ascending: +∇(A − ΣR)
            return ax - rx, ay - ry
        return -(ax + rx), -(ay + ry)

    def path_height(self, points_m: F64Array) -> F64Array:
        """TCP height at the points (see the module docstring), shape (...), in m."""
        a = self.attractive
        xy = _xy(points_m)
        g_start = float(a.shape(self.tcp_position_m[:2]))
        if 1.0 - g_start < 1e-12:
            return np.full(xy.shape[:-1], a.z_ot_m)
        frac = np.clip((a.shape(xy) - g_start) / (1.0 - g_start), 0.0, 1.0)
        return np.asarray(a.z_e_m + a.depth_m * frac, dtype=np.float64)


def _xy(points_m: F64Array) -> F64Array:
    p = np.asarray(points_m, dtype=np.float64)
    if p.shape[-1] not in (2, 3):
        raise ValueError(f"points must be (..., 2) or (..., 3), got {p.shape}")
    return p[..., :2]


def build_field(
    tcp_position_m: F64Array,
    target_m: F64Array,
    obstructions: Sequence[Obstruction],
    params: FieldParams,
    gripper: BodyStack | None = None,
    heading_xy: F64Array | None = None,
    lean: Lean = UPRIGHT,
) -> PotentialField:
    """P for TCP p_E (3,), stationary point O_T (3,) before the μ rule, and the obstructions.

    `gripper` is the body stack every solid is grown by (default: a point at the TCP),
    leaning by up to `lean`; `heading_xy` (2,) gives φ when O_T lies straight above or
    below p_E (default +x).
    Raises ValueError when a falloff d_h does not exceed its solid's radius plus the reach
    of the gripper's lowest body.
    """
    stack = BodyStack.disc() if gripper is None else gripper
    p_e = _finite3(tcp_position_m, "tcp_position_m")
    o_t = _finite3(target_m, "target_m").copy()
    o_t[2] = mu_rule(float(o_t[2]), float(p_e[2]), params.mu_m)
    attraction = attractive_field(p_e, o_t)
    obs = tuple(obstructions)
    falloffs = np.array([ob.falloff_or(params.falloff_m) for ob in obs], dtype=np.float64)
    low = stack.lowest
    low_reach = float(stack.reaches_m[low])
    for i, ob in enumerate(obs):
        if falloffs[i] <= ob.radius_m + low_reach:
            raise ValueError(
                f"falloff_m ({falloffs[i]} m{'' if ob.falloff_m is None else ', its own'}) "
                f"of obstruction {i} must exceed its radius ({ob.radius_m} m) plus the reach "
                f"of the gripper's {stack.names[low]} ({low_reach} m)"
            )
    tops = np.array([ob.top_m for ob in obs], dtype=np.float64).reshape(-1, 3)
    radii = np.array([ob.radius_m for ob in obs], dtype=np.float64)
    growth = grow(tops, radii, min(float(p_e[2]), float(o_t[2])), stack, lean)
    active = growth.active
    falloff = falloffs + growth.extra_m  # d_h measured from the grown core (module docstring)
    centres = tops[active, :2]
    phi = motion_direction(
        p_e, o_t, np.array([1.0, 0.0]) if heading_xy is None else np.asarray(heading_xy)
    )
    section = growth.sections_m[active]
    shaped = reshape(
        centres,
        tops[active],
        section,
        p_e,
        o_t,
        falloff[active],
        params.gamma_min_m,
        params.reshape,
    )
    bumps = Bumps(
        centres_xy_m=centres,
        heights_m=params.repulsive_gain * growth.heights_m[active],
        cores_m=growth.cores_m[active],
        falloffs_m=falloff[active],
        major=phi,
        stretch=shaped.stretch,
    )
    return PotentialField(
        attractive=attraction,
        bumps=bumps,
        tcp_position_m=p_e,
        target_m=o_t,
        obstructions=obs,
        active=active,
        sections_m=section,
        reshaped=shaped.reshaped,
        gripper=stack,
        body_cores_m=growth.body_cores_m[active],
    )


def _finite3(v: F64Array, name: str) -> F64Array:
    a = np.asarray(v, dtype=np.float64)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite (3,) vector, got {v!r}")
    return a
