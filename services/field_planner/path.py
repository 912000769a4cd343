"""The smooth path and its goal poses (paper Section V, end).

Fit. The planner's points are fitted, per coordinate, with one cubic polynomial in a
chord-length parameter t ∈ [0, 1], pinned at both ends:
p(t) = P_0·(1 − t) + P_1·t + t(1 − t)·(c_0 + c_1·t), c_0, c_1 by least squares.
A single cubic is what the paper asks for and is as smooth as a path can be, but it cannot
follow every path (two bends around two obstacles, say). If it strays more than
`max_deviation_m` from any planner point, the fit falls back to a least-squares cubic
B-spline with a knot every `POINTS_PER_SPAN` points, ends pinned by large weights, which
smooths the planner's small zigzags; if that strays too, to the C² cubic spline through
all the points, which never leaves the planner's own polyline by more than a few µm at 4 mm
steps. `FittedPath.fit` says which was used ("cubic", "piecewise-cubic", "spline").

Goal poses. The fitted path, densely sampled (about 1 mm apart), is cut into the fewest
equal arc-length pieces no longer than `spacing_m`; a pose ends every piece (the last at
the path's end). Positions come from the fit;
orientations from the Slerp between Q_E and Q_G, q(s) = Slerp(Q_E, Q_G; b·s/L), so the
final pose has the paper's blend b (W_G/(W_L + W_G) by default).

Q_G: x tangent to S_F at O_G in the direction of motion, y the TCP's y made orthogonal to
it (so on the same side of the cable as the TCP's y), z = x × y: right-handed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.interpolate import CubicSpline, make_lsq_spline

from shared import rotations
from shared.arrays import F64Array

DENSE_SPACING_M = 0.001
"""Sampling step of the fitted path."""

POINTS_PER_SPAN = 5
"""Planner points per knot span of the piecewise-cubic fallback (2 cm at 4 mm steps)."""


@dataclass(frozen=True)
class FittedPath:
    """The fitted path sampled densely, (m, 3) in m, and which fit produced it."""

    points_m: F64Array
    fit: Literal["cubic", "piecewise-cubic", "spline", "point", "points"]

    @property
    def length_m(self) -> float:
        """Arc length of the sampled path."""
        return float(np.linalg.norm(np.diff(self.points_m, axis=0), axis=1).sum())


def fit_path(points_m: F64Array, max_deviation_m: float) -> FittedPath:
    """Fit (k, 3) planner points with a pinned cubic (or a spline, see module docstring)."""
    pts = np.asarray(points_m, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) == 0 or not np.all(np.isfinite(pts)):
        raise ValueError(f"points must be finite (k >= 1, 3), got shape {pts.shape}")
    keep = np.concatenate(([True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-12))
    pts = pts[keep]
    if len(pts) == 1:
        return FittedPath(pts.copy(), "point")
    chord = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))))
    total = float(chord[-1])
    t = chord / total
    n_dense = max(2, math.ceil(total / DENSE_SPACING_M) + 1)
    t_dense = np.linspace(0.0, 1.0, n_dense)
    p0, p1 = pts[0], pts[-1]
    line = p0[None, :] * (1.0 - t[:, None]) + p1[None, :] * t[:, None]
    design = np.stack([t * (1.0 - t), t * t * (1.0 - t)], axis=1)
    coef, *_ = np.linalg.lstsq(design, pts - line, rcond=None)

    def cubic(tt: F64Array) -> F64Array:
        base = p0[None, :] * (1.0 - tt[:, None]) + p1[None, :] * tt[:, None]
        bend = np.stack([tt * (1.0 - tt), tt * tt * (1.0 - tt)], axis=1) @ coef
        return np.asarray(base + bend, dtype=np.float64)

    if _deviation(cubic(t), pts) <= max_deviation_m:
        return FittedPath(cubic(t_dense), "cubic")
    n_spans = len(pts) // POINTS_PER_SPAN
    if n_spans >= 2:
        knots = np.concatenate(([0.0] * 4, np.linspace(0.0, 1.0, n_spans + 1)[1:-1], [1.0] * 4))
        weights = np.ones(len(pts))
        weights[[0, -1]] = 1e4  # pin the ends
        lsq = make_lsq_spline(t, pts, knots, k=3, w=weights)
        if _deviation(lsq(t), pts) <= max_deviation_m:
            return FittedPath(np.asarray(lsq(t_dense), dtype=np.float64), "piecewise-cubic")
    spline = CubicSpline(t, pts, bc_type="natural")
    return FittedPath(np.asarray(spline(t_dense), dtype=np.float64), "spline")


def _deviation(fit: F64Array, pts: F64Array) -> float:
    return float(np.max(np.linalg.norm(fit - pts, axis=1)))


def goal_orientation(tangent: F64Array, tcp_y: F64Array, tcp_z: F64Array) -> F64Array:
    """Q_G (w, x, y, z): x along `tangent`, y the TCP's y made orthogonal (z if degenerate)."""
    x = np.asarray(tangent, dtype=np.float64)
    x = x / math.sqrt(float(x @ x))
    y = tcp_y - float(tcp_y @ x) * x
    if math.sqrt(float(y @ y)) < 1e-9:  # the cable runs along the TCP's y: use z × x
        y = _cross(np.asarray(tcp_z, dtype=np.float64), x)
    y = y / math.sqrt(float(y @ y))
    z = _cross(x, y)
    return rotations.from_matrix(np.stack([x, y, z], axis=1))


def _cross(a: F64Array, b: F64Array) -> F64Array:
    """a × b for two 3-vectors (np.cross costs tens of µs on 3-vectors)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def goal_poses(
    path: FittedPath,
    spacing_m: float,
    q_start_wxyz: F64Array,
    q_goal_wxyz: F64Array,
    blend: float,
) -> tuple[F64Array, F64Array]:
    """Goal positions (g, 3) at most `spacing_m` apart along the path, orientations (g, 4)."""
    if not spacing_m > 0:
        raise ValueError(f"spacing_m must be > 0, got {spacing_m}")
    if not 0.0 <= blend <= 1.0:
        raise ValueError(f"blend must be in [0, 1], got {blend}")
    pts = path.points_m
    arc = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))))
    total = float(arc[-1])
    n = max(1, math.ceil(total / spacing_m - 1e-9))
    s = total * np.arange(1, n + 1) / n
    positions = np.stack([np.interp(s, arc, pts[:, i]) for i in range(3)], axis=1)
    frac = s / total if total > 0 else np.ones_like(s)
    return positions, rotations.slerp(q_start_wxyz, q_goal_wxyz, blend * frac)
