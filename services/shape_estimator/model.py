"""The mass-spring cable of paper Section IV: energy, forces and Hessian, vectorised over nodes.

n links join n + 1 nodes ε_j (paper Figure 3). Torsion is neglected, as in the paper. The total
potential energy is

    U(ε) = Σ_j ½ k_s,j (|e_j| − l_j)²  +  Σ_j ½ k_b,j β_j²  +  Σ_j m_j g z_j

with e_j = ε_{j+1} − ε_j, k_s,j = E·A / l_j (stretching, per link), k_b,j = E·I / l̄_j (bending,
per inner node, β_j the angle between e_{j−1} and e_j) and gravity along −z. The forces of
equation (1), F^S + F^B + gravity, are −∇U; damping −k^d·v belongs to the dynamics (`euler.py`).

β_j = atan2(|e_{j−1} × e_j|, e_{j−1} · e_j). Its derivatives are written in q = |a × b|² and
C = a · b, which are smooth, and in u = β / sin β (→ 1 for a straight pair) and
v = (sin β − β cos β) / (β sin² β) (→ 1/3), evaluated by series near β = 0: a straight cable
gives exactly zero bending force and never a NaN.

Rest lengths may differ from link to link (`holds.py` centres a short held link on every clip):
for uniform links l_j = l0 = l_T / n and k_s = E·A / l0, k_b = E·I / l0 as in the paper.
Node masses are lumped by arc length (half of each adjacent link), which is m_T / n for inner
nodes of a uniform cable; the paper's m_T / (n + 1) differs from it by O(1/n) and would put
too much weight on short held links.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from shared.arrays import F64Array
from shared.scene import Cable

GRAVITY_M_S2 = 9.81
_SERIES_BELOW_RAD = 1e-2

BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class CableModel:
    """Per-link and per-node constants of the mass-spring model (all SI, shapes in fields)."""

    rest_lengths_m: F64Array  # (n,) l_j
    stretch_k_n_per_m: F64Array  # (n,) k_s,j = E·A / l_j
    bend_k_n_m: F64Array  # (n − 1,) k_b,j = E·I / l̄_j at inner nodes 1..n−1
    bend_lengths_m: F64Array  # (n − 1,) l̄_j: curvature κ_j = β_j / l̄_j
    masses_kg: F64Array  # (n + 1,) m_j
    outer_radius_m: float
    damping_n_s_per_m: float = 0.05
    gravity_m_s2: float = GRAVITY_M_S2
    _weights: F64Array = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = len(self.rest_lengths_m)
        shapes = {
            "stretch_k_n_per_m": (self.stretch_k_n_per_m, n),
            "bend_k_n_m": (self.bend_k_n_m, n - 1),
            "bend_lengths_m": (self.bend_lengths_m, n - 1),
            "masses_kg": (self.masses_kg, n + 1),
        }
        if n < 2:
            raise ValueError(f"a cable model needs at least 2 links, got {n}")
        for name, (array, want) in shapes.items():
            if array.shape != (want,):
                raise ValueError(f"{name} must have shape ({want},), got {array.shape}")
        if (self.rest_lengths_m <= 0).any() or (self.masses_kg <= 0).any():
            raise ValueError("rest lengths and masses must be positive")
        object.__setattr__(self, "_weights", self.masses_kg * self.gravity_m_s2)

    @property
    def n_links(self) -> int:
        """n, the number of links."""
        return len(self.rest_lengths_m)

    @classmethod
    def from_node_arcs(
        cls,
        cable: Cable,
        node_arcs_m: F64Array,
        held_links: BoolArray | None = None,
        damping_n_s_per_m: float = 0.05,
        gravity_m_s2: float = GRAVITY_M_S2,
    ) -> CableModel:
        """Build the model for nodes at arc lengths `node_arcs_m` (n + 1,) along the cable.

        `held_links` (n,) marks links whose two nodes a clip or the gripper fixes. At an inner
        node between a held and a free link the bending length l̄ is half the free link: the held
        side is straight, so the turning β is spread over the free half only (the ghost-node
        clamp of a beam, which keeps the clamp second-order accurate).
        """
        arcs = np.asarray(node_arcs_m, dtype=np.float64)
        rest = arcs[1:] - arcs[:-1]
        if (rest <= 0).any():
            raise ValueError("node arcs must increase strictly")
        held = np.zeros(len(rest), dtype=bool) if held_links is None else held_links
        if held.shape != rest.shape:
            raise ValueError(f"held_links must have shape {rest.shape}, got {held.shape}")
        left = np.where(held[:-1] & ~held[1:], 0.0, rest[:-1])
        right = np.where(held[1:] & ~held[:-1], 0.0, rest[1:])
        bend_len = 0.5 * (left + right)
        density = cable.mass_kg / cable.length_m
        half = 0.5 * rest
        masses = density * (np.concatenate(([0.0], half)) + np.concatenate((half, [0.0])))
        return cls(
            rest_lengths_m=rest,
            stretch_k_n_per_m=cable.youngs_modulus_pa * cable.area_m2 / rest,
            bend_k_n_m=cable.bending_stiffness_n_m2 / bend_len,
            bend_lengths_m=bend_len,
            masses_kg=masses,
            outer_radius_m=0.5 * cable.outer_diameter_m,
            damping_n_s_per_m=damping_n_s_per_m,
            gravity_m_s2=gravity_m_s2,
        )

    @classmethod
    def uniform(
        cls,
        cable: Cable,
        n_links: int,
        damping_n_s_per_m: float = 0.05,
        gravity_m_s2: float = GRAVITY_M_S2,
    ) -> CableModel:
        """The paper's model: n equal links of l0 = l_T / n."""
        arcs = np.linspace(0.0, cable.length_m, n_links + 1)
        return cls.from_node_arcs(
            cable, arcs, damping_n_s_per_m=damping_n_s_per_m, gravity_m_s2=gravity_m_s2
        )

    def bend_angles(self, nodes_m: F64Array) -> F64Array:
        """β_j at the inner nodes, (n − 1,) in rad, from atan2(|a × b|, a · b)."""
        e = np.diff(nodes_m, axis=0)
        a, b = e[:-1], e[1:]
        cross = _cross(a, b)
        out: F64Array = np.arctan2(np.sqrt(np.einsum("ij,ij->i", cross, cross)), _dot(a, b))
        return out

    def energy(self, nodes_m: F64Array) -> float:
        """U(ε) in J for nodes (n + 1, 3) in m."""
        e = np.diff(nodes_m, axis=0)
        stretch = np.sqrt(_dot(e, e)) - self.rest_lengths_m
        beta = self.bend_angles(nodes_m)
        return float(
            0.5 * _dot1(self.stretch_k_n_per_m, stretch * stretch)
            + 0.5 * _dot1(self.bend_k_n_m, beta * beta)
            + _dot1(self._weights, nodes_m[:, 2])
        )

    def energy_scale(self, nodes_m: F64Array, energy: float) -> float:
        """The scale of U's rounding error in J: |U| plus the weights times |coordinates|."""
        return abs(energy) + _dot1(self._weights, np.abs(nodes_m).sum(axis=1))

    def gradient(self, nodes_m: F64Array) -> F64Array:
        """∇U, (n + 1, 3) in N; the forces of equation (1) without damping are −∇U.

        The bending part uses ∂(½β²)/∂a = u (cos β â − b̂)/|a|, ∂/∂b = u (cos β b̂ − â)/|b|
        with u = β/sin β: the lean form of the explicit-Euler inner loop. u depends smoothly on
        sin β ≈ β, so sin β = √(1 − cos²β) is accurate enough for it.
        """
        e = np.diff(nodes_m, axis=0)
        length = np.sqrt(_dot(e, e))
        g_e = (self.stretch_k_n_per_m * (1.0 - self.rest_lengths_m / length))[:, None] * e
        grad = np.zeros_like(nodes_m)
        grad[:-1] -= g_e
        grad[1:] += g_e
        unit = e / length[:, None]
        ta, tb = unit[:-1], unit[1:]
        cos_b = np.minimum(_dot(ta, tb), 1.0)
        sin_b = np.sqrt(1.0 - cos_b * cos_b)
        beta = np.arctan2(sin_b, cos_b)
        small = beta < _SERIES_BELOW_RAD
        if small.any():
            b2 = beta * beta
            series = 1.0 / (1.0 - b2 / 6.0 + b2 * b2 / 120.0 - b2**3 / 5040.0)
            u = np.where(small, series, beta / np.where(small, 1.0, sin_b))
        else:
            u = beta / sin_b
        ku = self.bend_k_n_m * u
        g_a = (ku / length[:-1])[:, None] * (cos_b[:, None] * ta - tb)
        g_b = (ku / length[1:])[:, None] * (cos_b[:, None] * tb - ta)
        grad[:-2] -= g_a
        grad[1:-1] += g_a - g_b
        grad[2:] += g_b
        grad[:, 2] += self._weights
        return grad

    def forces(self, nodes_m: F64Array) -> F64Array:
        """F^S + F^B + gravity on every node, (n + 1, 3) in N."""
        return -self.gradient(nodes_m)

    def hessian_blocks(self, nodes_m: F64Array) -> tuple[F64Array, F64Array, F64Array]:
        """∇U (n + 1, 3) and the element Hessians: stretching (n, 3, 3), bending (n − 1, 6, 6).

        Stretching: H_e = k_s [(l/L) ê êᵀ + (1 − l/L) I] over e = ε_{j+1} − ε_j. Bending:
        ∇²(½β²) = φ_qq ∇q∇qᵀ + φ_qC (∇q∇Cᵀ + ∇C∇qᵀ) + φ_CC ∇C∇Cᵀ + φ_q ∇²q + φ_C ∇²C over
        (a, b) = (e_{j−1}, e_j). Both are exact (not Gauss-Newton), so Newton converges
        quadratically; `node_blocks` maps them to the nodes.
        """
        e = np.diff(nodes_m, axis=0)
        g_e, h_e = self._stretch(e)
        bend = _Bend(e[:-1], e[1:])
        g_a, g_b = bend.gradient(self.bend_k_n_m)
        h_ab = bend.hessian(self.bend_k_n_m)

        grad = np.zeros_like(nodes_m)
        grad[:-1] -= g_e
        grad[1:] += g_e
        grad[:-2] -= g_a
        grad[1:-1] += g_a - g_b
        grad[2:] += g_b
        grad[:, 2] += self._weights
        return grad, h_e, h_ab

    def _stretch(self, e: F64Array) -> tuple[F64Array, F64Array]:
        length = np.sqrt(_dot(e, e))
        ratio = self.rest_lengths_m / length
        k = self.stretch_k_n_per_m
        g_e = (k * (1.0 - ratio))[:, None] * e
        unit = e / length[:, None]
        geometric = k * (1.0 - ratio)
        h_e = ((k - geometric)[:, None, None] * unit[:, :, None]) * unit[:, None, :]
        h_e += geometric[:, None, None] * np.eye(3)
        return g_e, h_e


