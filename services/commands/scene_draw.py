"""Drawing one candidate board for the scenario generator: clips, hose, obstacles, pose.

Pure (numpy, scipy). Everything is drawn from `numpy.random.default_rng([seed, scene,
attempt])`, in the board's frame (clip 1 at the origin, heading along the board's x),
rounded to 0.1 mm and 0.1 mrad, so a candidate is regenerated exactly from its numbers.
The draw only builds; `scene_generator` checks it.

Spans. For each span the slack σ (arc over the straight distance c, less one) and c are
drawn; the hose leaves clip i at an angle φ_a to the chord and meets clip i + 1 at φ_b
(the turn is θ_{i+1} − θ_i = φ_a + φ_b, at most `max_turn_rad` either way), with
|φ_a|, |φ_b| ≤ φ_max(σ), the end angle of a circular arc of length (1 + σ)·c over the
chord c: φ/sin φ = 1 + σ. The rise between the clips tilts the chord by β, which also
takes from the slack: the angle between each (horizontal) clip axis and the chord, with
cos = cos φ·cos β, stays within φ_max. The arc s_i is (1 + σ)·c from the rounded points,
rounded up.

Obstacles stand beside the route: a point on a stand-in for the routed shape (cubic
Hermite curves through the clips along their axes, tangent length c), a side, a surface
gap and a radius drawn; the axis is r + gap from the point across the curve's horizontal
tangent. An obstacle is tall (its apex, z_p + r, stands above the palm's bottom over the
cable) for the first ⌈K/3⌉ of K and each other one with probability 1/2, otherwise low
(its apex between the cable's height and the palm's bottom).

The board's pose fits the clips to the workspace box: the clips' principal horizontal
direction (from clip 1 towards clip N) along the box's longer horizontal side, the
clips' bounding box centred on the box's, the board at the cell's board height.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from services.commands.workspace_check import Box
from shared.arrays import F64Array
from shared.scene import BoardPose, Cable, Clip, Obstacle, Scene

PAPER_LENGTH_M = 0.73
PAPER_MASS_KG = 0.018
"""The paper's hose: 0.73 m, 18 g (a tube of 8/6 mm); the generated hoses keep its mass per
metre over the length each scene needs."""


@dataclass(frozen=True)
class Hose:
    """A hose of the suite: a name for files and its Young's modulus (Pa)."""

    name: str
    youngs_modulus_pa: float


SOFT = Hose("soft", 1.0e8)
"""The softer tube of the default scenario."""
PA12 = Hose("pa12", 1.0e9)
"""The paper's PA12 hose."""
HOSES = (SOFT, PA12)


@dataclass(frozen=True)
class Ranges:
    """The generator's design space (m, rad; ranges are (low, high))."""

    clips: tuple[int, int] = (3, 6)
    obstacles: tuple[int, int] = (0, 3)
    slack: tuple[float, float] = (0.001, 0.15)
    max_turn_rad: float = 0.5 * math.pi
    chord_m: tuple[float, float] = (0.12, 0.24)
    clip_height_m: tuple[float, float] = (0.09, 0.15)
    clip_radius_m: float = 0.015
    obstacle_radius_m: tuple[float, float] = (0.005, 0.02)
    obstacle_gap_m: tuple[float, float] = (0.02, 0.06)
    tall_above_palm_m: float = 0.05
    """A tall obstacle's apex stands up to this far above the palm's bottom."""
    end_stretch_m: float = 0.15
    """Hose before clip 1 and after clip N (the four scenarios: 0.15 and 0.16 m)."""
    outer_diameter_m: float = 0.008
    inner_diameter_m: float = 0.006
    poisson_ratio: float = 0.4

    def __post_init__(self) -> None:
        if self.clips[0] < 3:
            raise ValueError(f"a scene needs 3 clips to route one, got clips {self.clips}")
        if not 0.0 < self.slack[0] <= self.slack[1]:
            raise ValueError(f"slack must be a positive range, got {self.slack}")


def _round(x: float) -> float:
    return round(float(x), 4)


def arc_end_angle_rad(slack: float) -> float:
    """φ_max: the end angle to the chord of a circular arc (1 + σ) times its chord, from
    φ / sin φ = 1 + σ (φ in (0, π))."""
    if slack <= 0.0:
        raise ValueError(f"slack must be > 0, got {slack}")
    return float(brentq(lambda phi: phi - (1.0 + slack) * math.sin(phi), 1e-9, math.pi))


def draw_clips(rng: np.random.Generator, n_clips: int, r: Ranges) -> tuple[Clip, ...]:
    """N clips along a route drawn span by span (board frame, rounded)."""
    z_lo, z_hi = r.clip_height_m
    points = [np.array([0.0, 0.0, rng.uniform(z_lo, z_hi)])]
    headings = [0.0]
    slacks = []
    for _ in range(n_clips - 1):
        slack = rng.uniform(*r.slack)
        chord = rng.uniform(*r.chord_m)
        phi_max = arc_end_angle_rad(slack)
        phi_a = rng.uniform(-phi_max, phi_max)
        phi_b = rng.uniform(
            max(-phi_max, -r.max_turn_rad - phi_a), min(phi_max, r.max_turn_rad - phi_a)
        )
        tilt = max(abs(phi_a), abs(phi_b))
        beta_max = math.acos(min(1.0, math.cos(phi_max) / math.cos(tilt)))
        z = points[-1][2]
        rise = chord * math.sin(beta_max)
        dz = rng.uniform(max(z_lo - z, -rise), min(z_hi - z, rise))
        across = math.sqrt(chord**2 - dz**2)
        psi = headings[-1] + phi_a
        points.append(points[-1] + np.array([across * math.cos(psi), across * math.sin(psi), dz]))
        headings.append(math.remainder(psi + phi_b, 2.0 * math.pi))
        slacks.append(slack)
    rounded = [tuple(_round(v) for v in p) for p in points]
    clips = []
    for i, (p, heading) in enumerate(zip(rounded, headings, strict=True)):
        arc = None
        if i < n_clips - 1:
            chord = math.dist(p, rounded[i + 1])
            arc = math.ceil((1.0 + slacks[i]) * chord * 1e4) / 1e4
        clips.append(
            Clip(
                position_m=(p[0], p[1], p[2]),
                heading_rad=_round(heading),
                arc_to_next_m=arc,
                radius_m=r.clip_radius_m,
            )
        )
    return tuple(clips)


