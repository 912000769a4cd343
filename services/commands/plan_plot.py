"""Pictures of one planning step, like the paper's Figures 7 and 8 (matplotlib, Agg).

Left: the field P as a 3-D surface, with the path drawn on it at P's value. Right: P from
above (filled contours) with every obstruction's solid (r_h, black), its grown core (dotted:
the widest of the gripper bodies' footprints round it), the solid grown by each gripper
body that widens the gripper's outline there (thin, one colour per body: the fingers for a
low solid, the palm too for a tall one), and its repulsive region (d_h, white dashed); the
same bodies' footprints round the TCP at the path's end (dash-dot); a reshaped bump
shows Figure 7's ellipse (Γ_1 × Γ_2, orange) and its squeezed repulsive outline (orange
dashed) around the original d_h circle (white dotted). Then the fitted path,
the planner's steps, the goal poses' x axes, and p_E, O_L, O_G, O_T (and where the planner
got stuck). Works for the descending (bumps) and the ascending (mirrored pits) case.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib as mpl

mpl.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Circle, Ellipse
from scipy.spatial.transform import Rotation

from services.field_planner import PlanResult
from shared.arrays import F64Array

GRID = 180


def _extent(result: PlanResult) -> tuple[float, float, float, float]:
    """A square view around the path and its points, widened to the bumps within reach."""
    pf = result.field
    pts = [result.path_m[:, :2], result.steps_m[:, :2], pf.target_m[None, :2]]
    pts.append(result.local_point_m[None, :2])
    if result.global_point_m is not None:
        pts.append(result.global_point_m[None, :2])
    xy = np.vstack(pts)
    d_h = pf.bumps.reach_m
    centres = pf.bumps.centres_xy_m
    if len(centres):
        gap = np.linalg.norm(centres[:, None, :] - xy[None, :, :], axis=2).min(axis=1)
        xy = np.vstack([xy, centres[gap < 1.5 * d_h]])
    lo, hi = xy.min(axis=0) - d_h, xy.max(axis=0) + d_h
    side = float(max(hi - lo))
    mid = (lo + hi) / 2.0
    return mid[0] - side / 2, mid[0] + side / 2, mid[1] - side / 2, mid[1] + side / 2


def plot_plan(result: PlanResult, out: Path, title: str = "") -> None:
    """Write the two-panel picture of `result` to `out` (PNG)."""
    pf = result.field
    x0, x1, y0, y1 = _extent(result)
    gx, gy = np.meshgrid(np.linspace(x0, x1, GRID), np.linspace(y0, y1, GRID))
    grid = np.stack([gx, gy], axis=-1)
    z = pf.value(grid)
    path_z = pf.value(result.path_m)

    fig = plt.figure(figsize=(14, 6.5))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax3.plot_surface(gx, gy, z, cmap="viridis", alpha=0.9, linewidth=0, rcount=90, ccount=90)
    ax3.plot(result.path_m[:, 0], result.path_m[:, 1], path_z, color="red", lw=2.5, zorder=10)
    for name, p, style in _marks(result):
        ax3.scatter(
            [p[0]],
            [p[1]],
            [float(pf.value(p))],
            marker=style[0],
            color=style[1],
            s=60,
            depthshade=False,
            label=name,
        )
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("P [m]")
    ax3.set_title("P = A " + ("− ΣR (mirrored: climb)" if pf.ascending else "+ ΣR (descend)"))

    ax = fig.add_subplot(1, 2, 2)
    cs = ax.contourf(gx, gy, z, levels=40, cmap="viridis")
    ax.contour(gx, gy, z, levels=20, colors="k", linewidths=0.3, alpha=0.5)
    fig.colorbar(cs, ax=ax, label="P [m]", shrink=0.8)
    _draw_obstructions(ax, result)
    _draw_footprints(ax, result)
    ax.plot(result.path_m[:, 0], result.path_m[:, 1], color="red", lw=2, label="fitted path")
    ax.plot(
        result.steps_m[:, 0], result.steps_m[:, 1], ".", color="white", ms=3, label="planner steps"
    )
    _draw_poses(ax, result.goal_positions_m, result.goal_orientations_wxyz)
    for name, p, style in _marks(result):
        ax.plot(p[0], p[1], style[0], color=style[1], ms=9, mec="k", label=name)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="upper left", fontsize=7, framealpha=0.8)
    ax.set_title(
        f"{result.outcome} in {result.n_steps} steps, "
        f"{'ascending' if result.ascending else 'descending'}, "
        f"clearance {result.clearance_m * 1000:.1f} mm"
    )
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def _marks(result: PlanResult) -> list[tuple[str, F64Array, tuple[str, str]]]:
    marks = [
        ("p_E", result.steps_m[0], ("o", "black")),
        ("O_L", result.local_point_m, ("s", "deepskyblue")),
    ]
    if result.global_point_m is not None:
        marks.append(("O_G", result.global_point_m, ("^", "lime")))
    marks.append(("O_T", result.target_m, ("*", "red")))
    if result.stuck_at_m is not None:
        marks.append(("stuck", result.stuck_at_m, ("X", "magenta")))
    return marks


def _draw_obstructions(ax: Axes, result: PlanResult) -> None:
    pf = result.field
    bumps = pf.bumps
    phi = math.atan2(bumps.major[1], bumps.major[0])
    active = np.flatnonzero(pf.active)
    alpha = np.linspace(0.0, 2.0 * math.pi, 181)
    for i, ob in enumerate(pf.obstructions):
        c = (float(ob.top_m[0]), float(ob.top_m[1]))
        ax.add_patch(Circle(c, ob.radius_m, fill=False, color="black", lw=1.4))
        hit = np.flatnonzero(active == i)
        if len(hit) == 0:  # rule C: nothing above the TCP, no repulsion
            ax.add_patch(Circle(c, ob.radius_m, fill=False, color="gray", ls=":", lw=1))
            continue
        j = int(hit[0])
        d_h = float(bumps.falloffs_m[j])
        r_c = float(bumps.cores_m[j])
        k = float(bumps.stretch[j])
        ax.add_patch(Circle(c, r_c, fill=False, color="black", ls=":", lw=0.8))
        if not pf.reshaped[j]:
            ax.add_patch(Circle(c, d_h, fill=False, color="white", ls="--", lw=1.0))
            continue
        # Figure 7's ellipse (Γ_1 along φ, Γ_2 across) and the squeezed repulsive outline
        gamma1 = 2.0 * float(pf.sections_m[j])
        ax.add_patch(
            Ellipse(
                c, gamma1, gamma1 / k, angle=math.degrees(phi), fill=False, color="orange", lw=1.5
            )
        )
        m = np.sqrt(np.cos(alpha) ** 2 + (k * np.sin(alpha)) ** 2)
        rho = r_c + (d_h - r_c) / m
        ax.plot(
            c[0] + rho * np.cos(alpha + phi),
            c[1] + rho * np.sin(alpha + phi),
            color="orange",
            ls="--",
            lw=1.2,
        )
        ax.add_patch(Circle(c, d_h, fill=False, color="white", ls=":", lw=0.8))


BODY_COLOURS = ("lime", "cyan", "orange", "magenta", "red", "white", "deeppink")
"""One colour per gripper body, bottom up (pads, fingers, palm, ...)."""


def _stepping(body_cores_m: F64Array) -> F64Array:
    """(M, B) mask of the bodies whose grown circle round a solid is wider than every lower
    body's: the steps of the gripper's outline round it (the widest one is the core)."""
    grown = np.where(np.isfinite(body_cores_m), body_cores_m, -np.inf)
    below = np.maximum.accumulate(
        np.concatenate([np.full((len(grown), 1), -np.inf), grown[:, :-1]], axis=1), axis=1
    )
    return np.asarray(grown > below + 1e-9)


def _draw_footprints(ax: Axes, result: PlanResult) -> None:
    """Round every active obstruction, the solid grown by each body that widens the
    gripper's outline there (thin, the body's colour); round the TCP at the path's end,
    the footprint (reach) of each such body (dash-dot)."""
    pf = result.field
    stack = pf.gripper
    order = np.argsort(stack.bottoms_m, kind="stable")  # bottom up
    cores = pf.body_cores_m[:, order]
    steps = _stepping(cores) if len(cores) else np.zeros((0, len(order)), dtype=bool)
    end = result.path_m[-1, :2]
    for k, b in enumerate(order):
        colour = BODY_COLOURS[int(b) % len(BODY_COLOURS)]
        label = f"{stack.names[b]}: reach {stack.reaches_m[b] * 100:.1f} cm"
        for j, c in enumerate(pf.bumps.centres_xy_m):
            if steps[j, k]:
                ax.add_patch(
                    Circle(
                        (float(c[0]), float(c[1])),
                        float(cores[j, k]),
                        fill=False,
                        color=colour,
                        lw=0.8,
                    )
                )
        if steps[:, k].any():
            ax.add_patch(
                Circle(
                    (float(end[0]), float(end[1])),
                    float(stack.reaches_m[b]),
                    fill=False,
                    color=colour,
                    ls="-.",
                    lw=1.0,
                    label=label,
                )
            )


def _draw_poses(ax: Axes, positions: F64Array, quats: F64Array) -> None:
    if len(positions) == 0:
        return
    x_axes = Rotation.from_quat(quats, scalar_first=True).apply(np.array([1.0, 0.0, 0.0]))
    ax.quiver(
        positions[:, 0],
        positions[:, 1],
        x_axes[:, 0],
        x_axes[:, 1],
        color="black",
        scale=25,
        width=0.004,
        label="goal poses (x axis)",
    )
