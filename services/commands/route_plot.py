"""The picture of a route: the executed TCP path over the scene, from above and the side."""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, Rectangle

from shared.messages import RouteSummary, SimTruth
from shared.scene import Scene


def _draw_scene(top: Any, side: Any, scene: Scene) -> None:
    """Clips and obstacles with their repulsive regions, from above and the side."""
    falloff = scene.planner.field.falloff_m
    for i, c in enumerate(scene.clips):
        x, y, z = c.position_m
        top.add_patch(Circle((x, y), c.radius_m, color="tab:gray", alpha=0.6))
        top.add_patch(Circle((x, y), falloff, fill=False, ls="--", color="tab:gray"))
        top.annotate(f"c{i + 1}", (x, y), textcoords="offset points", xytext=(4, 6))
        side.add_patch(
            Rectangle((x - c.radius_m, 0), 2 * c.radius_m, z, color="tab:gray", alpha=0.6)
        )
    for k, o in enumerate(scene.obstacles):
        x, y, z = o.top_m
        top.add_patch(Circle((x, y), o.radius_m, color="tab:brown", alpha=0.6))
        d_h = scene.obstacle_falloff_m(k)
        top.add_patch(Circle((x, y), d_h, fill=False, ls="--", color="tab:brown"))
        top.annotate(f"ω{k + 1}", (x, y), textcoords="offset points", xytext=(4, 6))
        side.add_patch(
            Rectangle((x - o.radius_m, 0), 2 * o.radius_m, z, color="tab:brown", alpha=0.6)
        )


def plot_route(scene: Scene, summary: RouteSummary, truth: SimTruth | None, out: str) -> None:
    """Top view (x–y) and side view (x–z), like the bottom row of the paper's Figure 9."""
    fig, (top, side) = plt.subplots(2, 1, figsize=(9, 8))
    _draw_scene(top, side, scene)
    for j, path in enumerate(summary.planned_paths_m):
        kw = {"label": "planned steps"} if j == 0 else {}
        top.plot(path[:, 0], path[:, 1], color="tab:orange", lw=0.8, **kw)
        side.plot(path[:, 0], path[:, 2], color="tab:orange", lw=0.8)
    p = summary.executed_path_m
    if len(p):
        top.plot(p[:, 0], p[:, 1], color="tab:blue", lw=1.5, label="executed TCP path")
        side.plot(p[:, 0], p[:, 2], color="tab:blue", lw=1.5)
    if truth is not None:
        h = truth.centreline_m
        top.plot(h[:, 0], h[:, 1], color="tab:green", lw=1, label="hose (simulated truth)")
        side.plot(h[:, 0], h[:, 2], color="tab:green", lw=1)
    top.set_aspect("equal")
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    side.set_aspect("equal")
    side.set_xlabel("x [m]")
    side.set_ylabel("z [m]")
    top.legend(loc="upper left", fontsize=8)
    top.set_title(
        f"{scene.name}: {summary.outcome}"
        + (f" ({summary.reason})" if summary.reason else "")
        + f", clips {list(summary.clips_inserted)}, collisions {summary.collisions}",
        fontsize=9,
    )
    pts = np.vstack(
        [np.array([c.position_m for c in scene.clips]), p if len(p) else np.zeros((0, 3))]
    )
    margin = 0.08
    top.set_xlim(pts[:, 0].min() - margin, pts[:, 0].max() + margin)
    top.set_ylim(pts[:, 1].min() - margin, pts[:, 1].max() + margin)
    side.set_xlim(pts[:, 0].min() - margin, pts[:, 0].max() + margin)
    side.set_ylim(0.0, max(pts[:, 2].max() + margin, 0.2))
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_routes(scene: Scene, runs: list[tuple[str, RouteSummary]], out: str) -> None:
    """Executed TCP paths of several runs over one scene, from above and the side."""
    fig, (top, side) = plt.subplots(2, 1, figsize=(9, 8))
    _draw_scene(top, side, scene)
    for label, summary in runs:
        p = summary.executed_path_m
        if len(p):
            mark = "" if summary.outcome == "routed" else " ✗"
            top.plot(p[:, 0], p[:, 1], lw=1.2, label=f"{label}{mark}")
            side.plot(p[:, 0], p[:, 2], lw=1.2)
    for ax, ylab in ((top, "y [m]"), (side, "z [m]")):
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel(ylab)
    top.legend(loc="upper left", fontsize=7, ncol=2)
    top.set_title(f"{scene.name}: executed TCP paths (✗ = not routed)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
