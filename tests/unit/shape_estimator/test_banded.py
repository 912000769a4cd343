"""The fused kernel (banded.py) against the model's energy, gradient and element Hessians."""

from __future__ import annotations

import numpy as np
import pytest

from services.shape_estimator.banded import BandedEnergy
from services.shape_estimator.model import CableModel
from services.shape_estimator.newton_reference import BandAssembler
from shared.scene import Cable

from .scenes import hose


@pytest.fixture
def cable() -> Cable:
    return Cable.model_validate(hose(0.73))


def reference(model: CableModel, held: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, ...]:
    grad, h_e, h_ab = model.hessian_blocks(x)
    band = BandAssembler(model.n_links, held).assemble(h_e, h_ab)
    return grad, band


def wavy(n_links: int, rng: np.random.Generator, scale_m: float) -> np.ndarray:
    """A bent, sagging chain of links of about l_T / n, perturbed by `scale_m`."""
    s = np.linspace(0.0, 0.73, n_links + 1)
    x = np.column_stack((s, 0.05 * np.sin(8 * s), -0.1 * s * (0.73 - s)))
    return x + scale_m * rng.normal(size=x.shape)


@pytest.mark.parametrize("n_links", [3, 19, 50])
@pytest.mark.parametrize("scale_m", [0.0, 1e-4, 1e-2])
def test_kernel_matches_the_model(
    cable: Cable, rng: np.random.Generator, n_links: int, scale_m: float
) -> None:
    arcs = np.sort(rng.uniform(0.0, 0.73, n_links - 1))
    model = CableModel.from_node_arcs(cable, np.concatenate(([0.0], arcs, [0.73])))
    held = np.zeros(n_links + 1, dtype=bool)
    held[[0, 1, n_links // 2]] = True
    x = wavy(n_links, rng, scale_m)
    grad, band = reference(model, held, x)
    state = BandedEnergy(model, held).evaluate(x)
    scale = np.abs(band).max()
    np.testing.assert_allclose(state.band, band, rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(state.gradient_n, grad, rtol=0, atol=1e-12 * np.abs(grad).max())
    assert state.energy_j == pytest.approx(model.energy(x), rel=1e-14)
    assert BandedEnergy(model, held).energy(x) == pytest.approx(model.energy(x), rel=1e-14)


@pytest.mark.parametrize("kink_rad", [0.0, 1e-9, 1e-4, 0.999e-2, 1.001e-2, 0.5])
def test_kernel_on_both_sides_of_the_series_switch(cable: Cable, kink_rad: float) -> None:
    # a straight cable with one kink: β = 0 exactly at the other inner nodes
    model = CableModel.uniform(cable, 6, gravity_m_s2=0.0)
    l0 = 0.73 / 6
    s = l0 * np.arange(7.0)
    x = np.column_stack((s, np.zeros(7), np.zeros(7)))
    x[4:, 0] = x[3, 0] + (s[4:] - s[3]) * np.cos(kink_rad)
    x[4:, 1] = (s[4:] - s[3]) * np.sin(kink_rad)
    held = np.zeros(7, dtype=bool)
    held[:2] = True
    grad, band = reference(model, held, x)
    state = BandedEnergy(model, held).evaluate(x)
    assert np.all(np.isfinite(state.band))
    np.testing.assert_allclose(state.band, band, rtol=0, atol=1e-13 * np.abs(band).max())
    # stretch forces are rounding here: k_s · l0 · ε ≈ 4e-12 N, summed in another order
    rounding_n = 100 * model.stretch_k_n_per_m[0] * l0 * np.finfo(float).eps
    np.testing.assert_allclose(state.gradient_n, grad, rtol=1e-12, atol=rounding_n)


def test_held_dofs_get_identity_rows(cable: Cable, rng: np.random.Generator) -> None:
    model = CableModel.uniform(cable, 19)
    held = np.zeros(20, dtype=bool)
    held[[0, 1, 9, 10]] = True
    band = BandedEnergy(model, held).evaluate(wavy(19, rng, 1e-3)).band
    dofs = np.flatnonzero(np.repeat(held, 3))
    np.testing.assert_array_equal(band[8, dofs], 1.0)
    for shift in range(1, 9):  # no coupling between a held dof and any other
        rows = dofs[dofs >= shift]
        np.testing.assert_array_equal(band[8 - shift, rows], 0.0)  # H[j - shift, j]
        cols = dofs[dofs + shift < band.shape[1]] + shift
        np.testing.assert_array_equal(band[8 - shift, cols], 0.0)  # H[j, j + shift]


def test_held_mask_shape_is_checked(cable: Cable) -> None:
    with pytest.raises(ValueError, match="held must have shape"):
        BandedEnergy(CableModel.uniform(cable, 19), np.zeros(19, dtype=bool))
