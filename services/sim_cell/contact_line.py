"""The line load a hose presses on a pad, rebuilt from MuJoCo's contact points.

MuJoCo reports a 1-D flex against a box as a few points per capsule edge (where the edge's
overlap with the box starts and ends) and the solver shares the pad's force among them;
how many points there are, and so how the force is split, is the collider's choice (a
vertex shared by two edges gives one point or two). The hose presses along the whole
stretch between them. Per group (one sample of one pad) the points are sorted by edge,
then by arc length along the hose; consecutive points on the same or adjacent edges bound
a segment of one contact stretch. A stretch's force (its points' sum) is laid along its
segments with a line density proportional to the penetration depth, linear between the
points (a capsule against a plane), as sub-point loads at most ``spacing_m`` apart
(midpoint rule). A stretch without length (a single point) stays a point load.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from shared.arrays import F64Array

I64Array = npt.NDArray[np.int64]


def line_loads(
    group: I64Array,
    elem: I64Array,
    arc_m: F64Array,
    pos_m: F64Array,
    depth_m: F64Array,
    force_n: F64Array,
    spacing_m: float,
) -> tuple[I64Array, F64Array, F64Array]:
    """Sub-point loads standing for the contact stretches of k hose contact points.

    Inputs are (k,) except ``pos_m`` (k, 3), in any frame: group id, flex edge, arc length
    along the hose in m, position in m, depth in m (clipped at 0), normal force in N (≥ 0).
    Returns group (n,), position (n, 3) m and force (n,) N; forces sum per stretch to the
    stretch's force. On every segment a→b (length L) K = ⌈L_max / spacing⌉ sub-points at
    t = (j + ½)/K carry F_stretch · d(t)·L / Σ d·L, d(t) = d_a + t·(d_b − d_a).
    """
    if spacing_m <= 0.0:
        raise ValueError(f"spacing_m must be > 0, got {spacing_m}")
    if len(group) == 0:
        return group.copy(), pos_m.copy(), force_n.copy()
    order = np.lexsort((arc_m, elem, group))
    g, e, pos = group[order], elem[order], pos_m[order]
    depth, force = np.maximum(depth_m[order], 0.0), force_n[order]
    link = (g[1:] == g[:-1]) & (np.abs(e[1:] - e[:-1]) <= 1)
    stretch = np.concatenate(([0], np.cumsum(~link)))
    n_stretch = int(stretch[-1]) + 1
    stretch_force = np.bincount(stretch, force, n_stretch)

    a = np.flatnonzero(link)
    length = np.linalg.norm(pos[a + 1] - pos[a], axis=1)
    count = max(1, int(np.ceil(length.max(initial=0.0) / spacing_m)))
    t = ((np.arange(count) + 0.5) / count)[None, :]  # (1, K), the same K on every segment
    sub_pos = (pos[a, None] + t[..., None] * (pos[a + 1] - pos[a])[:, None]).reshape(-1, 3)
    weight = ((depth[a, None] + t * (depth[a + 1] - depth[a])[:, None]) * length[:, None]).ravel()
    sub_stretch = np.repeat(stretch[a], count)
    total = np.bincount(sub_stretch, weight, n_stretch)

    lined = total > 0.0
    sub = lined[sub_stretch] & (weight > 0.0)  # zero-length links carry nothing
    share = weight[sub] / total[sub_stretch[sub]]
    keep = ~lined[stretch]  # stretches without a penetrating length stay point loads
    out_group = np.concatenate((np.repeat(g[a], count)[sub], g[keep]))
    out_pos = np.concatenate((sub_pos[sub], pos[keep]))
    out_force = np.concatenate((stretch_force[sub_stretch[sub]] * share, force[keep]))
    return out_group, out_pos, out_force
