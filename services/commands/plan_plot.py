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

The view takes in every solid of the scene with its repulsive region. The surface is drawn
on every point of its grid (no subsampling, which cut a repulsive ring's cliff into
spikes), the grid fine enough for RING_CELLS cells across the narrowest ring; each solid's
outline is drawn on it. The contour view leaves the field out inside every solid, where the
TCP never is. The cable (S_F, or without it the stretch sensed by touch from p_E to O_L) is
drawn in both views; the legend, in words, stands right of the plots.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib as mpl

mpl.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Ellipse
from scipy.spatial.transform import Rotation

from services.field_planner import PlanResult
from shared.arrays import F64Array

GRID = 301
"""Points per side of the contour view's grid (about 1 mm for a 30 cm view)."""
SURFACE_GRID = (161, 241)
"""Fewest and most points per side of the surface, every one drawn (the most: draw time)."""
RING_CELLS = 6
"""Grid cells the surface spends across the narrowest repulsive ring, where the grid allows."""
MARK_NAMES = {
    "p_E": "p_E: the TCP at the step's start",
    "O_L": "O_L: local target, along the cable sensed by touch",
    "O_G": "O_G: global target, on the shape estimate S_F",
    "O_T": "O_T: the step's target",
    "stuck": "where the planner made no progress",
}


def _extent(result: PlanResult) -> tuple[float, float, float, float]:
    """A square view round the path, its points and every solid, widened by the largest
    repulsive region d_h drawn (or solid radius)."""
    pf = result.field
    pts = [result.path_m[:, :2], result.steps_m[:, :2], pf.target_m[None, :2]]
    pts.append(result.local_point_m[None, :2])
    if result.global_point_m is not None:
        pts.append(result.global_point_m[None, :2])
    pts += [np.asarray(ob.top_m, dtype=np.float64)[None, :2] for ob in pf.obstructions]
    reach = max([pf.bumps.reach_m] + [ob.radius_m for ob in pf.obstructions])
    xy = np.vstack(pts)
    lo, hi = xy.min(axis=0) - reach, xy.max(axis=0) + reach
    side = float(max(hi - lo))
    mid = (lo + hi) / 2.0
    return mid[0] - side / 2, mid[0] + side / 2, mid[1] - side / 2, mid[1] + side / 2


def surface_points(result: PlanResult, side_m: float) -> int:
    """Points per side of the surface: RING_CELLS cells across the narrowest ring (its
    width across φ, d_h − r_c over the ring's stretch), within SURFACE_GRID."""
    bumps = result.field.bumps
    lo, hi = SURFACE_GRID
    if not len(bumps.cores_m):
        return lo
    ring_m = float(np.min((bumps.falloffs_m - bumps.cores_m) / bumps.ring_stretch))
    return int(np.clip(math.ceil(side_m * RING_CELLS / ring_m) + 1, lo, hi))


def _field_grid(
    result: PlanResult, extent: tuple[float, float, float, float], n: int, *, holes: bool
) -> tuple[F64Array, F64Array, F64Array]:
    """(x, y, P) on an n × n grid over `extent`; P NaN inside every solid (r_h) if `holes`."""
    x0, x1, y0, y1 = extent
    gx, gy = np.meshgrid(np.linspace(x0, x1, n), np.linspace(y0, y1, n))
    z = np.array(result.field.value(np.stack([gx, gy], axis=-1)), dtype=np.float64)
    if holes:
        for ob in result.field.obstructions:
            inside = np.hypot(gx - ob.top_m[0], gy - ob.top_m[1]) < ob.radius_m
            z[inside] = np.nan
    return gx, gy, z


