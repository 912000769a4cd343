"""Scene → MJCF: the hose's layout, masses, stiffness and initial shape."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from services.sim_cell.mjcf.cell import scene_model
from services.sim_cell.mjcf.layout import held_vertices
from services.sim_cell.mjcf.shape import span_curve
from shared.gripper import GripperGeometry
from shared.scene import load_scene

from .cells import capture_scene


def test_default_scene_compiles() -> None:
    scene = load_scene("deploy/scenarios/default.yaml")
    cell = scene_model(scene, GripperGeometry(), n_edges=80)
    model = mujoco.MjModel.from_xml_string(cell.xml)
    assert model.nflexedge == 80
    assert model.nu == 14  # 6 palm servos, 2 fingers, 6 feed-forwards


def test_the_paper_hose_has_its_mass_and_bending_stiffness() -> None:
    scene = capture_scene()
    cell = scene_model(scene, GripperGeometry(), n_edges=80)
    model = mujoco.MjModel.from_xml_string(cell.xml)
    layout = cell.layout
    assert layout.vertex_mass_kg.sum() == pytest.approx(scene.cable.mass_kg, rel=1e-12)
    # young · π r⁴ / 4 = E·I of the 8/6 mm tube (≈ 6.84e8 Pa for the paper's hose).
    ei = layout.young_pa * math.pi * layout.radius_m**4 / 4
    assert ei == pytest.approx(scene.cable.bending_stiffness_n_m2, rel=1e-12)
    assert layout.young_pa == pytest.approx(6.84e8, rel=1e-3)
    assert model.opt.timestep == 0.001
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE
    assert model.opt.solver == mujoco.mjtSolver.mjSOL_NEWTON
    assert model.nflexedge == 80
    # Free vertices carry their Voronoi masses; the held ones sit on the clamp bodies.
    free = [v for v in range(81) if v not in layout.pinned]
    masses = [model.body_mass[model.body(f"hv{v}").id] for v in free]
    assert masses == pytest.approx(layout.vertex_mass_kg[free].tolist(), rel=1e-8)


def test_initial_shape_has_the_scene_arcs_and_passes_through_the_end_clips() -> None:
    scene = capture_scene()
    cell = scene_model(scene, None, n_edges=80)
    edges = np.linalg.norm(np.diff(cell.initial_m, axis=0), axis=1)
    assert edges == pytest.approx(np.full(80, scene.cable.length_m / 80), rel=0.005)
    for clamp in cell.layout.clamps:
        for v in clamp.vertices:
            expected = np.asarray(clamp.position_m) + (cell.layout.arcs_m[v] - clamp.arc_m) * (
                clamp.axis
            )
            assert cell.initial_m[v] == pytest.approx(expected, abs=1e-9)
    # The middle clip can capture through its own, unpinned vertices.
    (site,) = cell.capture_sites
    assert site.clip_index == 1
    assert not set(site.vertices) & cell.layout.pinned


def test_span_curve_matches_the_arc_and_the_end_tangents() -> None:
    p0, p1 = np.array([0.0, 0.0, 0.1]), np.array([0.3, 0.05, 0.1])
    u0 = np.array([1.0, 0.0, 0.0])
    u1 = np.array([math.cos(0.3), math.sin(0.3), 0.0])
    curve = span_curve(p0, u0, p1, u1, 0.33, 1.0)
    assert float(np.sum(np.linalg.norm(np.diff(curve, axis=0), axis=1))) == pytest.approx(
        0.33, abs=1e-6
    )
    start = (curve[1] - curve[0]) / np.linalg.norm(curve[1] - curve[0])
    end = (curve[-1] - curve[-2]) / np.linalg.norm(curve[-1] - curve[-2])
    assert start == pytest.approx(u0, abs=0.02)
    assert end == pytest.approx(u1, abs=0.02)
    with pytest.raises(ValueError, match="cannot span"):
        span_curve(p0, u0, p1, u1, 0.2, 1.0)


def test_a_clip_holds_the_edge_containing_its_arc() -> None:
    arcs = np.linspace(0.0, 0.73, 81)
    assert held_vertices(arcs, 0.005, 0.01) == (0, 1)
    held = held_vertices(arcs, 0.3, 0.01)
    assert arcs[held[0]] <= 0.3 <= arcs[held[-1]]
    assert len(held_vertices(arcs, 0.3, 0.03)) == 3  # 0.292, 0.301, 0.310 m
