"""`cableroute shape SCENE.yaml`: the global shape estimate S_F from the command line.

    cableroute shape SCENE.yaml [--clipped 1,2,5] [--tcp X Y Z QW QX QY QZ --tcp-arc S]
                     [--links N] [--solver fast|euler] [--json OUT.json] [--plot OUT.png]

The same `estimate_shape` the shape-estimator service runs, without a bus. Clip numbers are
1-based as users see them; clip 1 and clip N hold the cable's ends and are always clipped.
Prints a short summary; `--json` writes nodes_m, curve_m (200 points of S_F at equal arc
spacing from clip 1's point to clip N's point), max_bending_strain, solve_ms and the
reactions; `--plot` draws S_F over the clips from above and from the side (paper Figure 5).
Impossible requests print the reason on stderr and exit with code 2.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from services.commands.exit_codes import EXIT_BAD_INPUT, EXIT_DONE, fail
from services.commands.outputs import output_file, picture_file
from shared.errors import CableRouteError
from shared.scene import Scene, load_scene

if TYPE_CHECKING:  # the estimator imports scipy: only when the command runs
    from services.shape_estimator.estimate import ShapeEstimate, TcpHold

CURVE_POINTS = 200


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `shape` subcommand to the main CLI."""
    parser = sub.add_parser(
        "shape",
        help="estimate the cable's global shape S_F (paper Section IV)",
        description=(
            "Estimate the rest shape of the cable held by the clipped clips and, optionally, "
            "the gripper; print a summary, optionally write JSON and a plot."
        ),
    )
    parser.add_argument("scene", metavar="SCENE.yaml", type=Path, help="scene file")
    parser.add_argument(
        "--clipped",
        default="",
        metavar="1,2,5",
        help="clips holding the cable, 1-based, comma separated (clip 1 and N always are)",
    )
    parser.add_argument(
        "--tcp",
        nargs=7,
        type=float,
        metavar=("X", "Y", "Z", "QW", "QX", "QY", "QZ"),
        help="the gripper holds the cable: TCP position (m) and unit quaternion (w, x, y, z)",
    )
    parser.add_argument(
        "--tcp-arc",
        type=float,
        metavar="S",
        help="s̄: cable arc (m) from the last clipped clip before N to the TCP",
    )
    parser.add_argument("--links", type=int, metavar="N", help="the paper's n (default 19)")
    parser.add_argument("--solver", choices=("fast", "euler"), default="fast")
    parser.add_argument("--json", type=Path, metavar="OUT.json", help="write the estimate")
    parser.add_argument("--plot", type=Path, metavar="OUT.png", help="draw top and side views")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the `shape` command; 0 on success, 2 on an impossible request."""
    try:
        scene = load_scene(args.scene)
        json_file = None if args.json is None else output_file(args.json)
        plot_file = None if args.plot is None else picture_file(args.plot)
        clipped = _clipped(args.clipped, len(scene.clips))
        tcp = _tcp(args.tcp, args.tcp_arc)
        params = scene.planner.shape
        if args.links is not None:
            if not 2 <= args.links <= 2000:
                raise CableRouteError(f"--links must be between 2 and 2000, got {args.links}")
            params = params.model_copy(update={"n_links": args.links})
        start = time.perf_counter()
        from services.shape_estimator.estimate import estimate_shape

        estimate = estimate_shape(scene, clipped, tcp, params, solver=args.solver)
        solve_ms = (time.perf_counter() - start) * 1e3
    except CableRouteError as exc:
        return fail("shape", exc, EXIT_BAD_INPUT)
    print(_summary(scene, clipped, tcp, estimate, solve_ms))
    if json_file is not None:
        report = _report(scene, clipped, tcp, estimate, solve_ms)
        json_file.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
        print(f"wrote {json_file}")
    if plot_file is not None:
        _plot(scene, clipped, tcp, estimate, plot_file)
        print(f"wrote {plot_file}")
    return EXIT_DONE


def _clipped(text: str, n_clips: int) -> list[int]:
    """1-based "1,2,5" → sorted 0-based indices, with clip 1 and clip N added."""
    numbers: list[int] = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        try:
            numbers.append(int(part))
        except ValueError:
            raise CableRouteError(f"--clipped: {part!r} is not a clip number") from None
    bad = [k for k in numbers if not 1 <= k <= n_clips]
    if bad:
        raise CableRouteError(f"--clipped: no clip {bad[0]}; the scene has clips 1 to {n_clips}")
    return sorted({0, n_clips - 1, *(k - 1 for k in numbers)})


def _tcp(values: list[float] | None, arc_m: float | None) -> TcpHold | None:
    from services.shape_estimator.estimate import TcpHold

    if values is None and arc_m is None:
        return None
    if values is None or arc_m is None:
        raise CableRouteError("--tcp and --tcp-arc go together")
    return TcpHold(
        position_m=np.array(values[:3], dtype=np.float64),
        orientation_wxyz=np.array(values[3:], dtype=np.float64),
        arc_from_last_clip_m=arc_m,
    )


def _curve_between_end_clips(scene: Scene, estimate: ShapeEstimate) -> np.ndarray:
    curve = estimate.curve
    start = curve.closest_arc(np.array(scene.clips[0].position_m))
    end = curve.closest_arc(np.array(scene.clips[-1].position_m))
    return curve.point(np.linspace(start, end, CURVE_POINTS))


def _vec(array: np.ndarray) -> list[float]:
    return [float(v) for v in array]


def _report(
    scene: Scene,
    clipped: list[int],
    tcp: TcpHold | None,
    estimate: ShapeEstimate,
    solve_ms: float,
) -> dict[str, Any]:
    grip = estimate.gripper_reaction
    return {
        "scene": scene.name,
        "clipped": [c + 1 for c in clipped],
        "tcp": None
        if tcp is None
        else {
            "position_m": _vec(tcp.position_m),
            "orientation_wxyz": _vec(tcp.orientation_wxyz),
            "arc_from_last_clip_m": tcp.arc_from_last_clip_m,
        },
        "n_links": len(estimate.nodes_m) - 1,
        "solver": estimate.solver,
        "iterations": estimate.iterations,
        "residual_n": estimate.residual_n,
        "converged": estimate.converged,
        "solve_ms": solve_ms,
        "max_bending_strain": estimate.max_bending_strain,
        "nodes_m": [_vec(p) for p in estimate.nodes_m],
        "curve_m": [_vec(p) for p in _curve_between_end_clips(scene, estimate)],
        "clip_reactions": [
            {"clip": c + 1, "force_n": _vec(r.force_n), "moment_nm": _vec(r.moment_nm)}
            for c, r in zip(clipped, estimate.clip_reactions, strict=True)
        ],
        "gripper_reaction": None
        if grip is None
        else {"force_n": _vec(grip.force_n), "moment_nm": _vec(grip.moment_nm)},
    }


def _summary(
    scene: Scene,
    clipped: list[int],
    tcp: TcpHold | None,
    estimate: ShapeEstimate,
    solve_ms: float,
) -> str:
    holder = "no gripper" if tcp is None else f"gripper at s̄ = {tcp.arc_from_last_clip_m:.3f} m"
    work = "iterations" if estimate.solver == "fast" else "steps"
    lines = [
        f"{scene.name}: clips {','.join(str(c + 1) for c in clipped)} of {len(scene.clips)} "
        f"clipped, {holder}",
        f"n = {len(estimate.nodes_m) - 1} links, {estimate.solver} solver: "
        f"{estimate.iterations} {work}, {solve_ms:.1f} ms, residual {estimate.residual_n:.2g} N",
        f"max bending strain {estimate.max_bending_strain * 100:.2f} %",
    ]
    named = [(f"clip {c + 1}", r) for c, r in zip(clipped, estimate.clip_reactions, strict=True)]
    if estimate.gripper_reaction is not None:
        named.append(("gripper", estimate.gripper_reaction))
    for name, reaction in named:
        f = reaction.force_n
        lines.append(
            f"  {name:8s} force ({f[0]:+.3f}, {f[1]:+.3f}, {f[2]:+.3f}) N, "
            f"|moment| {np.linalg.norm(reaction.moment_nm):.4f} N·m"
        )
    return "\n".join(lines)


def _plot(
    scene: Scene, clipped: list[int], tcp: TcpHold | None, estimate: ShapeEstimate, out: Path
) -> None:
    """Top (x–y) and side (x–z) views of S_F, its nodes, the clips and obstacles."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Rectangle

    curve = estimate.curve.sample(400)
    nodes = estimate.nodes_m
    fig, (top, side) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    floor = min(float(curve[:, 2].min()), *(c.position_m[2] for c in scene.clips)) - 0.03
    for i, c in enumerate(scene.clips):
        x, y, z = c.position_m
        held = i in clipped
        color = "tab:green" if held else "tab:gray"
        top.add_patch(Circle((x, y), c.radius_m, fill=False, color=color))
        u = np.array(c.axis) * c.radius_m
        top.plot([x - u[0], x + u[0]], [y - u[1], y + u[1]], color=color, lw=2)
        top.annotate(f"c{i + 1}", (x, y + c.radius_m), ha="center", va="bottom", fontsize=8)
        side.add_patch(
            Rectangle((x - c.radius_m, floor), 2 * c.radius_m, z - floor, alpha=0.25, color=color)
        )
    for o in scene.obstacles:
        x, y, z = o.top_m
        top.add_patch(Circle((x, y), o.radius_m, alpha=0.3, color="tab:red"))
        side.add_patch(
            Rectangle(
                (x - o.radius_m, floor), 2 * o.radius_m, z - floor, alpha=0.3, color="tab:red"
            )
        )
    for ax, k in ((top, 1), (side, 2)):
        ax.plot(curve[:, 0], curve[:, k], color="tab:blue", label="S_F")
        ax.plot(nodes[:, 0], nodes[:, k], ".", color="tab:blue", ms=4)
        held_nodes = np.asarray(estimate.held_nodes)
        ax.plot(
            nodes[held_nodes, 0], nodes[held_nodes, k], "s", color="k", ms=4, label="held nodes"
        )
        if tcp is not None:
            ax.plot(tcp.position_m[0], tcp.position_m[k], "^", color="tab:orange", label="TCP")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
    top.set_ylabel("y [m]")
    side.set_ylabel("z [m]")
    side.set_xlabel("x [m]")
    top.set_title(
        f"{scene.name}: S_F, {estimate.solver} solver, n = {len(nodes) - 1}, "
        f"max bending strain {estimate.max_bending_strain * 100:.2f} %"
    )
    top.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