def hose_cable(hose: Hose, clips: tuple[Clip, ...], r: Ranges) -> Cable:
    """The hose, as long as the spans and the two end stretches need, 18 g per 0.73 m."""
    length = 2.0 * r.end_stretch_m + sum(c.arc_to_next_m or 0.0 for c in clips)
    return Cable(
        length_m=_round(length),
        mass_kg=round(PAPER_MASS_KG * length / PAPER_LENGTH_M, 6),
        outer_diameter_m=r.outer_diameter_m,
        inner_diameter_m=r.inner_diameter_m,
        youngs_modulus_pa=hose.youngs_modulus_pa,
        poisson_ratio=r.poisson_ratio,
        first_clip_arc_m=r.end_stretch_m,
    )


def stand_in_route(clips: tuple[Clip, ...], per_span: int = 64) -> F64Array:
    """Points (k, 3) of cubic Hermite curves through the clips along their axes."""
    t = np.linspace(0.0, 1.0, per_span + 1)[:, None]
    h00, h10 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t
    h01, h11 = -2 * t**3 + 3 * t**2, t**3 - t**2
    pieces = []
    for a, b in itertools.pairwise(clips):
        p0, p1 = np.array(a.position_m), np.array(b.position_m)
        c = float(np.linalg.norm(p1 - p0))
        m0, m1 = c * np.array(a.axis), c * np.array(b.axis)
        pieces.append((h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1)[:-1])
    return np.vstack([*pieces, np.array(clips[-1].position_m)[None, :]])


def draw_obstacles(
    rng: np.random.Generator,
    n_obstacles: int,
    clips: tuple[Clip, ...],
    r: Ranges,
    palm_bottom_m: float,
) -> tuple[Obstacle, ...]:
    """K obstacles beside the stand-in route (board frame, rounded)."""
    route = stand_in_route(clips)
    arcs = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(route, axis=0), axis=1))))
    n_tall = math.ceil(n_obstacles / 3)
    out = []
    for k in range(n_obstacles):
        s = rng.uniform(0.0, arcs[-1])
        j = min(int(np.searchsorted(arcs, s, side="right")) - 1, len(route) - 2)
        q = route[j] + (s - arcs[j]) / (arcs[j + 1] - arcs[j]) * (route[j + 1] - route[j])
        tangent = route[j + 1, :2] - route[j, :2]
        tangent /= float(np.linalg.norm(tangent))
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        gap = rng.uniform(*r.obstacle_gap_m)
        radius = _round(rng.uniform(*r.obstacle_radius_m))
        tall = k < n_tall or rng.uniform() < 0.5
        rise = (
            rng.uniform(palm_bottom_m, palm_bottom_m + r.tall_above_palm_m)
            if tall
            else rng.uniform(0.0, palm_bottom_m)
        )
        xy = q[:2] + side * (radius + gap) * np.array([-tangent[1], tangent[0]])
        top = (_round(xy[0]), _round(xy[1]), _round(q[2] + rise - radius))
        out.append(Obstacle(top_m=top, radius_m=radius))
    return tuple(out)


def fit_board(clips: tuple[Clip, ...], box: Box, board_z_m: float) -> BoardPose:
    """The board's pose that lays the clips along the box's longer horizontal side,
    centred on it (rounded)."""
    xy = np.array([c.position_m[:2] for c in clips])
    centred = xy - xy.mean(axis=0)
    _, vectors = np.linalg.eigh(centred.T @ centred)
    main = vectors[:, -1]
    if float(main @ (xy[-1] - xy[0])) < 0.0:
        main = -main
    lo, hi = np.asarray(box.min_m), np.asarray(box.max_m)
    long_axis = 0.0 if hi[0] - lo[0] >= hi[1] - lo[1] else 0.5 * math.pi
    yaw = _round(math.remainder(long_axis - math.atan2(main[1], main[0]), 2.0 * math.pi))
    c, s = math.cos(yaw), math.sin(yaw)
    turned = xy @ np.array([[c, s], [-s, c]])
    middle = 0.5 * (turned.min(axis=0) + turned.max(axis=0))
    centre = 0.5 * (lo[:2] + hi[:2]) - middle
    return BoardPose(position_m=(_round(centre[0]), _round(centre[1]), board_z_m), yaw_rad=yaw)


def with_hose(scene: Scene, hose: Hose) -> Scene:
    """`scene` with `hose`'s modulus and its name suffixed by the hose's."""
    cable = scene.cable.model_copy(update={"youngs_modulus_pa": hose.youngs_modulus_pa})
    return scene.model_copy(update={"cable": cable, "name": f"{scene.name}-{hose.name}"})
