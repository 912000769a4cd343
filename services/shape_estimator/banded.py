"""U, ∇U and the banded Hessian of the mass-spring cable (model.py) in one pass of few calls.

The energy and exact Hessian of `CableModel.energy` and `hessian_blocks` (same formulas, same
series near β = 0), written for the Newton loop at small n, where the cost is the number of
numpy calls, not the arithmetic (docs/estimator-speed.md). Per link pair x = (a, b) =
(e_{j−1}, e_j) ∈ R⁶, with C = a · b, m = a × b, q = |m|², R = |a||b| and bending energy ½kβ²:

    ∇ = 2φ_q · ½∇q + φ_C ∇C,    H = Uᵀ Φ U + 2φ_q · ½∇²q + φ_C ∇²C,    U = (½∇q, ∇C) (2 × 6),
    Φ = [[4φ_qq, 2φ_qC], [2φ_qC, φ_CC]]

C, m and ½∇²q are bilinear in x, so each is x ⊗ x times a constant matrix (½∇²q mapped
straight to the upper triangle of the 9 × 9 node block); ∇²C is constant. Stretching:
H_e = k_s (l/L³) e eᵀ + k_s (1 − l/L) I. Band entries (upper storage, (9, 3(n + 1))) and node
forces are summed by one `bincount` over index tables cached per layout; entries that touch
a held dof go to a discarded bin, and held dofs get an identity row.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from services.shape_estimator.model import NODES_FROM_AB, BoolArray, CableModel
from shared.arrays import F64Array

BANDS = 8  # super-diagonals: dofs of nodes j and j + 2 are 3·2 + 2 apart
_SERIES_BELOW_RAD = 1e-2  # as model.py
_R6, _C6 = np.triu_indices(6)
_R9, _C9 = np.triu_indices(9)
_SWAP = np.array([3, 4, 5, 0, 1, 2])  # (a, b) → (b, a) = ∇C
IntArray = npt.NDArray[np.intp]


class Evaluation:
    """U (J), ∇U (n + 1, 3) in N with held nodes included, H in upper band form (9, 3(n + 1))."""

    __slots__ = ("band", "energy_j", "gradient_n")

    def __init__(self, energy_j: float, gradient_n: F64Array, band: F64Array) -> None:
        self.energy_j = energy_j
        self.gradient_n = gradient_n
        self.band = band


def _polarise(form: Callable[[F64Array], F64Array]) -> F64Array:
    """T (36, k) with form(x) = vec(x xᵀ) T, for a form quadratic in x ∈ R⁶ (exact: ±1, ±½)."""
    basis = np.eye(6)
    rows = [
        0.5 * (form(basis[i] + basis[j]) - form(basis[i]) - form(basis[j])).ravel()
        for i in range(6)
        for j in range(6)
    ]
    return np.array(rows)


def _dot_and_cross(x: F64Array) -> F64Array:
    """(C, m) = (a · b, a × b), (4,), for one x = (a, b)."""
    return np.concatenate(([x[:3] @ x[3:]], np.cross(x[:3], x[3:])))


def _half_q_hessian(x: F64Array) -> F64Array:
    """½∇²q over (a, b), (6, 6), for one x = (a, b): JᵀJ + [[0, −[m]×], [[m]×, 0]] (model.py)."""
    a, b = x[:3], x[3:]
    m = np.cross(a, b)
    skew = np.array([[0.0, -m[2], m[1]], [m[2], 0.0, -m[0]], [-m[1], m[0], 0.0]])
    eye = np.eye(3)
    ab = np.outer(a, b) - float(a @ b) * eye - skew
    return np.block([[(b @ b) * eye - np.outer(b, b), ab], [ab.T, (a @ a) * eye - np.outer(a, a)]])


_AB_TO_NODES = (NODES_FROM_AB[:, None, _R9] * NODES_FROM_AB[None, :, _C9]).reshape(36, len(_R9))
_DOT_CROSS = _polarise(_dot_and_cross)  # (36, 4)
_SWAP_EYE = np.block([[np.zeros((3, 3)), np.eye(3)], [np.eye(3), np.zeros((3, 3))]])  # ∇²C
# bend features (rank part (36), 2φ_q x ⊗ x (36), φ_C (1)) → upper triangle of the node block
_BEND_MAP = np.vstack(
    (
        _AB_TO_NODES,
        _polarise(_half_q_hessian) @ _AB_TO_NODES,
        _SWAP_EYE.reshape(1, 36) @ _AB_TO_NODES,
    )
)
# stretch features ((l/L³) e ⊗ e (9), 1 − l/L (1), both × k_s) → its 6 × 6 block, signed
_STRETCH_MAP = np.zeros((10, len(_R6)))
_STRETCH_MAP[(_R6 % 3) * 3 + (_C6 % 3), np.arange(len(_R6))] = np.where(
    (_R6 < 3) == (_C6 < 3), 1.0, -1.0
)
_STRETCH_MAP[9] = _STRETCH_MAP[:9][[0, 4, 8]].sum(axis=0)  # the isotropic part, I
# series near β = 0 in powers (1, β², β⁴, β⁶): 1/u = sin β/β, and v's numerator, denominator
_SERIES = np.array(
    [
        [1.0, -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0],
        [1.0 / 3.0, -1.0 / 30.0, 1.0 / 840.0, 0.0],
        [1.0, -1.0 / 3.0, 2.0 / 45.0, 0.0],
    ]
)


class _Tables:
    """Index tables of one layout (n links, held nodes): gathers, and one scatter target.

    The scatter target is [band (9·3(n + 1)) | ∇U (3(n + 1)) | discarded bin].
    """

    def __init__(self, n_links: int, held: BoolArray) -> None:
        n_dof = 3 * (n_links + 1)
        self.n_dof = n_dof
        self.size = (BANDS + 1) * n_dof
        self.total = self.size + n_dof + 1
        pairs = np.arange(n_links - 1)[:, None]
        self.pair_index: IntArray = 3 * pairs + np.arange(6)  # (a, b) in the flat links
        self.ones = np.ones(n_links - 1)
        self.length_index: IntArray = pairs + np.repeat([1, 0], 3)  # |b|² × 3, |a|² × 3
        base_s = 3 * np.arange(n_links)[:, None]
        base_b = 3 * pairs
        rows = np.concatenate(((base_s + _R6).ravel(), (base_b + _R9).ravel()))
        cols = np.concatenate(((base_s + _C6).ravel(), (base_b + _C9).ravel()))
        held_dof = np.repeat(held, 3)
        band = (BANDS + rows - cols) * n_dof + cols
        band[held_dof[rows] | held_dof[cols]] = self.total - 1
        diagonal = BANDS * n_dof + np.flatnonzero(held_dof)
        self.held_ones = np.ones(len(diagonal))
        link = (base_s + np.arange(3)).ravel()  # −g_e on node j, +g_e on node j + 1
        pair = (base_b + np.arange(9)).ravel()  # a pair's 9 node forces
        weight = 3 * np.arange(n_links + 1) + 2  # gravity on every z
        grad = self.size + np.concatenate((link, link + 3, pair, weight))
        self.index: IntArray = np.concatenate((band, diagonal, grad))


@lru_cache(maxsize=32)
def _tables(n_links: int, held_bytes: bytes) -> _Tables:
    """Tables for one layout; repeated requests (the routing loop) reuse them."""
    return _Tables(n_links, np.frombuffer(held_bytes, dtype=np.bool_))


class BandedEnergy:
    """U, ∇U and H of one model with the `held` (n + 1,) nodes fixed; nodes (n + 1, 3) in m."""

    def __init__(self, model: CableModel, held: BoolArray) -> None:
        if held.shape != (model.n_links + 1,):
            raise ValueError(f"held must have shape ({model.n_links + 1},), got {held.shape}")
        self._rest = model.rest_lengths_m
        self._k_s = model.stretch_k_n_per_m
        self._k_b = model.bend_k_n_m
        self._weights = model.masses_kg * model.gravity_m_s2
        self._tables = _tables(model.n_links, np.ascontiguousarray(held, dtype=np.bool_).tobytes())

    def energy(self, nodes_m: F64Array) -> float:
        """U(ε) in J."""
        e = nodes_m[1:] - nodes_m[:-1]
        stretch = np.sqrt(np.einsum("ij,ij->i", e, e)) - self._rest
        x = e.ravel()[self._tables.pair_index]
        dot_cross = (x[:, :, None] * x[:, None, :]).reshape(-1, 36) @ _DOT_CROSS
        m = dot_cross[:, 1:]
        beta = np.arctan2(np.sqrt(np.einsum("ij,ij->i", m, m)), dot_cross[:, 0])
        return float(
            0.5 * (self._k_s @ (stretch * stretch))
            + 0.5 * (self._k_b @ (beta * beta))
            + self._weights @ nodes_m[:, 2]
        )

    def evaluate(self, nodes_m: F64Array) -> Evaluation:
        """U, ∇U and H at `nodes_m` (n + 1, 3)."""
        t = self._tables
        k_s, k = self._k_s, self._k_b
        e = nodes_m[1:] - nodes_m[:-1]
        ll = np.einsum("ij,ij->i", e, e)
        length = np.sqrt(ll)
        ratio = self._rest / length
        ks_ratio = k_s * ratio
        geometric = k_s - ks_ratio  # k_s (1 − l/L)
        x = e.ravel()[t.pair_index]  # (m, 6)
        outer = (x[:, :, None] * x[:, None, :]).reshape(-1, 36)
        dot_cross = outer @ _DOT_CROSS
        c = dot_cross[:, 0]
        m = dot_cross[:, 1:]
        q = np.einsum("ij,ij->i", m, m)
        s = np.sqrt(q)
        beta = np.arctan2(s, c)
        stretch = length - self._rest
        energy = float(
            0.5 * (k_s @ (stretch * stretch))
            + 0.5 * (k @ (beta * beta))
            + self._weights @ nodes_m[:, 2]
        )
        r = length[:-1] * length[1:]
        sin_b = s / r
        cos_b = c / r
        u, v = _u_and_v(beta, sin_b, cos_b, t.ones)
        # φ's with k: 2φ_q = k u C/R³, φ_C = −k β S/R², 4φ_qq = k u (v C² − 3 C R)/R⁶,
        # 2φ_qC = k (2 β S − C − u R)/R⁴, φ_CC = k (q + 2 β S C)/R⁴, in cos β = C/R
        k_r2 = k / (r * r)
        k_r4 = k_r2 / (r * r)
        u_cos = u * cos_b
        two_phi_q = k_r2 * u_cos
        beta_s2 = 2.0 * beta * s
        phi_c = -0.5 * k_r2 * beta_s2
        swap = x[:, _SWAP]
        half_grad_q = x * ll[t.length_index] - swap * c[:, None]  # (a|b|² − bC, b|a|² − aC)
        g_ab = two_phi_q[:, None] * half_grad_q + phi_c[:, None] * swap
        p_qc = k_r4 * (beta_s2 - c - u * r)
        phi_matrix = np.array(  # Φ, (m, 2, 2): 4φ_qq, 2φ_qC; 2φ_qC, φ_CC
            (k_r4 * u_cos * (v * cos_b - 3.0), p_qc, p_qc, k_r4 * (q + beta_s2 * c))
        ).T.reshape(-1, 2, 2)
        grads = np.array((half_grad_q, swap)).transpose(1, 0, 2)  # U, (m, 2, 6)
        rank = (grads.transpose(0, 2, 1) @ (phi_matrix @ grads)).reshape(-1, 36)
        bend = np.concatenate((rank, two_phi_q[:, None] * outer, phi_c[:, None]), axis=1)
        outer_e = (e[:, :, None] * e[:, None, :]).reshape(-1, 9)
        stretch_h = np.concatenate(((ks_ratio / ll)[:, None] * outer_e, geometric[:, None]), axis=1)
        g_e = (geometric[:, None] * e).ravel()
        values = np.concatenate(
            (
                (stretch_h @ _STRETCH_MAP).ravel(),
                (bend @ _BEND_MAP).ravel(),
                t.held_ones,
                -g_e,
                g_e,
                (g_ab @ NODES_FROM_AB).ravel(),
                self._weights,
            )
        )
        flat: F64Array = np.bincount(t.index, weights=values, minlength=t.total).astype(
            np.float64, copy=False
        )
        band = flat[: t.size].reshape(BANDS + 1, t.n_dof)
        return Evaluation(energy, flat[t.size : t.size + t.n_dof].reshape(-1, 3), band)


def _u_and_v(
    beta: F64Array, sin_b: F64Array, cos_b: F64Array, ones: F64Array
) -> tuple[F64Array, F64Array]:
    """u = β / sin β and v = (sin β − β cos β) / (β sin² β), by series below 1e-2 rad (model.py)."""
    if beta.min() >= _SERIES_BELOW_RAD:
        return beta / sin_b, (sin_b - beta * cos_b) / (beta * sin_b * sin_b)
    small = beta < _SERIES_BELOW_RAD
    b2 = beta * beta
    b4 = b2 * b2
    series = _SERIES @ np.array((ones, b2, b4, b4 * b2))
    bs = beta + small  # any non-zero value where small: replaced by the series
    ss = sin_b + small
    u = np.where(small, 1.0 / series[0], beta / ss)
    v = np.where(small, series[1] / series[2], (ss - bs * cos_b) / (bs * ss * ss))
    return u, v