def plot_plan(
    result: PlanResult, out: Path, title: str = "", cable_m: F64Array | None = None
) -> None:
    """Write the two-panel picture of `result` to `out` (PNG); `cable_m` (k, 3) in m is
    the cable to draw (the shape estimate S_F), None for the stretch sensed by touch."""
    fig = plot_plan_figure(result, title, cable_m)
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_plan_figure(
    result: PlanResult, title: str = "", cable_m: F64Array | None = None
) -> Figure:
    """The two-panel picture of `result`, drawn (not written)."""
    pf = result.field
    x0, x1, y0, y1 = _extent(result)
    n_surface = surface_points(result, x1 - x0)
    sx, sy, sz = _field_grid(result, (x0, x1, y0, y1), n_surface, holes=False)
    gx, gy, z = _field_grid(result, (x0, x1, y0, y1), GRID, holes=True)
    path_z = pf.value(result.path_m)

    fig = plt.figure(figsize=(16, 6.5), layout="constrained")
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    surface = ax3.plot_surface(
        sx, sy, sz, cmap="viridis", alpha=0.9, linewidth=0, rstride=1, cstride=1
    )
    surface.set_gid("field surface")
    ring = np.linspace(0.0, 2.0 * math.pi, 91)
    for i, ob in enumerate(pf.obstructions):  # each solid's outline, on the surface
        rim = np.column_stack(
            [ob.top_m[0] + ob.radius_m * np.cos(ring), ob.top_m[1] + ob.radius_m * np.sin(ring)]
        )
        ax3.plot(rim[:, 0], rim[:, 1], pf.value(rim), color="black", lw=1.4, gid=f"solid {i + 1}")
    cable = _cable_xy(result, cable_m)
    ax3.plot(cable[:, 0], cable[:, 1], pf.value(cable), color=CABLE_COLOUR, lw=2.5, zorder=9)
    ax3.plot(result.path_m[:, 0], result.path_m[:, 1], path_z, color="red", lw=2.5, zorder=10)
    for _name, p, style in _marks(result):
        ax3.scatter(
            [p[0]],
            [p[1]],
            [float(pf.value(p))],
            marker=style[0],
            color=style[1],
            s=60,
            depthshade=False,
        )
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("field P [m]")
    ax3.set_title(
        "the field P = A "
        + ("− ΣR, mirrored:\nthe path climbs" if pf.ascending else "+ ΣR:\nthe path descends")
    )

    ax = fig.add_subplot(1, 2, 2)
    cs = ax.contourf(gx, gy, z, levels=40, cmap="viridis")
    ax.contour(gx, gy, z, levels=20, colors="k", linewidths=0.3, alpha=0.5)
    fig.colorbar(cs, ax=ax, label="field P [m]", shrink=0.8)
    _draw_obstructions(ax, result)
    _draw_footprints(ax, result)
    label = CABLE_SENSED if cable_m is None or not len(cable_m) else CABLE_S_F
    ax.plot(cable[:, 0], cable[:, 1], color=CABLE_COLOUR, lw=3, label=label)
    ax.plot(result.path_m[:, 0], result.path_m[:, 1], color="red", lw=2, label="fitted TCP path")
    ax.plot(
        result.steps_m[:, 0],
        result.steps_m[:, 1],
        ".",
        color="white",
        mec="black",
        mew=0.4,
        ms=5,
        label="the planner's steps",
    )
    _draw_poses(ax, result.goal_positions_m, result.goal_orientations_wxyz)
    for name, p, style in _marks(result):
        ax.plot(p[0], p[1], style[0], color=style[1], ms=9, mec="k", label=MARK_NAMES[name])
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(
        f"{result.outcome} in {result.n_steps} steps, "
        f"{'ascending' if result.ascending else 'descending'}, "
        f"clearance {result.clearance_m * 1000:.1f} mm"
    )
    if title:
        fig.suptitle(title)
    handles, labels = ax.get_legend_handles_labels()
    entries = dict(zip(labels, handles, strict=True))  # one entry per label
    fig.legend(  # grey, so that the white outlines and steps show in it
        entries.values(), entries.keys(), loc="outside right upper", fontsize=8, facecolor="0.8"
    )
    return fig


def _cable_xy(result: PlanResult, cable_m: F64Array | None) -> F64Array:
    """The cable's points (k, 2) in m: S_F when given, else p_E to O_L (sensed by touch)."""
    if cable_m is not None and len(cable_m):
        return np.asarray(cable_m, dtype=np.float64)[:, :2]
    return np.vstack([result.steps_m[0, :2], result.local_point_m[:2]])


CABLE_COLOUR = "saddlebrown"
CABLE_S_F = "cable: the shape estimate S_F"
CABLE_SENSED = "cable as sensed by touch (straight from p_E to O_L)"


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
        solid = Circle(c, ob.radius_m, fill=False, color="black", lw=1.4, label="solid r_h")
        ax.add_patch(solid).set_gid(f"solid {i + 1}")
        hit = np.flatnonzero(active == i)
        if len(hit) == 0:  # rule C: nothing above the TCP, no repulsion
            quiet = "solid with nothing above the TCP: no repulsion"
            ax.add_patch(
                Circle(c, ob.radius_m, fill=False, color="gray", ls=":", lw=1, label=quiet)
            )
            continue
        j = int(hit[0])
        d_h = float(bumps.falloffs_m[j])
        r_c = float(bumps.cores_m[j])
        k = float(bumps.stretch[j])
        core = "core: the solid grown by the fingers"
        ax.add_patch(Circle(c, r_c, fill=False, color="black", ls=":", lw=0.8, label=core))
        if not pf.reshaped[j]:
            region = "repulsive region d_h"
            ax.add_patch(Circle(c, d_h, fill=False, color="white", ls="--", lw=1.0, label=region))
            continue
        # Figure 7's ellipse (Γ_1 along φ, Γ_2 across) and the squeezed repulsive outline
        gamma1 = 2.0 * float(pf.sections_m[j])
        ax.add_patch(
            Ellipse(
                c,
                gamma1,
                gamma1 / k,
                angle=math.degrees(phi),
                fill=False,
                color="orange",
                lw=1.5,
                label="reshaping ellipse Γ_1 × Γ_2 (Figure 7)",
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
            label="repulsive region, squeezed by the ellipse",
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
        label="goal poses (the TCP's x axis)",
    )
