"""The picture of a route: the scene and the executed TCP path from above and unrolled.

Top: the scene from above (x–y), every clip (its solid r_i, its axis, its number) and
obstacle (solid r_k) with its repulsive region d_h (dashed). Below: the side view unrolled
along the cable (`route_unroll`): height z against the arc length s of the nearest point of
the clips' line, so a scene laid along any direction keeps its length; each solid stands at
its s, the hose (simulated truth) at its own arc. The executed TCP path is drawn by phase
(approach, sliding, clipping: `RouteSummary.phases`), the planned paths dashed over it, the
path's start and end marked. The legend, in words, stands outside the plot, right of it.
"""

from __future__ import annotations

from typing import Any

import matplotlib as mpl

mpl.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from services.commands.route_unroll import ClipLine, clip_line, unroll
from shared.arrays import F64Array
from shared.messages import RouteSummary, SimTruth
from shared.route_phases import RoutePhase
from shared.scene import Scene

PHASE_STYLE = {
    RoutePhase.APPROACH: ("tab:gray", "executed TCP path: approach to the cable"),
    RoutePhase.SLIDING: ("tab:blue", "executed TCP path: sliding along the cable"),
    RoutePhase.CLIPPING: ("tab:red", "executed TCP path: clipping"),
    RoutePhase.RECOVERY: ("tab:orange", "executed TCP path: recovering the cable"),
}
PLANNED = "planned path of a step (dashed over the executed one)"
CLIP_COLOUR, OBSTACLE_COLOUR = "0.45", "tab:brown"
MARGIN_M = 0.04
FIGURE_WIDTH_IN, PLOT_WIDTH_IN, SIDE_HEIGHT_IN = 13.0, 9.0, 3.2
SIDE_LABEL: dict[str, Any] = {
    "textcoords": "offset points",
    "xytext": (0, 4),
    "fontsize": 8,
    "rotation": 90,
    "ha": "center",
    "va": "bottom",
}


def unrolling_line(scene: Scene) -> ClipLine:
    """The scene's clips' line, from the cable's start to its end (`route_unroll`)."""
    clips = scene.clips
    return clip_line(
        np.array([c.position_m[:2] for c in clips]),
        np.array(scene.clip_arcs_m()),
        np.array(clips[0].axis),
        np.array(clips[-1].axis),
        scene.cable.length_m,
    )


