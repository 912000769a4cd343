"""What each clip and the gripper exerts on the cable at rest, and the peak bending strain.

At rest every held node j is in balance: its holder supplies R_j = −F_j = ∇U_j (equation (1)
with ε̈ = ε̇ = 0; F_j includes the node's weight). A hold fixes two nodes, so its reaction is
R = R_j + R_{j+1} and its moment about the hold point p is M = Σ (ε_k − p) × R_k. Together
the reactions carry the cable's weight: Σ R = m_T·g·ẑ, and their moments balance the weight's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from services.shape_estimator.holds import Hold, NodeLayout
from services.shape_estimator.model import CableModel
from shared.arrays import F64Array


@dataclass(frozen=True)
class Reaction:
    """Force (N) and moment about the hold point (N·m), world frame, the holder on the cable."""

    force_n: F64Array  # (3,)
    moment_nm: F64Array  # (3,)


def hold_reactions(
    model: CableModel,
    nodes_m: F64Array,
    layout: NodeLayout,
    holds: tuple[Hold, ...],
    gradient_n: F64Array | None = None,
) -> tuple[Reaction, ...]:
    """One Reaction per hold, in the order of `holds` (arc order, as in `layout`).

    `gradient_n` is ∇U (n + 1, 3) at `nodes_m` if already known (a solver's last evaluation).
    """
    grad = model.gradient(nodes_m) if gradient_n is None else gradient_n
    pair = np.array(layout.held_link)[:, None] + _PAIR  # (holds, 2)
    r = grad[pair]  # (holds, 2, 3)
    lever = nodes_m[pair] - np.array([h.point_m for h in holds])[:, None, :]
    force = r.sum(axis=1)
    # Σ lever × r = ε : Σ lever ⊗ r, ε the Levi-Civita symbol
    moment = (lever[..., :, None] * r[..., None, :]).sum(axis=1).reshape(-1, 9) @ _LEVI_CIVITA
    return tuple(Reaction(force_n=f, moment_nm=m) for f, m in zip(force, moment, strict=True))


_PAIR = np.array([0, 1])  # a hold's two nodes j, j + 1


def _levi_civita() -> F64Array:
    """ε_ijk as a (9, 3) map from vec(a ⊗ b) (index 3j + k) to (a × b)_i."""
    eps = np.zeros((3, 3, 3))
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        eps[j, k, i], eps[k, j, i] = 1.0, -1.0
    return eps.reshape(9, 3)


_LEVI_CIVITA = _levi_civita()


def max_bending_strain(
    model: CableModel, nodes_m: F64Array, bend_angles_rad: F64Array | None = None
) -> float:
    """max over inner nodes of κ_j · r_outer, κ_j = β_j / l̄_j (l̄_j = l0 for uniform links).

    `bend_angles_rad` are the β_j (n − 1,) at `nodes_m` if already known (a solver's last
    evaluation).
    """
    beta = model.bend_angles(nodes_m) if bend_angles_rad is None else bend_angles_rad
    return float(np.maximum.reduce(beta / model.bend_lengths_m) * model.outer_radius_m)
