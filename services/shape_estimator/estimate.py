"""The global shape estimate S_F of paper Section IV: request checks, model, solve, result.

`estimate_shape(scene, clipped, tcp, params)` builds the holds (the clipped clips, and the
gripper when `tcp` is given), lays the n links out along the whole cable (`holds.py`), builds
the initial guess of Algorithms 1 and 2 (`initial_guess.py`) or takes a warm start, solves for
the rest shape with Newton ("fast", `newton.py`) or the paper's explicit Euler ("euler",
`euler.py`), and returns the nodes, S_F as a `CableCurve`, the peak bending strain and the
reactions. Impossible requests raise `ShapeRequestError`, never a wrong shape.

Arc lengths: clip i sits at `scene.clip_arcs_m()[i]` from the cable's start (clip 1 at
`first_clip_arc_m`); with the gripper, s̄ is the arc from the last clipped clip before c_N to
the TCP, and the rest up to c_N (the paper's l_T − [s̄ + Σ s_i]) lies between TCP and c_N.
The stretch before clip 1 and the tail after c_N hang free.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np

from services.shape_estimator.errors import NotConvergedError, ShapeRequestError
from services.shape_estimator.euler import solve_euler
from services.shape_estimator.holds import Hold, NodeLayout, layout_nodes
from services.shape_estimator.initial_guess import initial_nodes
from services.shape_estimator.model import GRAVITY_M_S2, CableModel, SolveResult
from services.shape_estimator.newton import solve_newton
from services.shape_estimator.reactions import Reaction, hold_reactions, max_bending_strain
from shared.arrays import F64Array
from shared.curve import CableCurve
from shared.gripper import GripperGeometry
from shared.params import ShapeParams
from shared.scene import Scene

__all__ = ["Reaction", "ShapeEstimate", "ShapeRequestError", "TcpHold", "estimate_shape"]

Solver = Literal["fast", "euler"]
_QUAT_NORM_TOL = 1e-3
_STRETCH_TOL_M = 5e-3  # the TCP holds the cable within ±8 mm (pad height): taut within 5 mm
_INDEX_TYPES = (int, np.integer)


SIM_PAD_LENGTH_M = GripperGeometry().pad_length_m
"""The simulated cell's pads' length along x_E (the cell file gives a real cell's)."""


@dataclass(frozen=True)
class TcpHold:
    """The gripper holding the cable: TCP pose, s̄ (the arc from the last clipped clip) and
    the straight stretch the pads hold (their length along x_E, m)."""

    position_m: F64Array  # (3,)
    orientation_wxyz: F64Array  # (4,) unit quaternion; the TCP x axis is the cable direction u
    arc_from_last_clip_m: float  # s̄
    held_length_m: float = SIM_PAD_LENGTH_M


@dataclass(frozen=True)
class ShapeEstimate:
    """The rest shape: nodes, S_F, peak bending strain, reactions, how the solve went."""

    nodes_m: F64Array  # (n + 1, 3)
    max_bending_strain: float
    clip_reactions: tuple[Reaction, ...]  # one per clipped clip, in the order of `clipped`
    gripper_reaction: Reaction | None
    held_nodes: tuple[int, ...]
    solver: str
    iterations: int
    residual_n: float
    converged: bool
    node_arcs_m: F64Array  # (n + 1,) each node's rest arc length from the cable's start

    @cached_property
    def curve(self) -> CableCurve:
        """S_F, the cubic spline through the nodes (built on first use: it costs about a solve)."""
        return CableCurve(self.nodes_m)


def estimate_shape(
    scene: Scene,
    clipped: Sequence[int],
    tcp: TcpHold | None,
    params: ShapeParams,
    solver: Solver = "fast",
    warm_start_m: F64Array | None = None,
    *,
    warm_start_arcs_m: F64Array | None = None,
    gravity_m_s2: float = GRAVITY_M_S2,
    max_iterations: int | None = None,
    allow_unconverged: bool = False,
) -> ShapeEstimate:
    """Estimate S_F for `clipped` (0-based, ascending, with 0 and N − 1) and the gripper.

    `warm_start_m` (k, 3) is a previous rest shape (any k); pass its `node_arcs_m` as
    `warm_start_arcs_m` to place it exactly, else its nodes are placed by cumulative chord.
    `max_iterations` caps Newton iterations or Euler steps; an unconverged solve raises
    NotConvergedError unless `allow_unconverged` (then `converged` is False).
    """
    if solver not in ("fast", "euler"):
        raise ShapeRequestError(f"solver must be 'fast' or 'euler', got {solver!r}")
    clips = _check_clipped(scene, clipped)
    holds = _holds(scene, clips, tcp)
    layout = layout_nodes(holds, scene.cable.length_m, params.n_links)
    _check_spans(holds, layout)
    model = CableModel.from_node_arcs(
        scene.cable,
        layout.node_arcs_m,
        layout.held_links_mask(),
        damping_n_s_per_m=params.damping_n_s_per_m,
        gravity_m_s2=gravity_m_s2,
    )
    held = layout.held_mask()
    if warm_start_m is None:
        start = initial_nodes(holds, layout, scene.cable.length_m, params.spline_points)
    else:
        start = _warm_start(warm_start_m, warm_start_arcs_m, layout, scene.cable.length_m)
    result = _solve(model, start, held, solver, max_iterations)
    if not result.converged and not allow_unconverged:
        raise NotConvergedError(
            f"the {solver} solve did not converge in {result.iterations} "
            f"{'iterations' if solver == 'fast' else 'steps'}: largest force on a free node "
            f"{result.residual_n:.3g} N"
        )
    nodes = result.nodes_m
    if not np.all(np.isfinite(nodes)):
        raise ShapeRequestError(f"the {solver} solve diverged (non-finite node positions)")
    reactions = hold_reactions(model, nodes, layout, holds, result.gradient_n)
    grip = [k for k, h in enumerate(holds) if h.kind == "gripper"]
    return ShapeEstimate(
        nodes_m=nodes,
        max_bending_strain=max_bending_strain(model, nodes, result.bend_angles_rad),
        clip_reactions=tuple(r for r, h in zip(reactions, holds, strict=True) if h.kind == "clip"),
        gripper_reaction=reactions[grip[0]] if grip else None,
        held_nodes=tuple(int(j) for j in np.flatnonzero(held)),
        solver=solver,
        iterations=result.iterations,
        residual_n=result.residual_n,
        converged=result.converged,
        node_arcs_m=layout.node_arcs_m,
    )


def tcp_axis(orientation_wxyz: F64Array) -> F64Array:
    """The TCP x axis in the world, (3,), from a unit quaternion (w, x, y, z)."""
    w, x, y, z = orientation_wxyz
    return np.array([1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)])


