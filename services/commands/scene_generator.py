"""The scenario generator: feasible boards drawn from a seed, and why candidates failed.

Pure. Scene k of a suite with seed S has k % 4 + 3 clips and (k // 4) % 4 obstacles (the
counts cycle, so a suite covers them evenly); its attempts a = 0, 1, … are drawn by
`scene_draw` from `default_rng([S, k, a])` until one passes every check, for both hoses
(`scene_draw.HOSES`: the same board with each). The checks, in order; the first that
fails names the candidate's rejection reason:

1. no two clips overlap (`scene_checks.clips_overlap`);
2. clips 1 … N − 1 lie inside the workspace box (quick, before any shape is solved);
3. no obstacle overlaps a clip or another obstacle;
4. for each hose: S_F can be estimated at every stage of the route; no solid runs into
   the hose at any stage, nor the hose onto the board (at the cell's board height); the
   route keeps the TCP in the box (`workspace_check`); every obstacle's surface stands
   within `Ranges.obstacle_gap_m` of the rest or routed shape (its smallest gap to either).
"""

from __future__ import annotations

import collections
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from services.commands.scene_checks import (
    Problem,
    Reason,
    clips_overlap,
    obstacle_gaps_m,
    obstacles_overlap,
    solid_on_cable,
)
from services.commands.scene_draw import (
    HOSES,
    SOFT,
    Ranges,
    draw_clips,
    draw_obstacles,
    fit_board,
    hose_cable,
    with_hose,
)
from services.commands.scene_shapes import stage_shapes
from services.commands.workspace_check import Box, TcpMoves, workspace_problems
from services.shape_estimator.errors import ShapeRequestError
from shared.scene import BoardPose, Scene, board_to_world

GENERATOR = "cableroute-scenes/1"
"""Name and version of this generator, written into every scene it makes."""


@dataclass(frozen=True)
class Cell:
    """What the generator needs of the cell: the workspace box, the board's height, the
    palm's bottom above the TCP (m), and the routing supervisor's geometry."""

    box: Box
    board_z_m: float
    palm_bottom_m: float
    moves: TcpMoves


@dataclass(frozen=True)
class Candidate:
    """A drawn board: scene k's attempt a, in the board's frame (with the soft hose), and
    its pose in the cell."""

    seed: int
    index: int
    attempt: int
    board: Scene
    pose: BoardPose

    def hosed(self, hose_name: str) -> Scene:
        """The board with the hose of that name (`scene_draw.HOSES`)."""
        hose = next(h for h in HOSES if h.name == hose_name)
        return with_hose(self.board, hose)


@dataclass(frozen=True)
class Generation:
    """The accepted candidates, in scene order, and the rejections by reason."""

    scenes: tuple[Candidate, ...]
    rejected: dict[Reason, int]

    @property
    def attempts(self) -> int:
        """Candidates drawn in all."""
        return len(self.scenes) + sum(self.rejected.values())


def scene_counts(index: int, r: Ranges) -> tuple[int, int]:
    """(clips, obstacles) of scene `index`: each cycles through its range."""
    n_clip = r.clips[1] - r.clips[0] + 1
    n_obs = r.obstacles[1] - r.obstacles[0] + 1
    return r.clips[0] + index % n_clip, r.obstacles[0] + (index // n_clip) % n_obs


def draw(seed: int, index: int, attempt: int, r: Ranges, cell: Cell) -> Candidate:
    """Attempt `attempt` at scene `index` of the suite with seed `seed` (not checked)."""
    n_clips, n_obstacles = scene_counts(index, r)
    rng = np.random.default_rng([seed, index, attempt])
    clips = draw_clips(rng, n_clips, r)
    obstacles = draw_obstacles(rng, n_obstacles, clips, r, cell.palm_bottom_m)
    board = Scene.model_construct(
        name=f"gen-{seed}-{index:03d}",
        cable=hose_cable(SOFT, clips, r),
        clips=clips,
        obstacles=obstacles,
    )
    pose = fit_board(clips, cell.box, cell.board_z_m)
    return Candidate(seed=seed, index=index, attempt=attempt, board=board, pose=pose)


def check(candidate: Candidate, r: Ranges, cell: Cell) -> Problem | None:
    """The first check `candidate` fails (None: feasible for every hose)."""
    board = candidate.board
    problem = clips_overlap(board)
    if problem is not None:
        return problem
    world = board_to_world(board.model_copy(update={"obstacles": ()}), candidate.pose)
    for i, clip in enumerate(world.clips[:-1]):
        why = cell.box.outside(np.array(clip.position_m))
        if why is not None:
            return Problem(Reason.OUTSIDE_WORKSPACE, f"clip {i + 1} at {why}")
    problem = obstacles_overlap(board.clips, board.obstacles)
    if problem is not None:
        return problem
    for hose in HOSES:
        problem = _check_hose(board_to_world(with_hose(board, hose), candidate.pose), r, cell)
        if problem is not None:
            return Problem(problem.reason, f"{hose.name}: {problem.detail}")
    return None


def _check_hose(scene: Scene, r: Ranges, cell: Cell) -> Problem | None:
    try:
        stages = stage_shapes(scene)
    except ShapeRequestError as exc:
        return Problem(Reason.NO_SHAPE, str(exc))
    n = len(stages)
    names = ["rest shape", *(f"shape with clips 1 to {j + 1} holding" for j in range(1, n))]
    names[-1] = "routed shape"
    problem = solid_on_cable(scene, stages, names, cell.board_z_m)
    if problem is not None:
        return problem
    outside = workspace_problems(scene, stages, cell.box, cell.moves)
    if outside:
        return Problem(Reason.OUTSIDE_WORKSPACE, outside[0])
    gaps = obstacle_gaps_m(scene, (stages[0], stages[-1]))
    lo, hi = r.obstacle_gap_m
    for k, gap in enumerate(gaps):
        if gap < lo:
            return Problem(
                Reason.OBSTACLE_TOO_CLOSE, f"obstacle {k + 1} stands {gap:.4f} m from the hose"
            )
        if gap > hi:
            return Problem(
                Reason.OBSTACLE_TOO_FAR, f"obstacle {k + 1} stands {gap:.4f} m from the hose"
            )
    return None


def generate(
    seed: int,
    count: int,
    r: Ranges,
    cell: Cell,
    *,
    max_attempts: int = 2000,
    on_candidate: Callable[[Candidate, Problem | None], None] | None = None,
) -> Generation:
    """`count` feasible scenes of the suite with seed `seed`; ValueError when scene k has
    no feasible attempt among `max_attempts` (the design space does not fit the cell)."""
    if seed < 0 or count < 1:
        raise ValueError(f"seed must be >= 0 and count >= 1, got {seed} and {count}")
    rejected: collections.Counter[Reason] = collections.Counter()
    scenes = []
    for index in range(count):
        for attempt in range(max_attempts):
            candidate = draw(seed, index, attempt, r, cell)
            problem = check(candidate, r, cell)
            if on_candidate is not None:
                on_candidate(candidate, problem)
            if problem is None:
                scenes.append(candidate)
                break
            rejected[problem.reason] += 1
        else:
            raise ValueError(
                f"scene {index}: no feasible board in {max_attempts} attempts "
                f"({scene_counts(index, r)[0]} clips, {scene_counts(index, r)[1]} obstacles)"
            )
    return Generation(scenes=tuple(scenes), rejected=dict(rejected))
