"""The fast solver against the paper's explicit-Euler baseline, and warm starts."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from scipy.linalg import cholesky_banded

from services.shape_estimator.estimate import TcpHold, _holds, estimate_shape
from services.shape_estimator.holds import layout_nodes
from services.shape_estimator.model import CableModel
from services.shape_estimator.newton_reference import BandAssembler
from shared.params import ShapeParams
from shared.scene import Scene

from .scenes import default_scene, raised_tcp, three_clips_offset

SCENES: dict[str, tuple[Callable[[], Scene], list[int], TcpHold | None]] = {
    "two clips": (default_scene, [0, 3], None),
    "three clips, middle offset sideways": (three_clips_offset, [0, 1, 2], None),
    "gripper raised mid-way": (default_scene, [0, 3], raised_tcp()),
    "four clips fully routed": (default_scene, [0, 1, 2, 3], None),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SCENES))
def test_fast_solver_matches_explicit_euler(name: str) -> None:
    make, clipped, tcp = SCENES[name]
    scene = make()
    params = ShapeParams(n_links=19)
    fast = estimate_shape(scene, clipped, tcp, params, solver="fast")
    euler = estimate_shape(scene, clipped, tcp, params, solver="euler")
    assert fast.converged
    assert euler.converged
    assert fast.held_nodes == euler.held_nodes
    gap = np.max(np.linalg.norm(fast.nodes_m - euler.nodes_m, axis=1))
    assert gap < 0.5e-3, f"{name}: {gap * 1e3:.3f} mm"
    # and the whole curve S_F, not only the nodes
    s = np.linspace(0.0, min(fast.curve.length_m, euler.curve.length_m), 200)
    assert np.max(np.linalg.norm(fast.curve.point(s) - euler.curve.point(s), axis=1)) < 0.5e-3
    assert fast.iterations < euler.iterations / 100


def test_scenes_are_not_trivial() -> None:
    # the agreement above means something only if the shapes really bend and sag
    for name, (make, clipped, tcp) in SCENES.items():
        estimate = estimate_shape(make(), clipped, tcp, ShapeParams(n_links=19))
        assert estimate.max_bending_strain > 1e-3, name
        assert np.ptp(estimate.nodes_m[:, 2]) > 5e-3, name


def test_raised_gripper_lifts_the_cable() -> None:
    scene = default_scene()
    estimate = estimate_shape(scene, [0, 3], raised_tcp(), ShapeParams(n_links=19))
    tcp = raised_tcp().position_m
    closest = estimate.curve.point(estimate.curve.closest_arc(tcp))
    assert np.linalg.norm(closest - tcp) < 5e-4  # S_F passes (nearly) through the TCP
    assert estimate.gripper_reaction is not None
    assert estimate.gripper_reaction.force_n[2] > 0  # the gripper holds the cable up


def test_warm_start_gives_the_same_shape_in_fewer_iterations() -> None:
    scene = default_scene()
    params = ShapeParams(n_links=50)
    before = estimate_shape(scene, [0, 3], raised_tcp(), params)
    # the gripper slid 1 cm along the cable and rose 2 mm: the next request of the loop
    moved = TcpHold(
        position_m=np.array([0.61, 0.0, 0.187]),
        orientation_wxyz=np.array([1.0, 0.0, 0.0, 0.0]),
        arc_from_last_clip_m=0.325,
    )
    cold = estimate_shape(scene, [0, 3], moved, params)
    warm = estimate_shape(scene, [0, 3], moved, params, warm_start_m=before.nodes_m)
    np.testing.assert_allclose(warm.nodes_m, cold.nodes_m, atol=1e-7)
    assert warm.iterations < cold.iterations
    same = estimate_shape(
        scene,
        [0, 3],
        moved,
        params,
        warm_start_m=cold.nodes_m,
        warm_start_arcs_m=cold.node_arcs_m,
    )
    np.testing.assert_allclose(same.nodes_m, cold.nodes_m, atol=1e-7)
    assert same.iterations == 1


def test_warm_start_from_another_resolution() -> None:
    scene = default_scene()
    coarse = estimate_shape(scene, [0, 1, 2, 3], None, ShapeParams(n_links=19))
    fine = ShapeParams(n_links=80)
    cold = estimate_shape(scene, [0, 1, 2, 3], None, fine)
    warm = estimate_shape(scene, [0, 1, 2, 3], None, fine, warm_start_m=coarse.nodes_m)
    np.testing.assert_allclose(warm.nodes_m, cold.nodes_m, atol=1e-6)


def test_estimates_are_deterministic() -> None:
    scene = default_scene()
    a = estimate_shape(scene, [0, 1, 2, 3], None, ShapeParams(n_links=19))
    b = estimate_shape(scene, [0, 1, 2, 3], None, ShapeParams(n_links=19))
    np.testing.assert_array_equal(a.nodes_m, b.nodes_m)
    assert a.iterations == b.iterations


def test_a_saddle_is_not_taken_for_the_rest_shape() -> None:
    # raised only 5 cm, the cable has excess length in the vertical plane: the planar bow is
    # a stationary point that Newton reaches by symmetry, but it can fall sideways
    scene = default_scene()
    params = ShapeParams(n_links=19)
    estimate = estimate_shape(scene, [0, 3], raised_tcp(0.315, 0.05), params)
    assert np.max(np.abs(estimate.nodes_m[:, 1])) > 0.01
    holds = _holds(scene, [0, 3], raised_tcp(0.315, 0.05))
    layout = layout_nodes(holds, scene.cable.length_m, 19)
    model = CableModel.from_node_arcs(scene.cable, layout.node_arcs_m, layout.held_links_mask())
    held = layout.held_mask()
    _, h_e, h_ab = model.hessian_blocks(estimate.nodes_m)
    band = BandAssembler(19, held).assemble(h_e, h_ab)
    cholesky_banded(band)  # raises unless H is positive definite: a minimum
    planar = estimate.nodes_m.copy()
    planar[:, 1] = 0.0
    assert model.energy(estimate.nodes_m) < model.energy(planar)