def _solve(
    model: CableModel,
    start: F64Array,
    held: np.typing.NDArray[np.bool_],
    solver: Solver,
    max_iterations: int | None,
) -> SolveResult:
    if solver == "fast":
        if max_iterations is None:
            return solve_newton(model, start, held)
        return solve_newton(model, start, held, max_iterations=max_iterations)
    if max_iterations is None:
        return solve_euler(model, start, held)
    return solve_euler(model, start, held, max_steps=max_iterations)


def _check_clipped(scene: Scene, clipped: Sequence[int]) -> list[int]:
    n_clips = len(scene.clips)
    clips = list(clipped)
    if any(isinstance(c, bool) or not isinstance(c, _INDEX_TYPES) for c in clips):
        raise ShapeRequestError(f"clipped must be clip indices (integers), got {clips}")
    clips = [int(c) for c in clips]
    bad = [c for c in clips if not 0 <= c < n_clips]
    if bad:
        raise ShapeRequestError(
            f"clipped {[c + 1 for c in bad]} (1-based) out of range: the scene has clips 1 to "
            f"{n_clips}"
        )
    if any(b <= a for a, b in itertools.pairwise(clips)):
        raise ShapeRequestError(
            f"clipped must be in strictly ascending routing order, got "
            f"{[c + 1 for c in clips]} (1-based)"
        )
    if not clips or clips[0] != 0 or clips[-1] != n_clips - 1:
        raise ShapeRequestError(
            f"clipped must contain clip 1 and clip {n_clips} (the cable's ends), got "
            f"{[c + 1 for c in clips]} (1-based)"
        )
    return clips


def _holds(scene: Scene, clips: list[int], tcp: TcpHold | None) -> tuple[Hold, ...]:
    arcs = scene.clip_arcs_m()
    holds = [
        Hold(
            kind="clip",
            label=f"clip {i + 1}",
            arc_m=arcs[i],
            point_m=np.array(scene.clips[i].position_m, dtype=np.float64),
            axis=np.array(scene.clips[i].axis, dtype=np.float64),
            length_m=scene.clips[i].held_length_m,
        )
        for i in clips
    ]
    if tcp is None:
        return tuple(holds)
    position, axis, s_bar = _check_tcp(tcp)
    n_clips = len(scene.clips)
    last = max(c for c in clips if c < n_clips - 1)
    remaining = arcs[-1] - arcs[last] - s_bar
    if remaining <= 0:
        raise ShapeRequestError(
            f"s̄ = {s_bar * 1e3:.1f} mm reaches past clip {n_clips}: only "
            f"{(arcs[-1] - arcs[last]) * 1e3:.1f} mm of cable lie between clip {last + 1} and "
            f"clip {n_clips}"
        )
    tcp_m = position.tolist()
    gap = math.dist(tcp_m, scene.clips[last].position_m)
    if gap > s_bar + _STRETCH_TOL_M:
        raise ShapeRequestError(
            f"the TCP is {gap * 1e3:.1f} mm from clip {last + 1} but s̄ = {s_bar * 1e3:.1f} mm of "
            f"cable lies between them: the cable would have to stretch "
            f"{(gap - s_bar) * 1e3:.1f} mm"
        )
    gap = math.dist(scene.clips[-1].position_m, tcp_m)
    if gap > remaining + _STRETCH_TOL_M:
        raise ShapeRequestError(
            f"the TCP is {gap * 1e3:.1f} mm from clip {n_clips} but only "
            f"{remaining * 1e3:.1f} mm of cable remain between them: the cable would have to "
            f"stretch {(gap - remaining) * 1e3:.1f} mm"
        )
    grip = Hold(
        kind="gripper",
        label="the gripper",
        arc_m=arcs[last] + s_bar,
        point_m=position,
        axis=axis,
        length_m=tcp.held_length_m,
    )
    holds.insert(clips.index(last) + 1, grip)
    return tuple(holds)


