"""The paper's baseline: integrate equation (1) with Euler's method until every node is at rest.

m_j ε̈_j = −k^d ε̇_j + F^S_j + F^B_j + F^E_j (equation (1)). As the paper describes, each step
computes the acceleration, then the velocity, then the position from the new velocity
(semi-implicit Euler: a purely explicit position update is unstable for an undamped spring at
any step). Held nodes stay where they are (F^E cancels their forces, paper Section IV).

The step is dt = 0.9 · 2 / √λ with λ the Gershgorin bound of M⁻¹K at the start, inside the
stability limit 2/ω_max; with E = 1e9 Pa it is about 4e-5 s at n = 19 (method.md), so
thousands of steps are needed: that is why this is only the reference. "At rest" means every
free node is slower than `speed_tol_m_s` (1e-5 m/s) and its acceleration |F_j|/m_j is below
`accel_tol_m_s2` (0.01 m/s²; the speed alone is near zero at every turning point of a
single-mode oscillation). An acceleration, not a force, so that the shape error it allows,
about a/ω², does not grow with n as the node masses shrink. Both are checked every
`check_every` steps.
"""

from __future__ import annotations

import numpy as np

from services.shape_estimator.model import (
    BoolArray,
    CableModel,
    SolveResult,
    free_residual_n,
    node_blocks,
)
from shared.arrays import F64Array

ACCEL_TOL_M_S2 = 1e-2
SPEED_TOL_M_S = 1e-5


def stable_step_s(model: CableModel, nodes_m: F64Array, held: BoolArray) -> float:
    """0.9 · 2/√λ, λ ≥ the largest eigenvalue of M⁻¹K over free nodes (Gershgorin rows)."""
    h_s, h_b = node_blocks(*model.hessian_blocks(nodes_m)[1:])
    n = model.n_links
    row = np.zeros((n + 1, 3))  # Σ_j |K_ij| per dof, summed element by element (an upper bound)
    rs = np.abs(h_s).sum(axis=2)
    row[:-1] += rs[:, :3]
    row[1:] += rs[:, 3:]
    rb = np.abs(h_b).sum(axis=2)
    row[:-2] += rb[:, :3]
    row[1:-1] += rb[:, 3:6]
    row[2:] += rb[:, 6:]
    ratio = row / model.masses_kg[:, None]
    lam = float(np.max(ratio[~held])) if np.any(~held) else 1.0
    return 0.9 * 2.0 / float(np.sqrt(lam))


def solve_euler(
    model: CableModel,
    start_m: F64Array,
    held: BoolArray,
    accel_tol_m_s2: float = ACCEL_TOL_M_S2,
    speed_tol_m_s: float = SPEED_TOL_M_S,
    max_steps: int = 5_000_000,
    check_every: int = 20,
    dt_s: float | None = None,
) -> SolveResult:
    """Integrate from rest at `start_m` (n + 1, 3); `iterations` counts time steps."""
    x = np.array(start_m, dtype=np.float64, copy=True)
    dt = stable_step_s(model, x, held) if dt_s is None else dt_s
    v = np.zeros_like(x)
    free = (~held)[:, None]
    mass = model.masses_kg[:, None]
    decay = np.where(free, 1.0 - dt * model.damping_n_s_per_m / mass, 0.0)
    kick = np.where(free, dt / mass, 0.0)
    grad = model.gradient(x)
    inv_mass = np.where(held, 0.0, 1.0 / model.masses_kg)
    for step in range(1, max_steps + 1):
        v = decay * v - kick * grad  # v ← v + dt (F − k^d v) / m, F = −∇U
        x = x + dt * v
        grad = model.gradient(x)
        if step % check_every == 0:
            speed = float(np.sqrt(np.max(np.einsum("ij,ij->i", v, v))))
            if speed < speed_tol_m_s:
                accel = np.sqrt(np.einsum("ij,ij->i", grad, grad)) * inv_mass
                if float(np.max(accel)) < accel_tol_m_s2:
                    return SolveResult(x, step, free_residual_n(grad, held), True, gradient_n=grad)
    return SolveResult(x, max_steps, free_residual_n(grad, held), False, gradient_n=grad)
