"""The reference Newton solver: newton.py's algorithm on the model's element Hessians.

The fast solver (newton.py) as it was before its fused kernel (banded.py): every iteration
takes the element Hessians of `CableModel.hessian_blocks`, scatters them into banded storage
with `BandAssembler`, and solves with scipy's `solveh_banded`; the line search evaluates
`CableModel.energy`. Same steps, tolerances and saddle escape as newton.py, whose docstring
describes them. Kept unchanged as the oracle: the equivalence test holds newton.py to it
(≤ 1e-6 m) and the benchmark times it as today's baseline (docs/estimator-speed.md).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.linalg import LinAlgError, cho_solve_banded, cholesky_banded, solveh_banded

from services.shape_estimator.model import (
    NODES_FROM_AB,
    BoolArray,
    CableModel,
    SolveResult,
    free_residual_n,
)
from shared.arrays import F64Array

_BANDS = 8  # super-diagonals: dofs of nodes j and j + 2 are 3·2 + 2 apart
FORCE_TOL_N = 1e-5
STEP_TOL_M = 1e-6
_SADDLE_RESIDUAL = 1e3  # near a stationary point (|F| < 1e3 tol) with H indefinite: a saddle
_MAX_ESCAPES = 5
_QUADRATIC_RESIDUAL_N = 1e-2  # below it, with H definite, Newton's full step needs no search
_ESCAPE_SCAN_M = 5e-4 * 2.0 ** np.arange(8)  # 0.5 mm … 64 mm along the unstable mode


class BandAssembler:
    """Index tables that scatter element Hessians into upper banded storage (9, 3(n + 1)).

    The element Hessians come over e (3 × 3) and (a, b) (6 × 6); constant maps turn them into
    the upper-triangle entries of their node blocks (6 × 6 and 9 × 9): a gather with signs for
    stretching, one matrix product for bending.
    """

    def __init__(self, n_links: int, held: BoolArray) -> None:
        n_dof = 3 * (n_links + 1)
        self.n_dof = n_dof
        r6, c6 = np.triu_indices(6)
        r9, c9 = np.triu_indices(9)
        self._gather_e = (r6 % 3) * 3 + (c6 % 3)
        self._sign_e = np.where((r6 < 3) == (c6 < 3), 1.0, -1.0)
        d = NODES_FROM_AB  # (6, 9)
        self._map_ab = (d[:, None, r9] * d[None, :, c9]).reshape(36, len(r9))
        base_s = 3 * np.arange(n_links)[:, None]
        base_b = 3 * np.arange(n_links - 1)[:, None]
        rows = np.concatenate(((base_s + r6).ravel(), (base_b + r9).ravel()))
        cols = np.concatenate(((base_s + c6).ravel(), (base_b + c9).ravel()))
        self._index = (_BANDS + rows - cols) * n_dof + cols
        held_dof = np.repeat(held, 3)
        self._keep = ~(held_dof[rows] | held_dof[cols])
        self._held_dof = held_dof
        self._size = (_BANDS + 1) * n_dof

    def assemble(self, h_e: F64Array, h_ab: F64Array) -> F64Array:
        """H in upper band form (ab[8 + i − j, j] = H[i, j]), identity on held dofs."""
        stretch = h_e.reshape(len(h_e), 9)[:, self._gather_e] * self._sign_e
        bend = h_ab.reshape(len(h_ab), 36) @ self._map_ab
        values = np.concatenate((stretch.ravel(), bend.ravel()))
        flat = np.bincount(self._index, weights=values * self._keep, minlength=self._size)
        band: F64Array = flat.astype(np.float64, copy=False).reshape(_BANDS + 1, self.n_dof)
        band[_BANDS, self._held_dof] = 1.0
        return band


@lru_cache(maxsize=32)
def _assembler(n_links: int, held_bytes: bytes) -> BandAssembler:
    """Index tables for one layout; repeated requests (the routing loop) reuse them."""
    return BandAssembler(n_links, np.frombuffer(held_bytes, dtype=np.bool_))


def solve_newton_reference(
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
    assembler = _assembler(model.n_links, held.tobytes())
    free_dof = ~np.repeat(held, 3)
    start_energy = model.energy(x)
    rounding = 1e-12 * model.energy_scale(x, start_energy)
    energy: float | None = start_energy  # None: not evaluated at this x (no line search)
    shift = 0.0
    escapes = _MAX_ESCAPES
    residual = np.inf
    for iteration in range(1, max_iterations + 1):
        grad, h_e, h_ab = model.hessian_blocks(x)
        grad[held] = 0.0
        residual = free_residual_n(grad, held)
        rhs = -grad.ravel()
        exact = assembler.assemble(h_e, h_ab)
        delta_flat = _cholesky_solve(exact, rhs)
        exact_ok = delta_flat is not None
        if delta_flat is None and residual < _SADDLE_RESIDUAL * force_tol_n and escapes:
            energy = model.energy(x) if energy is None else energy
            escape = _escape_saddle(model, x, energy, exact, free_dof)
            if escape is not None:  # a saddle (e.g. a planar bow that can fall sideways)
                x, energy = escape
                escapes -= 1
                continue
        if delta_flat is None:  # indefinite: H + τI, τ barely above −λ_min
            shifted = _solve_shifted(exact, rhs, free_dof, shift)
            if shifted is None:  # not even a huge shift helps: NaN or a broken model
                return SolveResult(x, iteration, residual, False)
            delta_flat, shift = shifted
        delta = delta_flat.reshape(x.shape)
        step = float(np.sqrt(np.max(np.einsum("ij,ij->i", delta, delta))))
        if step < step_tol_m and (exact_ok or not escapes):
            result = x + delta
            after = model.gradient(result)
            after[held] = 0.0
            final = free_residual_n(after, held)
            if final < force_tol_n:
                return SolveResult(result, iteration, final, True)
        if step > max_step_m:
            delta *= max_step_m / step
        if exact_ok and residual < _QUADRATIC_RESIDUAL_N:  # H definite, close: the full step
            x, energy = x + delta, None
            continue
        energy = model.energy(x) if energy is None else energy
        x, energy = _line_search(model, x, energy, grad, delta, rounding)
    return SolveResult(x, max_iterations, residual, False)


def _escape_saddle(
    model: CableModel, x: F64Array, energy: float, band: F64Array, free_dof: BoolArray
) -> tuple[F64Array, float] | None:
    """If H's lowest mode is negative, jump along it to the lowest U of a scan; else None.

    The mode comes from inverse iteration with a shifted, positive definite H + τI (banded
    Cholesky, factorised once); its eigenvalue from the Rayleigh quotient.
    """
    scale = float(np.max(np.abs(band[_BANDS, free_dof])))
    shift = 1e-8 * scale
    factor = None
    for _ in range(40):
        trial = band.copy()
        trial[_BANDS, free_dof] += shift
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
    best = (x, energy)
    for alpha in _ESCAPE_SCAN_M:
        trial_x = x + alpha * step
        trial_energy = model.energy(trial_x)
        if trial_energy < best[1]:
            best = (trial_x, trial_energy)
    return None if best[1] >= energy else best


def _cholesky_solve(band: F64Array, rhs: F64Array) -> F64Array | None:
    try:
        out: F64Array = solveh_banded(band, rhs, check_finite=False)
    except LinAlgError:
        return None
    return out


def _solve_shifted(
    band: F64Array, rhs: F64Array, free_dof: BoolArray, last_shift: float
) -> tuple[F64Array, float] | None:
    """Solve (H + τI) Δ = rhs for an H that Cholesky refused, τ > 0 the first that works.

    With τ < 2|λ_min| the step along an unstable mode is larger than the distance from the
    saddle, so the iterate leaves it geometrically instead of creeping. None if no shift helps
    (a non-finite Hessian).
    """
    scale = float(np.max(np.abs(band[_BANDS, free_dof]))) if np.any(free_dof) else 1.0
    # first time ×4 from 1e-4 of the diagonal scale (a few tries), then ×2 from τ_last / 4
    shift, factor = (0.25 * last_shift, 2.0) if last_shift > 0 else (1e-4 * scale, 4.0)
    for _ in range(120):
        trial = band.copy()
        trial[_BANDS, free_dof] += shift
        out = _cholesky_solve(trial, rhs)
        if out is not None:
            return out, shift
        shift *= factor
    return None


def _line_search(
    model: CableModel,
    x: F64Array,
    energy: float,
    grad: F64Array,
    delta: F64Array,
    rounding: float,
) -> tuple[F64Array, float]:
    """Backtracking: the first α = 1, ½, … with U(x + αΔ) ≤ U(x) + 1e-4 α ∇U·Δ; new x and U."""
    slope = float(np.sum(grad * delta))
    alpha = 1.0
    for _ in range(30):
        trial = x + alpha * delta
        trial_energy = model.energy(trial)
        if trial_energy <= energy + 1e-4 * alpha * slope or -slope <= rounding:
            return trial, trial_energy
        alpha *= 0.5
    return trial, trial_energy