def _check_tcp(tcp: TcpHold) -> tuple[F64Array, F64Array, float]:
    position = np.asarray(tcp.position_m, dtype=np.float64)
    quat = np.asarray(tcp.orientation_wxyz, dtype=np.float64)
    if position.shape != (3,) or quat.shape != (4,):
        raise ShapeRequestError(
            f"TCP position must be (3,) and orientation (4,), got {position.shape} and {quat.shape}"
        )
    s_bar = float(tcp.arc_from_last_clip_m)
    q = quat.tolist()
    if not all(math.isfinite(v) for v in (*position.tolist(), *q, s_bar)):
        raise ShapeRequestError("the TCP pose or s̄ contains NaN or infinity")
    norm = math.sqrt(math.fsum(v * v for v in q))
    if abs(norm - 1.0) > _QUAT_NORM_TOL:
        raise ShapeRequestError(f"the TCP orientation must be a unit quaternion, |q| = {norm:.6g}")
    if s_bar <= 0:
        raise ShapeRequestError(f"s̄ must be positive, got {s_bar * 1e3:.1f} mm")
    if not (np.isfinite(tcp.held_length_m) and tcp.held_length_m > 0):
        raise ShapeRequestError(f"the held length must be positive, got {tcp.held_length_m}")
    return position, tcp_axis(quat / norm), s_bar


def _check_spans(holds: tuple[Hold, ...], layout: NodeLayout) -> None:
    """Between consecutive holds the free cable must reach from one held end to the next."""
    links = np.array(layout.held_link)
    arcs = layout.node_arcs_m
    ends = layout.held_positions_m
    gaps = np.sqrt(np.square(ends[1:, 0] - ends[:-1, 1]).sum(axis=1))
    free = arcs[links[1:]] - arcs[links[:-1] + 1]
    too_far = np.flatnonzero(gaps > free + _STRETCH_TOL_M)
    if too_far.size:
        k = int(too_far[0])
        raise ShapeRequestError(
            f"between {holds[k].label} and {holds[k + 1].label} the held ends are "
            f"{gaps[k] * 1e3:.1f} mm apart with only {free[k] * 1e3:.1f} mm of free cable: the "
            f"cable would have to stretch {(gaps[k] - free[k]) * 1e3:.1f} mm"
        )


def _warm_start(
    previous_m: F64Array, arcs_m: F64Array | None, layout: NodeLayout, cable_length_m: float
) -> F64Array:
    """Resample a previous rest shape (k, 3) at the new node arcs; move it onto the holds.

    The previous nodes are placed by their arcs, or by cumulative chord scaled to l_T, so a
    warm start survives a change of n or a hold moving along the cable. The displacement that
    puts the held nodes in place is interpolated linearly in arc between them (constant on the
    tails).
    """
    prev = np.asarray(previous_m, dtype=np.float64)
    if prev.ndim != 2 or prev.shape[1] != 3 or prev.shape[0] < 2:
        raise ShapeRequestError(f"warm start must be (k >= 2, 3) node positions, got {prev.shape}")
    if not np.isfinite(prev).all():
        raise ShapeRequestError("warm start contains NaN or infinity")
    if arcs_m is not None:
        chord = np.asarray(arcs_m, dtype=np.float64)
        if chord.shape != (len(prev),) or not np.isfinite(chord).all():
            raise ShapeRequestError(f"warm start arcs must be finite, shape ({len(prev)},)")
        if (chord[1:] <= chord[:-1]).any():
            raise ShapeRequestError("warm start arcs must increase strictly")
    else:
        chord = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(prev, axis=0), axis=1))))
        if chord[-1] <= 0:
            raise ShapeRequestError("warm start nodes all coincide")
        chord *= cable_length_m / chord[-1]
    sigma = layout.node_arcs_m
    nodes = np.empty((len(sigma), 3))
    for i in range(3):
        nodes[:, i] = np.interp(sigma, chord, prev[:, i])
    held = layout.held_mask()
    placed = layout.place_held(nodes)
    shift = placed[held] - nodes[held]
    for i in range(3):
        nodes[:, i] += np.interp(sigma, sigma[held], shift[:, i])
    nodes[held] = placed[held]
    return nodes
