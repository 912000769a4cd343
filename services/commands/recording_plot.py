"""`cableroute recording plot FILE`: PNG pictures of a run, as far as the recording allows.

- `paths.png`: from above and from the side, the scene (clips with their axes, obstacles,
  the repulsive region d_h around each), the executed TCP path (RobotState), the planned
  paths (PlanResult), the commanded goals (MotionRequest) and the last cable estimate;
- `progress.png`: ΔS and Δχ over time (RoutingStatus), with the routing events;
- `tactile.png`: both pads' taxel loads (TactileFrame) at chosen routing steps;
- `timing.png`: how long each routing step took, the estimator's and the planner's solve
  times, and the message rate of every channel.

A picture whose data is not in the recording is skipped and said so.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib as mpl

mpl.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Circle, Rectangle

from services.recorder.drivers.mcap_read import iter_recorded
from shared.errors import DecodeError
from shared.messages import (
    CableShape,
    MotionRequest,
    PlanResult,
    RobotState,
    RoutingEvent,
    RoutingStatus,
    SceneAnnouncement,
    TactileFrame,
)
from shared.scene import Scene


@dataclass
class Run:
    """The decoded data of a recording that the pictures use (times in s from the start)."""

    t0_ns: int = 0
    scene: Scene | None = None
    tcp_t: list[float] = field(default_factory=list)
    tcp_m: list[tuple[float, float, float]] = field(default_factory=list)
    plans: list[tuple[float, PlanResult]] = field(default_factory=list)
    motions: list[tuple[float, MotionRequest]] = field(default_factory=list)
    shapes: list[tuple[float, CableShape]] = field(default_factory=list)
    statuses: list[tuple[float, RoutingStatus]] = field(default_factory=list)
    events: list[tuple[float, RoutingEvent]] = field(default_factory=list)
    frames: list[tuple[float, TactileFrame]] = field(default_factory=list)
    arrivals: dict[str, list[float]] = field(default_factory=lambda: defaultdict(list))
    undecodable: int = 0


def load_run(path: Path) -> Run:
    """Read and decode what the pictures need."""
    run = Run()
    first: int | None = None
    for rec in iter_recorded(path):
        if first is None:
            first = rec.log_time_ns
            run.t0_ns = first
        t = (rec.log_time_ns - first) / 1e9
        run.arrivals[rec.key].append(t)
        if not rec.schema_name:
            continue
        try:
            msg = rec.decode()
        except DecodeError:
            run.undecodable += 1
            continue
        if isinstance(msg, SceneAnnouncement):
            run.scene = msg.scene
        elif isinstance(msg, RobotState):
            run.tcp_t.append(t)
            p = msg.tcp.position_m
            run.tcp_m.append((float(p[0]), float(p[1]), float(p[2])))
        elif isinstance(msg, PlanResult):
            run.plans.append((t, msg))
        elif isinstance(msg, MotionRequest):
            run.motions.append((t, msg))
        elif isinstance(msg, CableShape):
            run.shapes.append((t, msg))
        elif isinstance(msg, RoutingStatus):
            run.statuses.append((t, msg))
        elif isinstance(msg, RoutingEvent):
            run.events.append((t, msg))
        elif isinstance(msg, TactileFrame):
            run.frames.append((t, msg))
    return run


def _draw_scene(ax: Axes, scene: Scene, side: bool) -> None:
    d_h = scene.planner.field.falloff_m
    for i, clip in enumerate(scene.clips):
        x, y, z = clip.position_m
        if side:
            ax.plot([x, x], [0.0, z], color="0.4", lw=4, alpha=0.5)
            ax.annotate(f"c{i + 1}", (x, z), textcoords="offset points", xytext=(3, 3))
            continue
        ux, uy, _ = clip.axis
        ax.add_patch(Circle((x, y), clip.radius_m, color="0.5", alpha=0.5))
        ax.add_patch(Circle((x, y), d_h, fill=False, ls="--", color="0.3", lw=0.8))
        ax.plot([x - ux * 0.02, x + ux * 0.02], [y - uy * 0.02, y + uy * 0.02], "k-", lw=2)
        ax.annotate(f"c{i + 1}", (x, y), textcoords="offset points", xytext=(4, 4))
    for k, ob in enumerate(scene.obstacles):
        x, y, top = ob.top_m
        if side:
            ax.add_patch(Rectangle((x - ob.radius_m, 0.0), 2 * ob.radius_m, top, color="tab:brown"))
            continue
        ax.add_patch(Circle((x, y), ob.radius_m, color="tab:brown", alpha=0.8))
        d_k = scene.obstacle_falloff_m(k)
        ax.add_patch(Circle((x, y), d_k, fill=False, ls="--", color="tab:brown", lw=0.8))
        ax.annotate(f"o{k + 1}", (x, y), textcoords="offset points", xytext=(4, -10))


def plot_paths(run: Run, out: Path) -> bool:
    """Top and side views of the scene and every path; False if there is nothing to draw."""
    if run.scene is None and not run.tcp_m and not run.plans and not run.shapes:
        return False
    fig, (top, side) = plt.subplots(1, 2, figsize=(14, 6))
    for ax, (i, j), is_side in ((top, (0, 1), False), (side, (0, 2), True)):
        if run.scene is not None:
            _draw_scene(ax, run.scene, is_side)
        for n, (_, plan) in enumerate(run.plans):
            ax.plot(
                plan.path_m[:, i],
                plan.path_m[:, j],
                color="tab:red",
                lw=1,
                alpha=0.7,
                label="planned" if n == 0 else None,
            )
        for n, (_, motion) in enumerate(run.motions):
            ax.plot(
                motion.positions_m[:, i],
                motion.positions_m[:, j],
                "x",
                color="tab:purple",
                ms=3,
                label="commanded" if n == 0 else None,
            )
        if run.tcp_m:
            tcp = np.array(run.tcp_m)
            ax.plot(tcp[:, i], tcp[:, j], color="tab:green", lw=1.5, label="executed TCP")
        if run.shapes:
            nodes = run.shapes[-1][1].nodes_m
            ax.plot(nodes[:, i], nodes[:, j], "o-", color="tab:blue", ms=2, label="last S_F")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("z [m]" if is_side else "y [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, lw=0.3)
    top.set_title("from above")
    side.set_title("from the side")
    top.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return True


def plot_progress(run: Run, out: Path) -> bool:
    """ΔS and Δχ over time with the routing events; False without RoutingStatus."""
    if not run.statuses:
        return False
    t = np.array([s[0] for s in run.statuses])
    delta_s = np.array([s[1].delta_s_m for s in run.statuses])
    chi = np.array(
        [math.nan if s[1].lookahead_m is None else s[1].lookahead_m for s in run.statuses]
    )
    fig, ax = plt.subplots(figsize=(12, 4.5))
    ax.step(t, delta_s * 100, where="post", label="ΔS [cm]")
    ax.step(t, chi * 100, where="post", label="Δχ [cm]")
    for te, ev in run.events:
        if ev.kind != "transition":
            ax.axvline(te, color="0.6", lw=0.6, ls=":")
            ax.annotate(ev.kind, (te, ax.get_ylim()[1]), rotation=90, fontsize=7, va="top")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("cm")
    ax.legend()
    ax.grid(True, lw=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return True


def _step_starts(run: Run) -> dict[int, float]:
    starts: dict[int, float] = {}
    for t, status in run.statuses:
        starts.setdefault(status.step, t)
    return starts


def plot_tactile(run: Run, out: Path, steps: list[int] | None) -> bool:
    """Taxel loads of both pads at chosen steps (or evenly spread times); False if none."""
    if not run.frames:
        return False
    times = [t for t, _ in run.frames]
    starts = _step_starts(run)
    picks: list[tuple[str, float]]
    if steps:
        picks = [(f"step {s}", starts[s]) for s in steps if s in starts]
    elif starts:
        chosen = sorted(starts)[:: max(1, len(starts) // 4)][:4]
        picks = [(f"step {s}", starts[s]) for s in chosen]
    else:
        picks = [(f"t={t:.2f} s", t) for t in np.linspace(times[0], times[-1], 4)]
    if not picks:
        return False
    frames = []
    for label, at in picks:
        i = min(int(np.searchsorted(times, at)), len(times) - 1)
        frames.append((label, run.frames[i][1]))
    vmax = max(float(np.max(f.forces_n)) for _, f in frames) or 1.0
    fig, axes = plt.subplots(2, len(frames), figsize=(3 * len(frames), 5.5), squeeze=False)
    image = None
    for col, (label, frame) in enumerate(frames):
        for pad in range(2):
            ax = axes[pad][col]
            image = ax.imshow(frame.forces_n[pad], vmin=0.0, vmax=vmax, cmap="magma")
            ax.set_title(f"{label}, pad {pad}", fontsize=9)
            ax.set_xticks([])
            ax.set_yticks([])
    if image is not None:
        fig.colorbar(image, ax=axes.ravel().tolist(), label="load [N]")
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return True


def plot_timing(run: Run, out: Path) -> bool:
    """Step durations, solve times and channel rates; False for an empty recording."""
    if not run.arrivals:
        return False
    fig, (steps_ax, solve_ax, rate_ax) = plt.subplots(3, 1, figsize=(12, 12))
    starts = _step_starts(run)
    if starts:
        order = sorted(starts)
        ends = [starts[b] for b in order[1:]] + [max(t for t, _ in run.statuses)]
        steps_ax.bar(order, [end - starts[s] for s, end in zip(order, ends, strict=True)])
    steps_ax.set_title("duration of each routing step [s]")
    steps_ax.set_xlabel("step")
    if run.shapes:
        solve_ax.plot(
            [t for t, _ in run.shapes], [s.solve_ms for _, s in run.shapes], ".", label="S_F solve"
        )
    if run.plans:
        solve_ax.plot(
            [t for t, _ in run.plans], [p.plan_ms for _, p in run.plans], ".", label="plan"
        )
    solve_ax.set_title("solve times [ms]")
    solve_ax.set_xlabel("time [s]")
    if run.shapes or run.plans:
        solve_ax.legend()
    end = max(max(v) for v in run.arrivals.values())
    bins = np.arange(0.0, max(end, 1.0) + 1.0, 1.0)
    for key, arrivals in sorted(run.arrivals.items()):
        if len(arrivals) > 2:
            counts, _ = np.histogram(arrivals, bins=bins)
            rate_ax.step(bins[:-1], counts, where="post", label=key.split("/", 2)[-1], lw=1)
    rate_ax.set_title("messages per second, by channel")
    rate_ax.set_xlabel("time [s]")
    rate_ax.legend(fontsize=7, ncol=4, loc="upper left", bbox_to_anchor=(0.0, -0.18))
    for ax in (steps_ax, solve_ax, rate_ax):
        ax.grid(True, lw=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return True


def plot_recording(path: Path, out_dir: Path, steps: list[int] | None = None) -> list[Path]:
    """Write every picture the recording allows into `out_dir`; the files written."""
    run = load_run(path)
    out_dir.mkdir(parents=True, exist_ok=True)
    pictures: list[tuple[str, Callable[[Path], bool]]] = [
        ("paths.png", lambda p: plot_paths(run, p)),
        ("progress.png", lambda p: plot_progress(run, p)),
        ("tactile.png", lambda p: plot_tactile(run, p, steps)),
        ("timing.png", lambda p: plot_timing(run, p)),
    ]
    written = []
    for name, draw in pictures:
        target = out_dir / name
        if draw(target):
            written.append(target)
    return written
