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
_I36, _J36 = np.divmod(np.arange(36), 6)  # entry (i, j) of a 6 × 6 outer product, row-major
_I9 = np.arange(9)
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
# bend features (the rank part as ½∇q ⊗ (ΦU)_q and ∇C ⊗ (ΦU)_C (36 + 36), 2φ_q x ⊗ x (36),
# φ_C (1)) → the upper triangle of the node block
_BEND_MAP = np.vstack(
    (
        _AB_TO_NODES,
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


class _Tables:
    """Index tables of one layout (n links, held nodes): gathers, and two scatter targets.

    Gathers read the flat links e (3n,) and the rank part's (U, ΦU) rows; the scatter target
    of `evaluate` is [band (9·3(n + 1)) | ∇U (3(n + 1)) | discarded bin], that of `gradient`
    ∇U alone. `values` lays out `evaluate`'s scatter values: [stretch (n, 21) | bend (m, 45) |
    held diagonal | −g_e (n, 3) | g_e (n, 3) | pair forces (m, 9) | weights (n + 1)].
    """

    def __init__(self, n_links: int, held: BoolArray) -> None:
        n_dof = 3 * (n_links + 1)
        n_pairs = n_links - 1
        self.n_dof = n_dof
        self.size = (BANDS + 1) * n_dof
        self.total = self.size + n_dof + 1
        pairs = np.arange(n_pairs)[:, None]
        self.pair_index: IntArray = 3 * pairs + np.arange(6)  # (a, b) in the flat links
        self.swap_index: IntArray = 3 * pairs + _SWAP  # (b, a)
        self.outer_index = (self.pair_index[:, _I36], self.pair_index[:, _J36])  # x ⊗ x
        link = 3 * np.arange(n_links)[:, None]
        self.link_outer_index = (link + _I9 // 3, link + _I9 % 3)  # e ⊗ e
        self.length_index: IntArray = pairs + np.repeat([1, 0], 3)  # |b|² × 3, |a|² × 3
        row = 12 * pairs + np.repeat([0, 6], 36)  # ½∇q ⊗ (ΦU)_q, then ∇C ⊗ (ΦU)_C
        self.rank_index = (row + np.tile(_I36, 2), row + np.tile(_J36, 2))
        base_s = 3 * np.arange(n_links)[:, None]
        base_b = 3 * pairs
        rows = np.concatenate(((base_s + _R6).ravel(), (base_b + _R9).ravel()))
        cols = np.concatenate(((base_s + _C6).ravel(), (base_b + _C9).ravel()))
        held_dof = np.repeat(held, 3)
        band = (BANDS + rows - cols) * n_dof + cols
        band[held_dof[rows] | held_dof[cols]] = self.total - 1
        diagonal = BANDS * n_dof + np.flatnonzero(held_dof)
        link_dof = (base_s + np.arange(3)).ravel()  # −g_e on node j, +g_e on node j + 1
        pair = (base_b + np.arange(9)).ravel()  # a pair's 9 node forces
        weight = 3 * np.arange(n_links + 1) + 2  # gravity on every z
        grad = np.concatenate((link_dof, link_dof + 3, pair, weight))
        self.index: IntArray = np.concatenate((band, diagonal, self.size + grad))
        self.gradient_index: IntArray = grad
        self.free = (~held).astype(np.float64)[:, None]  # (n + 1, 1): 0 on held nodes
        # segment boundaries of `values`
        ends = np.cumsum([21 * n_links, 45 * n_pairs, len(diagonal), 3 * n_links, 3 * n_links])
        self.segments = (0, *(int(v) for v in ends), int(ends[-1]) + 9 * n_pairs)
        self.n_values = len(self.index)


@lru_cache(maxsize=32)
def _tables(n_links: int, held_bytes: bytes) -> _Tables:
    """Tables for one layout; repeated requests (the routing loop) reuse them."""
    return _Tables(n_links, np.frombuffer(held_bytes, dtype=np.bool_))


class BandedEnergy:
    """U, ∇U and H of one model with the `held` (n + 1,) nodes fixed; nodes (n + 1, 3) in m.

    Holds work buffers: one instance per solve, not shared between threads.
    """

    def __init__(self, model: CableModel, held: BoolArray) -> None:
        if held.shape != (model.n_links + 1,):
            raise ValueError(f"held must have shape ({model.n_links + 1},), got {held.shape}")
        self._rest = model.rest_lengths_m
        self._k_s = model.stretch_k_n_per_m
        self._k_s_rest = self._k_s * self._rest  # k_s l = E·A
        self._k_b = model.bend_k_n_m
        self._weights = model.masses_kg * model.gravity_m_s2
        t = _tables(model.n_links, np.ascontiguousarray(held, dtype=np.bool_).tobytes())
        self._tables = t
        n, m = model.n_links, model.n_links - 1
        self._values = np.empty(t.n_values)
        seg = t.segments
        self._values[seg[2] : seg[3]] = 1.0  # held dofs: identity rows
        self._values[seg[6] :] = self._weights
        self._stretch_out = self._values[seg[0] : seg[1]].reshape(n, 21)
        self._bend_out = self._values[seg[1] : seg[2]].reshape(m, 45)
        self._neg_g_e = self._values[seg[3] : seg[4]].reshape(n, 3)
        self._g_e = self._values[seg[4] : seg[5]].reshape(n, 3)
        self._pair_out = self._values[seg[5] : seg[6]].reshape(m, 9)
        self._stretch_features = np.empty((n, 10))
        self._bend_features = np.empty((m, len(_BEND_MAP)))
        self._u = np.empty((m, 12))  # U = (½∇q, ∇C) per pair
        self._phi_u = np.empty((m, 12))  # Φ U

    @property
    def free(self) -> F64Array:
        """(n + 1, 1): 1.0 on free nodes, 0.0 on held ones."""
        return self._tables.free

    def energy(self, nodes_m: F64Array) -> float:
        """U(ε) in J."""
        e = nodes_m[1:] - nodes_m[:-1]
        stretch = np.sqrt((e * e) @ _ONES3) - self._rest
        flat = e.ravel()
        i, j = self._tables.outer_index
        dot_cross = (flat[i] * flat[j]) @ _DOT_CROSS
        m = dot_cross[:, 1:]
        beta = np.arctan2(np.sqrt((m * m) @ _ONES3), dot_cross[:, 0])
        return 0.5 * float(self._k_s @ (stretch * stretch) + self._k_b @ (beta * beta)) + float(
            self._weights @ nodes_m[:, 2]
        )

    def gradient(self, nodes_m: F64Array) -> F64Array:
        """∇U (n + 1, 3) in N at `nodes_m`, held nodes included (no Hessian)."""
        return self.gradient_and_angles(nodes_m)[0]

    def gradient_and_angles(self, nodes_m: F64Array) -> tuple[F64Array, F64Array]:
        """∇U (n + 1, 3) in N and the bend angles β (n − 1,) in rad at `nodes_m`."""
        t = self._tables
        e = nodes_m[1:] - nodes_m[:-1]
        flat = e.ravel()
        ll = (e * e) @ _ONES3
        length = np.sqrt(ll)
        g_e = ((self._k_s - self._k_s_rest / length)[:, None] * e).ravel()  # k_s (1 − l/L) e
        i, j = t.outer_index
        dot_cross = (flat[i] * flat[j]) @ _DOT_CROSS
        c = dot_cross[:, 0]
        m = dot_cross[:, 1:]
        s = np.sqrt((m * m) @ _ONES3)
        beta = np.arctan2(s, c)
        r = length[:-1] * length[1:]
        z = s == 0.0
        k_r2 = self._k_b / (r * r)
        two_phi_q = k_r2 * (beta * r + z) / (s + z) * c / r  # k u C / R³, u = β R / S
        phi_c = -k_r2 * beta * s  # −k β S / R²
        swap = flat[t.swap_index]
        half_grad_q = flat[t.pair_index] * ll[t.length_index] - swap * c[:, None]
        g_ab = two_phi_q[:, None] * half_grad_q + phi_c[:, None] * swap
        values = np.concatenate((-g_e, g_e, (g_ab @ NODES_FROM_AB).ravel(), self._weights))
        grad = np.bincount(t.gradient_index, weights=values, minlength=t.n_dof).astype(
            np.float64, copy=False
        )
        return grad.reshape(-1, 3), beta

    def evaluate(self, nodes_m: F64Array) -> Evaluation:
        """U, ∇U and H at `nodes_m` (n + 1, 3)."""
        t = self._tables
        k_s, k = self._k_s, self._k_b
        e = nodes_m[1:] - nodes_m[:-1]
        flat = e.ravel()
        i, j = t.link_outer_index
        outer_e = flat[i] * flat[j]  # e ⊗ e, (n, 9)
        ll = outer_e @ _TRACE9
        length = np.sqrt(ll)
        ks_ratio = self._k_s_rest / length  # k_s l / L
        geometric = k_s - ks_ratio  # k_s (1 − l/L)
        i, j = t.outer_index
        outer = flat[i] * flat[j]  # x ⊗ x, (m, 36), x = (a, b)
        dot_cross = outer @ _DOT_CROSS
        c = dot_cross[:, 0]
        m = dot_cross[:, 1:]
        q = (m * m) @ _ONES3
        s = np.sqrt(q)
        beta = np.arctan2(s, c)
        stretch = length - self._rest
        b2 = beta * beta
        energy = 0.5 * float(k_s @ (stretch * stretch) + k @ b2) + float(
            self._weights @ nodes_m[:, 2]
        )
        two_phi_q, phi_c, phi_qq, phi_qc, phi_cc = _bend_coefficients(
            k, length[:-1] * length[1:], c, q, s, beta, b2
        )
        u_rows, phi_u = self._u, self._phi_u
        half_grad_q, swap = u_rows[:, :6], u_rows[:, 6:]
        swap[:] = flat[t.swap_index]
        np.multiply(flat[t.pair_index], ll[t.length_index], out=half_grad_q)
        half_grad_q -= swap * c[:, None]  # (a|b|² − bC, b|a|² − aC)
        np.matmul(
            two_phi_q[:, None] * half_grad_q + phi_c[:, None] * swap,
            NODES_FROM_AB,
            out=self._pair_out,
        )
        # the rank-2 part Uᵀ Φ U: Φ U row by row, then U_q ⊗ (ΦU)_q and U_C ⊗ (ΦU)_C
        np.add(phi_qq * half_grad_q, phi_qc * swap, out=phi_u[:, :6])
        np.add(phi_qc * half_grad_q, phi_cc * swap, out=phi_u[:, 6:])
        features = self._bend_features
        i, j = t.rank_index
        np.multiply(u_rows.ravel()[i], phi_u.ravel()[j], out=features[:, :72])
        np.multiply(two_phi_q[:, None], outer, out=features[:, 72:108])
        features[:, 108] = phi_c
        np.matmul(features, _BEND_MAP, out=self._bend_out)
        stretch_f = self._stretch_features
        np.multiply((ks_ratio / ll)[:, None], outer_e, out=stretch_f[:, :9])
        stretch_f[:, 9] = geometric
        np.matmul(stretch_f, _STRETCH_MAP, out=self._stretch_out)
        np.multiply(geometric[:, None], e, out=self._g_e)
        np.negative(self._g_e, out=self._neg_g_e)
        flat_out = np.bincount(t.index, weights=self._values, minlength=t.total).astype(
            np.float64, copy=False
        )
        band = flat_out[: t.size].reshape(BANDS + 1, t.n_dof)
        return Evaluation(energy, flat_out[t.size : t.size + t.n_dof].reshape(-1, 3), band)


def _bend_coefficients(
    k: F64Array, r: F64Array, c: F64Array, q: F64Array, s: F64Array, beta: F64Array, b2: F64Array
) -> tuple[F64Array, F64Array, F64Array, F64Array, F64Array]:
    """2φ_q, φ_C (m,) and 4φ_qq, 2φ_qC, φ_CC (m, 1) of ½kβ² per pair, from R, C, q, S, β, β².

    With u = β/sin β = β R / S (S = 0: u = 1) and v = (sin β − β cos β)/(β sin² β) (by its
    series below 1e-2 rad): 2φ_q = k u C/R³, φ_C = −k β S/R², 4φ_qq = k u (v C² − 3 C R)/R⁶,
    2φ_qC = k (2 β S − C − u R)/R⁴, φ_CC = k (q + 2 β S C)/R⁴, written in cos β = C/R.
    """
    cos_b = c / r
    small = beta < _SERIES_BELOW_RAD
    z = s == 0.0
    u = (beta * r + z) / (s + z)
    v_series = (_V_SERIES[2] * b2 + _V_SERIES[1]) * b2 + _V_SERIES[0]
    v = np.where(small, v_series, (s - beta * c) * r / (beta * q + small))
    r2 = r * r
    k_r2 = k / r2
    k_r4 = k_r2 / r2
    u_cos = u * cos_b
    beta_s2 = 2.0 * beta * s
    return (
        k_r2 * u_cos,
        -0.5 * k_r2 * beta_s2,
        (k_r4 * u_cos * (v * cos_b - 3.0))[:, None],
        (k_r4 * (beta_s2 - c - u * r))[:, None],
        (k_r4 * (q + beta_s2 * c))[:, None],
    )


_ONES3 = np.ones(3)
_TRACE9 = np.eye(3).ravel()  # vec(e eᵀ) · _TRACE9 = |e|²
# v's series in β²: 1/3 + 7β²/90 + 31β⁴/2520 (the next term, 127β⁶/75600, is below 2e-15)
_V_SERIES = (1.0 / 3.0, 7.0 / 90.0, 31.0 / 2520.0)