# e = ε_{j+1} − ε_j and (a, b) = (ε_j − ε_{j−1}, ε_{j+1} − ε_j) as linear maps of the nodes
NODES_FROM_E = np.kron(np.array([[-1.0, 1.0]]), np.eye(3))
NODES_FROM_AB = np.kron(np.array([[-1.0, 1.0, 0.0], [0.0, -1.0, 1.0]]), np.eye(3))


def node_blocks(h_e: F64Array, h_ab: F64Array) -> tuple[F64Array, F64Array]:
    """Element Hessians over their nodes: stretching (n, 6, 6), bending (n − 1, 9, 9)."""
    h_s: F64Array = NODES_FROM_E.T @ h_e @ NODES_FROM_E
    h_b: F64Array = NODES_FROM_AB.T @ h_ab @ NODES_FROM_AB
    return h_s, h_b


def _dot(a: F64Array, b: F64Array) -> F64Array:
    out: F64Array = np.einsum("ij,ij->i", a, b)
    return out


def _dot1(a: F64Array, b: F64Array) -> float:
    return float(a @ b)


def _cross(a: F64Array, b: F64Array) -> F64Array:
    """Row-wise a × b for (m, 3) arrays (np.cross is several times slower on small arrays)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


class _Bend:
    """Shared quantities of ½β² for link pairs a = e_{j−1}, b = e_j, each (m, 3)."""

    def __init__(self, a: F64Array, b: F64Array) -> None:
        self.a, self.b = a, b
        self.m = _cross(a, b)
        self.q = _dot(self.m, self.m)
        self.s = np.sqrt(self.q)
        self.c = _dot(a, b)
        self.aa = _dot(a, a)
        self.bb = _dot(b, b)
        self.r = np.sqrt(self.aa * self.bb)  # R = |a||b|, R² = q + C² (Lagrange)
        self.beta = np.arctan2(self.s, self.c)
        self.small = self.beta < _SERIES_BELOW_RAD
        self.any_small = bool(self.small.any())
        self.sin_b = self.s / self.r
        if self.any_small:  # u = β / sin β → 1
            b2 = self.beta * self.beta
            series = 1.0 / (1.0 - b2 / 6.0 + b2 * b2 / 120.0 - b2**3 / 5040.0)
            self.u = np.where(self.small, series, self.beta / np.where(self.small, 1.0, self.sin_b))
        else:
            self.u = self.beta / self.sin_b
        # ½ ∇_a q = b × (a × b) = a|b|² − b(a·b), ½ ∇_b q = (a × b) × a = b|a|² − a(a·b)
        self.b_cross_m = a * self.bb[:, None] - b * self.c[:, None]
        self.m_cross_a = b * self.aa[:, None] - a * self.c[:, None]
        r2 = self.r * self.r
        self.phi_q = self.u * self.c / (2.0 * r2 * self.r)  # ∂(½β²)/∂q = β C / (2 S R²)
        self.phi_c = -self.beta * self.s / r2  # ∂(½β²)/∂C

    def gradient(self, k: F64Array) -> tuple[F64Array, F64Array]:
        """∂(½ k β²)/∂a and ∂/∂b, each (m, 3): k (φ_q ∇q + φ_C ∇C)."""
        two_phi_q = (2.0 * k * self.phi_q)[:, None]
        phi_c = (k * self.phi_c)[:, None]
        g_a = two_phi_q * self.b_cross_m + phi_c * self.b
        g_b = two_phi_q * self.m_cross_a + phi_c * self.a
        return g_a, g_b

    def hessian(self, k: F64Array) -> F64Array:
        """∇²(½ k β²) over (a, b), (m, 6, 6).

        ∇²q = 2 JᵀJ + 2 [[0, −[m]×], [[m]×, 0]] with J = ∂m/∂(a, b) = [−[b]×, [a]×], whose
        blocks are JᵀJ = [[|b|²I − bbᵀ, abᵀ − CI], [baᵀ − CI, |a|²I − aaᵀ]].
        """
        r, c, u, s, q, beta = self.r, self.c, self.u, self.s, self.q, self.beta
        sin_b, cos_b = self.sin_b, c / r
        if self.any_small:  # v = (sin β − β cos β) / (β sin² β) → 1/3
            b2 = beta * beta
            series = (1.0 / 3.0 - b2 / 30.0 + b2 * b2 / 840.0) / (
                1.0 - b2 / 3.0 + 2.0 * b2 * b2 / 45.0
            )
            bs = np.where(self.small, 1.0, beta)
            ss = np.where(self.small, 1.0, sin_b)
            v = np.where(self.small, series, (ss - bs * cos_b) / (bs * ss * ss))
        else:
            v = (sin_b - beta * cos_b) / (beta * sin_b * sin_b)
        r2 = r * r
        r4 = r2 * r2
        phi_qq = k * u * (v * c * c - 3.0 * c * r) / (4.0 * r4 * r2)
        phi_qc = k * (-c / (2.0 * r4) - u / (2.0 * r2 * r) + beta * s / r4)
        phi_cc = k * (q + 2.0 * beta * s * c) / r4
        two_phi_q = 2.0 * k * self.phi_q
        phi_c = k * self.phi_c
        grad_q = 2.0 * np.concatenate((self.b_cross_m, self.m_cross_a), axis=1)
        grad_c = np.concatenate((self.b, self.a), axis=1)
        a, b, m = self.a, self.b, self.m
        ta = two_phi_q[:, None] * a
        tb = two_phi_q[:, None] * b
        # all rank-one terms as Σ_k u_k v_kᵀ: φ's on (∇q, ∇C), and 2φ_q (−bbᵀ, −aaᵀ, abᵀ, baᵀ)
        us = np.zeros((len(c), 6, 6))
        vs = np.zeros((len(c), 6, 6))
        us[:, 0] = grad_q
        vs[:, 0] = phi_qq[:, None] * grad_q + phi_qc[:, None] * grad_c
        us[:, 1] = grad_c
        vs[:, 1] = phi_qc[:, None] * grad_q + phi_cc[:, None] * grad_c
        us[:, 2, :3], vs[:, 2, :3] = -tb, b
        us[:, 3, 3:], vs[:, 3, 3:] = -ta, a
        us[:, 4, :3], vs[:, 4, 3:] = ta, b
        us[:, 5, 3:], vs[:, 5, :3] = tb, a
        h: F64Array = us.transpose(0, 2, 1) @ vs
        # the isotropic and skew parts: 2φ_q |b|² I, 2φ_q |a|² I on the diagonal blocks,
        # (φ_C − 2φ_q C) I − 2φ_q [m]× on the (a, b) block and its transpose on (b, a)
        diag = np.repeat(np.stack((two_phi_q * self.bb, two_phi_q * self.aa), axis=1), 3, axis=1)
        h[:, _DIAG6, _DIAG6] += diag
        off = np.concatenate(
            (
                two_phi_q[:, None] * m[:, _SKEW_PICK] * _SKEW_SIGN,
                np.repeat((phi_c - two_phi_q * c)[:, None], 3, axis=1),
            ),
            axis=1,
        )
        h[:, _OFF_ROWS, _OFF_COLS] += off
        h[:, _OFF_COLS, _OFF_ROWS] += off
        return h


# −[m]× on the (a, b) block: entries (0,4) m2, (0,5) −m1, (1,3) −m2, (1,5) m0, (2,3) m1,
# (2,4) −m0, then the diagonal of the block, (i, 3 + i)
_DIAG6 = np.arange(6)
_SKEW_PICK = np.array([2, 1, 2, 0, 1, 0])
_SKEW_SIGN = np.array([1.0, -1.0, -1.0, 1.0, 1.0, -1.0])
_OFF_ROWS = np.array([0, 0, 1, 1, 2, 2, 0, 1, 2])
_OFF_COLS = np.array([4, 5, 3, 5, 3, 4, 3, 4, 5])


@dataclass(frozen=True)
class SolveResult:
    """A solver's rest shape: nodes (n + 1, 3) in m, work done, final free-node force residual.

    `gradient_n` is ∇U (n + 1, 3) in N at `nodes_m`, held nodes included, and
    `bend_angles_rad` β (n − 1,) there, when the solver evaluated them (the reactions and the
    peak strain need them).
    """

    nodes_m: F64Array
    iterations: int
    residual_n: float
    converged: bool
    gradient_n: F64Array | None = None
    bend_angles_rad: F64Array | None = None


def free_residual_n(gradient: F64Array, held: BoolArray) -> float:
    """max over free nodes of |F_j| in N (held nodes are balanced by their holder)."""
    free = gradient[~held]
    if len(free) == 0:
        return 0.0
    return float(np.sqrt(np.max(np.einsum("ij,ij->i", free, free))))
