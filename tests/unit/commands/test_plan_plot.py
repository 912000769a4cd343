"""The plan picture: every solid in view in both panels, the cable drawn, the surface drawn
on every point of a grid fine enough for its rings, the legend outside and in words."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from services.commands.plan_plot import (
    CABLE_S_F,
    CABLE_SENSED,
    RING_CELLS,
    plot_plan,
    plot_plan_figure,
    surface_points,
)
from services.field_planner import PlanResult, obstructions_of, plan_step
from services.field_planner.repulsive import DOME
from shared.gripper import GripperGeometry
from shared.scene import Scene, parse_scene

from .picture_checks import assert_legends_in_words, assert_legends_outside, assert_units, gids

TCP = np.array([0.0, 0.0, 0.1])
DOWN = np.array([1.0, 0.0, 0.0, 0.0])


def _scene() -> Scene:
    """Configuration III (a clip behind the TCP, two obstacles side by side ahead), the last
    clip 25 cm away and a low post nothing of which is above the TCP (rule C)."""
    clip = {"heading_rad": 0.0, "radius_m": 0.015}
    return parse_scene(
        {
            "name": "config3",
            "cable": {
                "length_m": 0.5,
                "mass_kg": 0.012,
                "outer_diameter_m": 0.008,
                "inner_diameter_m": 0.006,
                "youngs_modulus_pa": 1e9,
            },
            "clips": [
                {**clip, "position_m": [-0.06, 0.0, 0.10], "arc_to_next_m": 0.32},
                {**clip, "position_m": [0.25, 0.0, 0.10]},
            ],
            "obstacles": [
                {"top_m": [0.05, 0.047, 0.12], "radius_m": 0.01},
                {"top_m": [0.05, -0.047, 0.12], "radius_m": 0.01},
                {"top_m": [0.15, 0.08, 0.04], "radius_m": 0.01},
            ],
        }
    )


def _plan(scene: Scene) -> PlanResult:
    params = scene.planner.field.model_copy(update={"gamma_min_m": 0.0875})  # reshaped
    return plan_step(TCP, DOWN, 0.1, None, obstructions_of(scene), params, GripperGeometry())


@pytest.fixture
def drawn() -> Iterator[tuple[PlanResult, Figure]]:
    result = _plan(_scene())
    fig = plot_plan_figure(result, "config3")
    yield result, fig
    plt.close(fig)


def _panels(fig: Figure) -> tuple[Axes, Axes]:
    """(the 3-D surface, the contour view): the figure's first two axes."""
    return fig.axes[0], fig.axes[1]


def test_every_solid_is_drawn_and_in_view(drawn: tuple[PlanResult, Figure]) -> None:
    result, fig = drawn
    surface, contour = _panels(fig)
    wanted = {f"solid {i + 1}" for i in range(5)}
    assert not result.field.active[4]  # the low post: no bump, still drawn
    assert wanted <= gids(contour)
    assert wanted <= gids(surface)
    (x0, x1), (y0, y1) = contour.get_xlim(), contour.get_ylim()
    for patch in contour.patches:
        if isinstance(patch, Circle) and patch.get_gid() in wanted:
            (cx, cy), r = patch.center, patch.radius
            assert x0 <= cx - r < cx + r <= x1, patch.get_gid()
            assert y0 <= cy - r < cy + r <= y1, patch.get_gid()


def test_the_cable_is_drawn() -> None:
    result = _plan(_scene())
    cable = np.column_stack([np.linspace(-0.06, 0.25, 50), np.zeros(50), np.full(50, 0.1)])
    for given, label, xy in (
        (cable, CABLE_S_F, cable[:, :2]),
        (None, CABLE_SENSED, np.vstack([TCP[:2], result.local_point_m[:2]])),
    ):
        fig = plot_plan_figure(result, cable_m=given)
        try:
            _, contour = _panels(fig)
            line = next(ln for ln in contour.lines if ln.get_label() == label)
            np.testing.assert_allclose(np.column_stack(line.get_data()), xy)
        finally:
            plt.close(fig)


def test_the_surface_is_smooth(drawn: tuple[PlanResult, Figure]) -> None:
    result, fig = drawn
    surface, contour = _panels(fig)
    (poly,) = [c for c in surface.collections if isinstance(c, Poly3DCollection)]
    (x0, x1), (y0, y1) = contour.get_xlim(), contour.get_ylim()
    n = surface_points(result, x1 - x0)
    faces = np.asarray(poly.get_array(), dtype=np.float64)
    assert faces.shape == ((n - 1) ** 2,)  # every grid point drawn: nothing subsampled
    assert np.all(np.isfinite(faces))  # and no holes
    cell_m = (x1 - x0) / (n - 1)
    bumps = result.field.bumps
    ring_m = (bumps.falloffs_m - bumps.cores_m) / bumps.ring_stretch
    assert cell_m * RING_CELLS <= ring_m.min()
    # Neighbouring faces differ by at most one cell times P's steepest slope: A's, sampled
    # over the view, plus every bump's: the ring's smoothstep 1.5·(1 − κ)·H/ring or the
    # dome's 8κH/(3√3·r_c), whichever is steeper. A spike would stand far above that.
    grid = np.stack(np.meshgrid(np.linspace(x0, x1, n), np.linspace(y0, y1, n)), axis=-1)
    ring_slope = 1.5 * (1 - DOME) * bumps.heights_m / ring_m
    dome_slope = 8 * DOME * bumps.heights_m / (3 * math.sqrt(3) * bumps.cores_m)
    a_slope = float(np.linalg.norm(result.field.attractive.gradient(grid), axis=-1).max())
    bound = cell_m * (a_slope + float(np.maximum(ring_slope, dome_slope).sum()))
    faces = faces.reshape(n - 1, n - 1)
    steps = np.concatenate([np.abs(np.diff(faces, axis=0)).ravel(), np.abs(np.diff(faces)).ravel()])
    assert steps.max() <= bound
    assert steps.max() > 0.1 * bound  # the bound is not loose enough to pass anything


def test_legend_outside_in_words_and_units(drawn: tuple[PlanResult, Figure]) -> None:
    _, fig = drawn
    surface, contour = _panels(fig)
    assert_legends_outside(fig, [surface, contour])
    assert_legends_in_words(fig)
    assert_units(surface, z=True)
    assert_units(contour)
    labels = {t.get_text() for t in fig.legends[0].get_texts()}
    assert {"solid r_h", "fitted TCP path", "the planner's steps"} <= labels


def test_the_picture_is_a_png(tmp_path: Path) -> None:
    out = tmp_path / "plan.png"
    plot_plan(_plan(_scene()), out, title="config3")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not plt.get_fignums()
