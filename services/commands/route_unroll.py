"""A route unrolled along its cable: every point's arc length s along the clips' line.

Pure (numpy). The line runs from the cable's start, s_1 back along clip 1's axis u_1, through
the clips in order (clip i's point at its arc s_i) and on along clip N's axis to the cable's
end L, so that its point at s is where arc s of a cable laid through the clips lies (a
span's arc spread evenly over its chord). A point p is unrolled to the s of its nearest
point on the line, horizontally: on segment j from a_j to b_j (arcs s_j to s_{j+1}),
t = clamp((p − a_j)·(b_j − a_j) / |b_j − a_j|², 0, 1) and s = s_j + t·(s_{j+1} − s_j), the
segment whose point is nearest p taken. All lengths in m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shared.arrays import F64Array


@dataclass(frozen=True)
class ClipLine:
    """The unrolling line: vertices (k, 2) in the horizontal plane and their arcs (k,)."""

    xy_m: F64Array
    arcs_m: F64Array

    def __post_init__(self) -> None:
        if self.xy_m.ndim != 2 or self.xy_m.shape[1] != 2 or len(self.xy_m) < 2:
            raise ValueError(f"the line needs (k >= 2, 2) vertices, got {self.xy_m.shape}")
        if self.arcs_m.shape != (len(self.xy_m),) or np.any(np.diff(self.arcs_m) < 0.0):
            raise ValueError("the line's arcs must be one per vertex, never decreasing")


def clip_line(
    clips_xy_m: F64Array,
    clip_arcs_m: F64Array,
    first_axis: F64Array,
    last_axis: F64Array,
    length_m: float,
) -> ClipLine:
    """The line through clip points (N, 2) at arcs (N,), extended along the first and last
    clips' horizontal axes (2,) to arc 0 and to the cable's length."""
    xy = np.asarray(clips_xy_m, dtype=np.float64).reshape(-1, 2)
    arcs = np.asarray(clip_arcs_m, dtype=np.float64)
    if len(arcs) != len(xy) or len(xy) < 1:
        raise ValueError(f"{len(xy)} clip points for {len(arcs)} arcs")
    if arcs[0] < 0.0 or arcs[-1] > length_m:
        raise ValueError(f"clip arcs {arcs[0]}..{arcs[-1]} m outside the cable's 0..{length_m}")
    start = xy[0] - arcs[0] * np.asarray(first_axis, dtype=np.float64)[:2]
    end = xy[-1] + (length_m - arcs[-1]) * np.asarray(last_axis, dtype=np.float64)[:2]
    return ClipLine(np.vstack([start, xy, end]), np.concatenate([[0.0], arcs, [length_m]]))


def unroll(line: ClipLine, points_m: F64Array) -> F64Array:
    """Arc s (m,) along `line` of every point (m, 2 or 3) in m (its x, y only)."""
    p = np.asarray(points_m, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] not in (2, 3):
        raise ValueError(f"points must be (m, 2) or (m, 3), got {p.shape}")
    a, b = line.xy_m[:-1], line.xy_m[1:]
    d = b - a
    length2 = np.einsum("ij,ij->i", d, d)
    rel = p[:, None, :2] - a[None, :, :]
    safe = np.where(length2 > 0.0, length2, 1.0)
    t = np.where(length2 > 0.0, np.clip(np.einsum("mjk,jk->mj", rel, d) / safe, 0.0, 1.0), 0.0)
    gap = np.linalg.norm(rel - t[:, :, None] * d[None, :, :], axis=2)
    j = np.argmin(gap, axis=1)
    s0, s1 = line.arcs_m[:-1], line.arcs_m[1:]
    picked = t[np.arange(len(p)), j]
    return np.asarray(s0[j] + picked * (s1[j] - s0[j]), dtype=np.float64)
