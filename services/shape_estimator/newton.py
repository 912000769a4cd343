"""The fast solver: Newton's method on the total energy U over the free nodes.

The rest shape of equation (1) is where the free nodes feel no force, ∇U = 0 with the held
nodes fixed; it is a minimum of U (model.py). Each iteration solves H Δ = −∇U with the exact
Hessian, evaluated with U and ∇U in one pass straight into banded storage (banded.py: a node
couples to its two neighbours on each side, so 3(n + 1) unknowns have 8 super-diagonals) and
factorised by banded Cholesky (LAPACK pbsv) in O(n).
Held degrees of freedom get an identity row, so Δ = 0 there. If H is not positive definite
(far from the rest shape, e.g. links compressed by the initial guess, or near a buckling),
τ·I is added until Cholesky succeeds: τ from 1e-4 of the largest diagonal entry upwards by ×4
the first time, then from a quarter of the last shift upwards by ×2.
(Clamping the compressed links' negative geometric stiffness instead keeps H definite but
converges only linearly on a buckled cable, which is compressed at rest.) A backtracking line search
(Armijo, c = 1e-4) on U keeps every step downhill; when the predicted decrease is below U's
rounding error the full step is taken, and once the largest force is below 1e-2 N with H
definite (the quadratic region) the full step is taken without a line search. An accepted
trial's U, ∇U and H serve the next iteration. A step moving a
node by more than `max_step_m` is scaled down first.

A stationary point where H is indefinite is a saddle, not a rest shape (a cable bowed in a
vertical plane that could fall sideways: by symmetry Newton never leaves the plane). When the
residual is below 1e3·tol and Cholesky fails, the lowest mode of H is found by inverse
iteration and, if its eigenvalue is negative, the iterate jumps along it to the lowest U of a
scan from 0.5 to 64 mm (at most 5 times).

Convergence test: the Newton step moves no node by more than `step_tol_m` (default 1e-6 m)
and, after it, the largest free-node force |∇U_j| is below `force_tol_n` (default 1e-5 N),
with H positive definite at the step (a minimum; after 5 saddle escapes, the force test alone).
The force is evaluated after the last step, so the reported residual is that of the result.
`warm start`: pass the previous rest shape as the starting nodes. newton_reference.py is the
same algorithm on the model's element Hessians, the oracle this solver is tested against.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import LinAlgError, cho_solve_banded, cholesky_banded
from scipy.linalg.lapack import dpbsv

from services.shape_estimator.banded import BANDS, BandedEnergy, Evaluation
from services.shape_estimator.model import BoolArray, CableModel, SolveResult
from shared.arrays import F64Array

FORCE_TOL_N = 1e-5
STEP_TOL_M = 1e-6
_SADDLE_RESIDUAL = 1e3  # near a stationary point (|F| < 1e3 tol) with H indefinite: a saddle
_MAX_ESCAPES = 5
_QUADRATIC_RESIDUAL_N = 1e-2  # below it, with H definite, Newton's full step needs no search
_ESCAPE_SCAN_M = 5e-4 * 2.0 ** np.arange(8)  # 0.5 mm … 64 mm along the unstable mode


def solve_newton(
    model: CableModel,
    start_m: F64Array,
    held: BoolArray,
    force_tol_n: float = FORCE_TOL_N,
    step_tol_m: float = STEP_TOL_M,
    max_iterations: int = 200,
    max_step_m: float = 0.05,
) -> SolveResult:
    """Rest shape from `start_m` (n + 1, 3) with the `held` (n + 1,) nodes where they are."""
    x = np.array(start_m, dtype=np.float64, copy=True)
    kernel = BandedEnergy(model, held)
    state = kernel.evaluate(x)
    rounding = 1e-12 * model.energy_scale(x, state.energy_j)
    shift = 0.0
    escapes = _MAX_ESCAPES
    residual = math.inf
    for iteration in range(1, max_iterations + 1):
        grad = state.gradient_n
        grad[held] = 0.0
        residual = _largest_norm(grad)
        rhs = -grad.ravel()
        exact = state.band
        delta_flat = _cholesky_solve(exact, rhs)
        exact_ok = delta_flat is not None
        if delta_flat is None and residual < _SADDLE_RESIDUAL * force_tol_n and escapes:
            escape = _escape_saddle(kernel, x, state.energy_j, exact, ~np.repeat(held, 3))
            if escape is not None:  # a saddle (e.g. a planar bow that can fall sideways)
                x = escape
                state = kernel.evaluate(x)
                escapes -= 1
                continue
        if delta_flat is None:  # indefinite: H + τI, τ barely above −λ_min
            shifted = _solve_shifted(exact, rhs, ~np.repeat(held, 3), shift)
            if shifted is None:  # not even a huge shift helps: NaN or a broken model
                return SolveResult(x, iteration, residual, False)
            delta_flat, shift = shifted
        delta = delta_flat.reshape(x.shape)
        step = _largest_norm(delta)
        if step < step_tol_m and (exact_ok or not escapes):
            result = x + delta
            after, angles = kernel.gradient_and_angles(result)
            final = _largest_norm(after * kernel.free)
            if final < force_tol_n:
                return SolveResult(result, iteration, final, True, after, angles)
        if step > max_step_m:
            delta *= max_step_m / step
        if exact_ok and residual < _QUADRATIC_RESIDUAL_N:  # H definite, close: the full step
            x = x + delta
            state = kernel.evaluate(x)
            continue
        slope = float(grad.ravel() @ delta.ravel())  # ∇U·Δ of the (possibly shortened) step
        x, state = _line_search(kernel, x, state.energy_j, slope, delta, rounding)
    return SolveResult(x, max_iterations, residual, False)


def _largest_norm(rows: F64Array) -> float:
    """max_j |rows_j| of an (k, 3) array."""
    return math.sqrt(float(np.maximum.reduce(np.dot(rows * rows, _ONES3))))


_ONES3 = np.ones(3)


def _escape_saddle(
    kernel: BandedEnergy, x: F64Array, energy: float, band: F64Array, free_dof: BoolArray
) -> F64Array | None:
    """If H's lowest mode is negative, jump along it to the lowest U of a scan; else None.

    The mode comes from inverse iteration with a shifted, positive definite H + τI (banded
    Cholesky, factorised once); its eigenvalue from the Rayleigh quotient.
    """
    scale = float(np.max(np.abs(band[BANDS, free_dof])))
    shift = 1e-8 * scale
    factor = None
    for _ in range(40):
        trial = band.copy()
        trial[BANDS, free_dof] += shift
        try:
            factor = cholesky_banded(trial, check_finite=False)
            break
        except LinAlgError:
            shift *= 10.0
    if factor is None:
        return None
    mode = np.where(free_dof, np.cos(np.arange(len(free_dof)) * 0.7), 0.0)
    mode /= np.linalg.norm(mode)
    rayleigh = np.inf
    for _ in range(12):
        solved = cho_solve_banded((factor, False), mode, check_finite=False)
        rayleigh = float(mode @ mode) / float(mode @ solved)  # eigenvalue of H + τI
        mode = np.where(free_dof, solved, 0.0)
        mode /= np.linalg.norm(mode)
    if rayleigh - shift >= 0:
        return None
    step = mode.reshape(x.shape)
    step /= float(np.sqrt(np.max(np.einsum("ij,ij->i", step, step))))
    if step.sum() < 0:  # a fixed sign: the result does not depend on the eigensolver's
        step = -step
    best, best_energy = x, energy
    for alpha in _ESCAPE_SCAN_M:
        trial_x = x + alpha * step
        trial_energy = kernel.energy(trial_x)
        if trial_energy < best_energy:
            best, best_energy = trial_x, trial_energy
    return None if best_energy >= energy else best


def _cholesky_solve(band: F64Array, rhs: F64Array) -> F64Array | None:
    """Δ with H Δ = rhs for H in upper band form, or None if H is not positive definite."""
    _, out, info = dpbsv(band, rhs)  # LAPACK's banded Cholesky solve, as solveh_banded
    if info < 0:
        raise ValueError(f"banded Cholesky: illegal value in argument {-info}")
    if info > 0:
        return None
    solved: F64Array = out
    return solved


def _solve_shifted(
    band: F64Array, rhs: F64Array, free_dof: BoolArray, last_shift: float
) -> tuple[F64Array, float] | None:
    """Solve (H + τI) Δ = rhs for an H that Cholesky refused, τ > 0 the first that works.

    With τ < 2|λ_min| the step along an unstable mode is larger than the distance from the
    saddle, so the iterate leaves it geometrically instead of creeping. None if no shift helps
    (a non-finite Hessian).
    """
    scale = float(np.max(np.abs(band[BANDS, free_dof]))) if np.any(free_dof) else 1.0
    # first time ×4 from 1e-4 of the diagonal scale (a few tries), then ×2 from τ_last / 4
    shift, factor = (0.25 * last_shift, 2.0) if last_shift > 0 else (1e-4 * scale, 4.0)
    for _ in range(120):
        trial = band.copy()
        trial[BANDS, free_dof] += shift
        out = _cholesky_solve(trial, rhs)
        if out is not None:
            return out, shift
        shift *= factor
    return None


def _line_search(
    kernel: BandedEnergy,
    x: F64Array,
    energy: float,
    slope: float,
    delta: F64Array,
    rounding: float,
) -> tuple[F64Array, Evaluation]:
    """Backtracking: the first α = 1, ½, … with U(x + αΔ) ≤ U(x) + 1e-4 α ∇U·Δ; new x, state.

    `slope` is ∇U·Δ.
    """
    alpha = 1.0
    for _ in range(30):
        trial = x + delta if alpha == 1.0 else x + alpha * delta
        state = kernel.evaluate(trial)
        if state.energy_j <= energy + 1e-4 * alpha * slope or -slope <= rounding:
            return trial, state
        alpha *= 0.5
    return trial, state