class RouteAxes:
    """A figure's two views of one scene: `top` (x–y, m) and `side` (s–z, m)."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.line = unrolling_line(scene)
        self.fig: Figure = plt.figure(figsize=(FIGURE_WIDTH_IN, 8.0), layout="constrained")
        self.top, self.side = self.fig.subplots(2, 1, height_ratios=[3, 2])
        self.title = scene.name
        self._legend: dict[str, Any] = {}
        self._seen: list[F64Array] = [np.array([c.position_m for c in scene.clips])]

    def keep(self, label: str, handle: Any) -> None:
        """One legend entry per label (the first artist drawn with it)."""
        self._legend.setdefault(label, handle)

    def draw_scene(self) -> None:
        """Every clip and obstacle in both views, with the repulsive regions from above."""
        scene, top, side = self.scene, self.top, self.side
        arcs = scene.clip_arcs_m()
        for i, c in enumerate(scene.clips):
            x, y, z = c.position_m
            name = f"clip {i + 1}"
            disk = top.add_patch(Circle((x, y), c.radius_m, color=CLIP_COLOUR, alpha=0.7, gid=name))
            self.keep("clip (solid r_i) and its axis", disk)
            ux, uy, _ = c.axis
            half = 1.4 * c.radius_m
            top.plot([x - half * ux, x + half * ux], [y - half * uy, y + half * uy], "k-", lw=1.5)
            region = top.add_patch(
                Circle((x, y), scene.planner.field.falloff_m, fill=False, ls="--", color="0.3")
            )
            self.keep("repulsive region d_h", region)
            top.annotate(name, (x, y), textcoords="offset points", xytext=(6, 8), fontsize=8)
            s = arcs[i]
            side.add_patch(
                Rectangle(
                    (s - c.radius_m, 0.0), 2 * c.radius_m, z, color=CLIP_COLOUR, alpha=0.7, gid=name
                )
            )
            side.annotate(name, (s, z), **SIDE_LABEL)
        for k, o in enumerate(scene.obstacles):
            x, y, z = o.top_m
            name = f"obstacle {k + 1}"
            disk = top.add_patch(
                Circle((x, y), o.radius_m, color=OBSTACLE_COLOUR, alpha=0.8, gid=name)
            )
            self.keep("obstacle (solid r_k)", disk)
            top.add_patch(
                Circle((x, y), scene.obstacle_falloff_m(k), fill=False, ls="--", color="0.3")
            )
            top.annotate(name, (x, y), textcoords="offset points", xytext=(6, 8), fontsize=8)
            s = float(unroll(self.line, np.array([[x, y]]))[0])
            side.add_patch(
                Rectangle(
                    (s - o.radius_m, 0.0),
                    2 * o.radius_m,
                    z,
                    color=OBSTACLE_COLOUR,
                    alpha=0.8,
                    gid=name,
                )
            )
            side.annotate(name, (s, z), **SIDE_LABEL)
            self._seen.append(np.array([[x, y, z]]))

    def path(self, points_m: F64Array, label: str, **style: Any) -> None:
        """A path (k, 3) in m in both views (its arc along the clips' line below)."""
        if len(points_m) == 0:
            return
        (line,) = self.top.plot(points_m[:, 0], points_m[:, 1], **style)
        self.side.plot(unroll(self.line, points_m), points_m[:, 2], **style)
        self.keep(label, line)
        self._seen.append(points_m)

    def hose(self, centreline_m: F64Array) -> None:
        """The simulated hose (n + 1, 3), evenly spaced in arc from 0 to the cable's length."""
        style = {"color": "tab:green", "lw": 1.2}
        (line,) = self.top.plot(centreline_m[:, 0], centreline_m[:, 1], **style)
        arcs = np.linspace(0.0, self.scene.cable.length_m, len(centreline_m))
        self.side.plot(arcs, centreline_m[:, 2], **style)
        self.keep("hose at the end (simulated truth)", line)
        self._seen.append(centreline_m)

    def ends(self, points_m: F64Array) -> None:
        """Start and end of the executed path, marked in both views."""
        if len(points_m) == 0:
            return
        s = unroll(self.line, points_m[[0, -1]])
        for idx, marker, label in (
            (0, "o", "start of the TCP path"),
            (1, "s", "end of the TCP path"),
        ):
            p = points_m[[0, -1]][idx]
            kw = {"marker": marker, "ms": 9, "mfc": "white", "mec": "black", "mew": 1.8, "ls": ""}
            (mark,) = self.top.plot([p[0]], [p[1]], **kw)
            self.side.plot([s[idx]], [p[2]], **kw)
            self.keep(label, mark)

    def finish(self, title: str, out: str) -> None:
        """Axes in m, limits round everything drawn, the legend outside; write `out`."""
        top, side = self.top, self.side
        pts = np.vstack(self._seen)
        reach = max(
            [self.scene.planner.field.falloff_m]
            + [self.scene.obstacle_falloff_m(k) for k in range(len(self.scene.obstacles))]
        )
        lo, hi = pts[:, :2].min(axis=0) - reach, pts[:, :2].max(axis=0) + reach
        top.set_xlim(lo[0], hi[0])
        top.set_ylim(lo[1], hi[1])
        # The top view's height follows the scene's shape (equal axes), the side view's is fixed.
        top_in = float(np.clip((hi[1] - lo[1]) / (hi[0] - lo[0]) * PLOT_WIDTH_IN, 2.5, 7.5))
        self.fig.set_size_inches(FIGURE_WIDTH_IN, top_in + SIDE_HEIGHT_IN + 1.5)
        top.get_gridspec().set_height_ratios([top_in, SIDE_HEIGHT_IN])
        top.set_aspect("equal")
        top.set_xlabel("x [m]")
        top.set_ylabel("y [m]")
        top.set_title(title, fontsize=10)
        top.grid(alpha=0.3)
        side.set_xlim(-MARGIN_M, self.scene.cable.length_m + MARGIN_M)
        side.set_ylim(0.0, float(pts[:, 2].max()) + 2.0 * MARGIN_M)  # room for the names
        side.set_xlabel("arc length along the cable, s [m]")
        side.set_ylabel("height z [m]")
        side.set_title("side view unrolled along the cable (solids at the arc nearest them)")
        side.grid(alpha=0.3)
        self.fig.legend(
            list(self._legend.values()), list(self._legend), loc="outside right upper", fontsize=8
        )
        self.fig.savefig(out, dpi=110)

    def close(self) -> None:
        """Free the figure."""
        plt.close(self.fig)


def _phase_runs(summary: RouteSummary) -> list[tuple[RoutePhase | None, F64Array]]:
    """The executed path cut into its phases; each run keeps the next one's first sample,
    so the drawn path is unbroken (phase None: the summary has no phases)."""
    p = summary.executed_path_m
    if not summary.phases:
        return [(None, p)]
    starts = [ph.start for ph in summary.phases] + [len(p)]
    return [
        (ph.phase, p[a : min(b + 1, len(p))])
        for ph, a, b in zip(summary.phases, starts[:-1], starts[1:], strict=True)
    ]


def route_figure(scene: Scene, summary: RouteSummary, truth: SimTruth | None) -> RouteAxes:
    """The picture of one route, drawn (not written)."""
    view = RouteAxes(scene)
    view.draw_scene()
    for phase, run in _phase_runs(summary):
        colour, label = ("black", "executed TCP path") if phase is None else PHASE_STYLE[phase]
        view.path(run, label, color=colour, lw=2.4)
    for path in summary.planned_paths_m:  # over the executed path, which mostly follows it
        view.path(path, PLANNED, color="tab:orange", lw=1.4, ls="--", dashes=(3, 2), zorder=3)
    if truth is not None:
        view.hose(truth.centreline_m)
    view.ends(summary.executed_path_m)
    view.title = (
        f"{scene.name}: {summary.outcome}"
        + (f" ({summary.reason})" if summary.reason else "")
        + f"; clips inserted {list(summary.clips_inserted) or 'none'}, "
        f"collisions {summary.collisions}"
    )
    return view


def plot_route(scene: Scene, summary: RouteSummary, truth: SimTruth | None, out: str) -> None:
    """Write the picture of one route to `out`."""
    view = route_figure(scene, summary, truth)
    try:
        view.finish(view.title, out)
    finally:
        view.close()


def routes_figure(scene: Scene, runs: list[tuple[str, RouteSummary]]) -> RouteAxes:
    """The executed TCP paths of several runs over one scene, drawn (not written)."""
    view = RouteAxes(scene)
    view.draw_scene()
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for n, (label, summary) in enumerate(runs):
        mark = "" if summary.outcome == "routed" else " (not routed)"
        path_label = f"executed TCP path, {label}{mark}"
        view.path(summary.executed_path_m, path_label, color=colours[n % len(colours)])
    view.title = f"{scene.name}: executed TCP paths of {len(runs)} runs"
    return view


def plot_routes(scene: Scene, runs: list[tuple[str, RouteSummary]], out: str) -> None:
    """Write the executed TCP paths of several runs over one scene to `out`."""
    view = routes_figure(scene, runs)
    try:
        view.finish(view.title, out)
    finally:
        view.close()
