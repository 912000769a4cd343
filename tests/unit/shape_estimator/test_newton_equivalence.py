"""The fast Newton solver against the reference (newton_reference.py) on seeded requests.

Same inputs (model, start, held nodes) for both: cold starts from Algorithm 1 and warm starts
from a neighbouring request, with and without the gripper, at n = 19 and 50. The rest shapes
must agree to 1e-6 m (issue: the same answers as the solver they replace).
"""

from __future__ import annotations

import numpy as np
import pytest

from services.shape_estimator.errors import ShapeRequestError
from services.shape_estimator.estimate import (
    TcpHold,
    _check_spans,
    _holds,
    _warm_start,
    estimate_shape,
)
from services.shape_estimator.holds import layout_nodes
from services.shape_estimator.initial_guess import initial_nodes
from services.shape_estimator.model import CableModel, SolveResult
from services.shape_estimator.newton import solve_newton
from services.shape_estimator.newton_reference import solve_newton_reference
from shared.params import ShapeParams
from shared.scene import Scene, parse_scene

from .scenes import clip, hose

SAME_ANSWER_M = 1e-6
REQUESTS = 16


def scene(rng: np.random.Generator) -> Scene:
    """Four clips 20 cm apart along x, each up to 2 cm off sideways and 1 cm in height."""
    clips = [
        clip(0.3 + 0.2 * i, rng.uniform(-0.02, 0.02), 0.1 + rng.uniform(-0.01, 0.01), 0.21)
        for i in range(3)
    ]
    clips.append(clip(0.9, rng.uniform(-0.02, 0.02), 0.1))
    return parse_scene({"cable": hose(0.73), "clips": clips})


def gripper(sc: Scene, last: int, rng: np.random.Generator, back_m: float = 0.0) -> TcpHold:
    """The TCP between clip `last` and the end clip, raised, yawed a little; `back_m` earlier."""
    arcs = sc.clip_arcs_m()
    remaining = arcs[-1] - arcs[last]
    s_bar = rng.uniform(0.3, 0.6) * remaining
    p_last = np.array(sc.clips[last].position_m)
    p_end = np.array(sc.clips[-1].position_m)
    way = (p_end - p_last) / np.linalg.norm(p_end - p_last)
    lift = np.array([0.0, rng.uniform(-0.01, 0.01), rng.uniform(0.0, 0.03)])
    position = p_last + s_bar * 0.97 * way + lift - back_m * way
    yaw = float(np.arctan2(way[1], way[0]) + rng.uniform(-0.1, 0.1))
    quat = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    return TcpHold(position, quat, s_bar - back_m)


def solve_both(
    sc: Scene, clipped: list[int], tcp: TcpHold | None, n_links: int, warm: TcpHold | None
) -> tuple[SolveResult, SolveResult]:
    """Both solvers from the same start: Algorithm 1, or warm from the `warm` request's shape."""
    params = ShapeParams(n_links=n_links)
    holds = _holds(sc, clipped, tcp)
    layout = layout_nodes(holds, sc.cable.length_m, n_links)
    _check_spans(holds, layout)
    model = CableModel.from_node_arcs(sc.cable, layout.node_arcs_m, layout.held_links_mask())
    if warm is None:
        start = initial_nodes(holds, layout, sc.cable.length_m, params.spline_points)
    else:
        before = estimate_shape(sc, clipped, warm, params)
        start = _warm_start(before.nodes_m, before.node_arcs_m, layout, sc.cable.length_m)
    held = layout.held_mask()
    return solve_newton(model, start, held), solve_newton_reference(model, start, held)


@pytest.mark.slow
def test_fast_newton_gives_the_reference_answers() -> None:
    rng = np.random.default_rng(22)
    gaps: list[float] = []
    while len(gaps) < REQUESTS:
        sc = scene(rng)
        clipped = [0, *sorted(int(c) for c in rng.choice([1, 2], rng.integers(0, 3), False)), 3]
        n_links = int(rng.choice([19, 50]))
        tcp = warm = None
        if rng.random() < 0.6:
            last = max(c for c in clipped if c < 3)
            state = rng.bit_generator.state
            tcp = gripper(sc, last, rng)
            if rng.random() < 0.5:  # the same draw 1 cm back along the way: the loop's request
                rng.bit_generator.state = state
                warm = gripper(sc, last, rng, back_m=0.01)
        try:
            fast, ref = solve_both(sc, clipped, tcp, n_links, warm)
        except ShapeRequestError:  # a drawn TCP the cable cannot reach
            continue
        assert fast.converged == ref.converged
        assert abs(fast.iterations - ref.iterations) <= 1
        gaps.append(float(np.max(np.linalg.norm(fast.nodes_m - ref.nodes_m, axis=1))))
    assert max(gaps) <= SAME_ANSWER_M, f"largest gap {max(gaps):.3g} m"


def test_fast_newton_matches_the_reference_on_the_raised_gripper() -> None:
    sc = scene(np.random.default_rng(0))
    tcp = TcpHold(np.array([0.6, 0.0, 0.185]), np.array([1.0, 0.0, 0.0, 0.0]), 0.315)
    back = TcpHold(np.array([0.59, 0.0, 0.183]), np.array([1.0, 0.0, 0.0, 0.0]), 0.305)
    fast, ref = solve_both(sc, [0, 3], tcp, 19, back)
    assert fast.converged
    assert ref.converged
    assert fast.iterations == ref.iterations
    assert np.max(np.linalg.norm(fast.nodes_m - ref.nodes_m, axis=1)) <= SAME_ANSWER_M
    assert fast.gradient_n is not None  # the reactions reuse it: it is ∇U at the result
    model = CableModel.from_node_arcs(sc.cable, *_arcs(sc, tcp))
    expected = model.gradient(fast.nodes_m)
    # the free nodes' forces are rounding at rest: agree to that of the largest entry
    rounding_n = 1e-12 * np.abs(expected).max()
    np.testing.assert_allclose(fast.gradient_n, expected, rtol=1e-12, atol=rounding_n)
    assert fast.bend_angles_rad is not None  # the peak strain reuses them
    np.testing.assert_allclose(fast.bend_angles_rad, model.bend_angles(fast.nodes_m), rtol=1e-12)


def _arcs(sc: Scene, tcp: TcpHold) -> tuple[np.ndarray, np.ndarray]:
    layout = layout_nodes(_holds(sc, [0, 3], tcp), sc.cable.length_m, 19)
    return layout.node_arcs_m, layout.held_links_mask()
